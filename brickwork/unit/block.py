"""Closed triangle meshes of structured blocks.

A *block* is a lattice of points ``X[a, b, c]`` (shape (A, B, C, 3), each of
A, B, C >= 2) - the image of a box in some curvilinear coordinates. Its
boundary is six structured faces; every quad (k, l) of a face is split along
the diagonal from (k, l) to (k + 1, l + 1) of that face's own two axes, in
increasing order of the axes. Two blocks that meet on a face with the same
points and the same axis order therefore share exactly the same triangles,
which is what keeps neighbouring units free of gaps and overlaps.
"""

from __future__ import annotations

from functools import lru_cache

import numpy as np

# face tags, in the order faces are emitted
A_MIN, A_MAX, B_MIN, B_MAX, C_MIN, C_MAX = range(6)


def _grid_tris(idx: np.ndarray, flip: bool) -> np.ndarray:
    """Triangles of a structured face given its (K, L) vertex indices."""
    p00 = idx[:-1, :-1].ravel()
    p10 = idx[1:, :-1].ravel()
    p11 = idx[1:, 1:].ravel()
    p01 = idx[:-1, 1:].ravel()
    if not flip:
        t = np.stack([np.stack([p00, p10, p11], 1), np.stack([p00, p11, p01], 1)], 1)
    else:
        t = np.stack([np.stack([p00, p11, p10], 1), np.stack([p00, p01, p11], 1)], 1)
    return t.reshape(-1, 3)


def signed_volume(vertices: np.ndarray, faces: np.ndarray) -> float:
    """Volume enclosed by a closed, consistently oriented mesh (positive if outward)."""
    a, b, c = (vertices[faces[:, i]] for i in range(3))
    return float(np.einsum("ij,ij->i", a, np.cross(b, c)).sum() / 6.0)


@lru_cache(maxsize=512)
def _topology(A: int, B: int, C: int):
    """Triangles, face tags and used lattice points of an A x B x C block (shape only: cached)."""
    index = np.arange(A * B * C).reshape(A, B, C)
    # Orientation: for a right-handed lattice (det[Xa, Xb, Xc] > 0) the face
    # a = max, spanned by (b, c), has outward normal Xb x Xc: not flipped.
    faces, tags = [], []
    spec = [
        (A_MIN, index[0, :, :], True), (A_MAX, index[-1, :, :], False),
        (B_MIN, index[:, 0, :], False), (B_MAX, index[:, -1, :], True),
        (C_MIN, index[:, :, 0], True), (C_MAX, index[:, :, -1], False),
    ]
    for tag, idx, flip in spec:
        t = _grid_tris(idx, flip)
        faces.append(t)
        tags.append(np.full(len(t), tag, dtype=np.int8))
    f = np.concatenate(faces)
    tg = np.concatenate(tags)
    used = None
    if min(A, B, C) > 2:  # otherwise every lattice point lies on a face
        used = np.unique(f)
        remap = np.full(A * B * C, -1, dtype=np.int64)
        remap[used] = np.arange(len(used))
        f = remap[f]
    for a in (f, tg) + (() if used is None else (used,)):
        a.flags.writeable = False
    return f, tg, used


def block_mesh(x: np.ndarray):
    """Boundary mesh of a structured block.

    Parameters
    ----------
    x : (A, B, C, 3) float
        Lattice points.

    Returns
    -------
    vertices : (n, 3) float64
        Only the boundary points, in a deterministic order.
    faces : (m, 3) int64
        Outward-oriented triangles.
    tags : (m,) int8
        Which face of the block each triangle belongs to (A_MIN ... C_MAX).
    """
    A, B, C, _ = x.shape
    f, tg, used = _topology(A, B, C)
    flat = x.reshape(-1, 3)
    v = np.ascontiguousarray(flat if used is None else flat[used], dtype=np.float64)
    if signed_volume(v, f) < 0:
        f = f[:, ::-1]
    return v, np.ascontiguousarray(f), tg
