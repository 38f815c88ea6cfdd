"""Binary STL, written and read with numpy alone.

The writer is deterministic: the same vertices and faces give the same bytes
(fixed header, normals computed in float64 from the float32 positions, attribute
0). The reader merges vertices whose float32 positions are identical - exactly,
with no tolerance - so a mesh that was closed before writing reads back closed
only if float32 rounding kept it so (GEOMETRY-NOTES pitfall 5); this is what
``brickwork check`` relies on.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from brickwork.errors import OutputError
from brickwork.surfaces.base import cross, row_norms

HEADER = b"brickwork binary STL".ljust(80, b" ")

# One triangle record: normal, three vertices, attribute byte count (50 bytes, packed).
_RECORD = np.dtype([("normal", "<f4", (3,)), ("vertices", "<f4", (3, 3)), ("attr", "<u2")])
assert _RECORD.itemsize == 50


def _normals(tri: np.ndarray) -> np.ndarray:
    """Unit normals of the triangles ``tri`` (m, 3, 3) float64 corners; zero for
    degenerate ones."""
    a = tri[:, 0]
    n = cross(tri[:, 1] - a, tri[:, 2] - a)
    length = row_norms(n)
    return np.divide(n, length[:, None], out=np.zeros_like(n), where=(length > 0)[:, None])


def write_stl(path, vertices_f32, faces) -> None:
    """Write a binary STL.

    Parameters
    ----------
    path : str or Path
        File to write (overwritten).
    vertices_f32 : (n, 3) float32
        Positions, in the output length unit. Other float dtypes are cast to
        float32 first (that cast is the rounding the file applies anyway).
    faces : (m, 3) int
        Vertex indices, counter-clockwise seen from outside.

    Raises
    ------
    ValueError
        On wrong shapes, out-of-range indices or non-finite positions.
    OutputError
        When the file cannot be written.
    """
    path = Path(path)
    v = np.ascontiguousarray(vertices_f32, dtype=np.float32)
    f = np.asarray(faces)
    if v.ndim != 2 or v.shape[1] != 3:
        raise ValueError(f"vertices must be (n, 3), got {v.shape}")
    if f.size == 0:
        f = f.reshape(0, 3)
    if f.ndim != 2 or f.shape[1] != 3:
        raise ValueError(f"faces must be (m, 3), got {f.shape}")
    if not np.issubdtype(f.dtype, np.integer):
        raise ValueError(f"faces must be integers, got {f.dtype}")
    if f.size and (f.min() < 0 or f.max() >= len(v)):
        raise ValueError("face index out of range")
    if not np.isfinite(v).all():
        raise ValueError("vertices contain NaN or infinity")

    f = f.astype(np.int64, copy=False)
    # the file's bytes, filled in place: header, count, then the records (zeroed: attribute 0)
    data = bytearray(84 + _RECORD.itemsize * len(f))
    data[:84] = HEADER + np.uint32(len(f)).astype("<u4").tobytes()
    rec = np.frombuffer(data, dtype=_RECORD, offset=84)
    tri = v.take(f, axis=0)                              # (m, 3, 3) float32 (take: a plain gather)
    rec["vertices"] = tri
    rec["normal"] = _normals(tri.astype(np.float64))     # cast to float32 by the assignment
    try:
        with open(path, "wb") as fh:
            fh.write(data)
    except OSError as exc:
        raise OutputError(f"cannot write {path}: {exc.strerror or exc}") from exc


def merge_exact(tri32: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Merge identical float32 corner positions of (m, 3, 3) triangles.

    Returns ``(V (k, 3) float32, F (m, 3) int64)`` with V sorted by (x, y, z).
    -0.0 and 0.0 count as the same position.
    """
    if tri32.size == 0:
        return np.zeros((0, 3), np.float32), np.zeros((0, 3), np.int64)
    v, inverse = merge_points(tri32.reshape(-1, 3))
    return v, inverse.reshape(-1, 3)


def merge_points(pts32: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Merge identical float32 points (n, 3): ``(V (k, 3) sorted by (x, y, z), index (n,))``.

    Merging a mesh's vertex list and re-indexing its triangles gives the same
    result as :func:`merge_exact` on its triangles when every vertex is used.
    """
    pts = np.asarray(pts32, dtype=np.float32).reshape(-1, 3) + np.float32(0.0)   # folds -0.0 into 0.0
    if len(pts) == 0:
        return np.zeros((0, 3), np.float32), np.zeros(0, np.int64)
    order = np.lexsort((pts[:, 2], pts[:, 1], pts[:, 0]))
    s = pts.take(order, axis=0)      # take, compress: plain copies (fancy indexing of rows is slower)
    new = np.empty(len(s), dtype=bool)
    new[0] = True
    d = s[1:] != s[:-1]
    np.logical_or(d[:, 0], d[:, 1], out=new[1:])
    new[1:] |= d[:, 2]
    group = np.add.accumulate(new, dtype=np.int64)   # (np.cumsum's own set-up costs more than the sum)
    group -= 1
    inverse = np.empty(len(pts), dtype=np.int64)
    inverse[order] = group
    return s.compress(new, axis=0), inverse


def read_stl(path) -> tuple[np.ndarray, np.ndarray]:
    """Read a binary STL written by :func:`write_stl` (or any binary STL).

    Returns
    -------
    V : (n, 3) float64
        Distinct float32 positions (exact merge, no tolerance), as float64.
    F : (m, 3) int64
        Triangles indexing V, in file order.

    Raises
    ------
    OutputError
        Naming the file, when it is missing, unreadable, truncated or corrupt
        (wrong length for its triangle count, non-finite coordinates).
    """
    path = Path(path)
    try:
        with open(path, "rb") as fh:
            data = fh.read()
    except OSError as exc:
        raise OutputError(f"cannot read {path}: {exc.strerror or exc}") from exc
    if len(data) < 84:
        raise OutputError(f"{path}: not a binary STL (only {len(data)} bytes)")
    count = int(np.frombuffer(data, dtype="<u4", count=1, offset=80)[0])
    expected = 84 + 50 * count
    if len(data) != expected:
        raise OutputError(
            f"{path}: truncated or corrupt binary STL ({len(data)} bytes, "
            f"{expected} expected for {count} triangles)"
        )
    rec = np.frombuffer(data, dtype=_RECORD, count=count, offset=84)
    tri = rec["vertices"]
    if not np.isfinite(tri).all():
        raise OutputError(f"{path}: corrupt binary STL (non-finite coordinates)")
    V, F = merge_exact(tri)
    return V.astype(np.float64), F


__all__ = ["write_stl", "read_stl", "merge_exact", "HEADER"]

