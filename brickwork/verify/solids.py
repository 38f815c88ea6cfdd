"""Per-file checks: each STL is one closed, manifold, positive solid of the recorded volume."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from brickwork.errors import OutputError
from brickwork.export.stl import read_stl

VOLUME_REL_TOL = 1e-6


@dataclass
class LoadedUnit:
    """One unit as read back from its file (lengths in mm).

    ``manifold`` is set by :func:`check_solids` when the mesh is a valid single
    solid; the joint checks use only units that have one.
    """

    id: str
    row: int
    column: int
    info: dict                    # the unit's manifest entry
    V: np.ndarray | None = None   # (n, 3) float64 mm
    F: np.ndarray | None = None   # (m, 3) int64
    volume: float = float("nan")  # mm^3, signed volume of the mesh
    manifold: object = None
    read_error: str | None = None


def float32_step(reach_mm: float, mm_per_unit: float) -> float:
    """One float32 step (mm) of a coordinate as large as ``reach_mm`` written in a unit of
    ``mm_per_unit`` mm: how far the files' rounding can move a point."""
    return float(np.spacing(np.float32(reach_mm / mm_per_unit))) * mm_per_unit


def units_reach(units: dict) -> float:
    """Largest |coordinate| (mm) of the loaded units' vertices."""
    return max((float(np.abs(u.V).max()) for u in units.values() if u.V is not None and len(u.V)), default=0.0)


def to_manifold(V: np.ndarray, F: np.ndarray):
    """A manifold3d.Manifold of a float64 mesh (fresh contiguous copies; check ``.status()``)."""
    from manifold3d import Manifold, Mesh64

    mesh = Mesh64(
        vert_properties=np.array(V, dtype=np.float64, order="C", copy=True),
        tri_verts=np.array(F, dtype=np.uint64, order="C", copy=True),
    )
    return Manifold(mesh)


def signed_volume(V: np.ndarray, F: np.ndarray) -> float:
    """Volume enclosed by a closed, outward-oriented mesh (divergence theorem), float64."""
    if F is None or len(F) == 0:
        return 0.0
    a, b, c = V[F[:, 0]], V[F[:, 1]], V[F[:, 2]]
    return float(np.einsum("ij,ij->", a, np.cross(b, c)) / 6.0)


def edge_defects(F: np.ndarray, n_vertices: int) -> str | None:
    """Why ``F`` is not closed and consistently oriented, or None when it is.

    Closed and manifold here means every undirected edge is used by exactly two
    triangles, once in each direction, and no triangle repeats a vertex.
    """
    if len(F) == 0:
        return "no triangles"
    F = np.asarray(F, dtype=np.int64)
    n = np.int64(max(n_vertices, 1))
    a = F.ravel()
    b = F.take([1, 2, 0], axis=1).ravel()
    # fast path, one sort: every undirected edge {lo, hi} (key 2 (lo n + hi), + 1 for the
    # half-edge lo -> hi) used exactly once in each direction, so the sorted keys run in
    # pairs 2e, 2e + 1 (which differ in their last bit only) with e strictly increasing; a
    # repeated vertex (lo == hi) makes an even key without its odd partner. The same test as:
    # no repeated half-edge, no repeated vertex, and the half-edges are exactly the reversed ones.
    key = np.minimum(a, b) * n + np.maximum(a, b)
    key += key
    key += a < b
    key.sort()
    if len(key) % 2 == 0 and ((key[0::2] ^ key[1::2]) == 1).all():
        return None
    problems = []
    degenerate = (F[:, 0] == F[:, 1]) | (F[:, 1] == F[:, 2]) | (F[:, 2] == F[:, 0])
    if degenerate.any():
        problems.append(f"{int(degenerate.sum())} degenerate triangles (repeated vertex)")
    key = a * n + b
    uniq, counts = np.unique(key, return_counts=True)
    repeated = int((counts > 1).sum())
    if repeated:
        problems.append(f"{repeated} half-edges used more than once (non-manifold or flipped)")
    rev = b * n + a
    lonely = int((~np.isin(rev, uniq, assume_unique=False)).sum())
    if lonely:
        problems.append(f"{lonely} edges without an opposite half-edge (open or inconsistently oriented)")
    return "; ".join(problems) if problems else None


def load_units(out_dir: Path, manifest_units: list[dict], mm_per_unit: float, progress: bool = False):
    """Read every unit's STL once. Returns ``{id: LoadedUnit}`` in manifest order.

    A file that is missing or unreadable gives a unit with ``read_error`` set
    (reported by :func:`check_solids`), not an exception.
    """
    from tqdm import tqdm

    units: dict[str, LoadedUnit] = {}
    for info in tqdm(manifest_units, desc="reading units", unit="unit", disable=not progress):
        u = LoadedUnit(id=info["id"], row=int(info["row"]), column=int(info["column"]), info=info)
        path = out_dir / info["file"]
        try:
            V, F = read_stl(path)
        except OutputError as exc:
            u.read_error = str(exc)
        else:
            u.V = V * mm_per_unit if mm_per_unit != 1.0 else V
            u.F = F
            u.volume = signed_volume(u.V, F)
        units[u.id] = u
    return units


def check_solids(units: dict[str, LoadedUnit], mm_per_unit: float, progress: bool = False):
    """Check every loaded unit; sets ``unit.manifold`` on the good ones.

    Returns ``(figures, failures)``. Figures (mm): units_checked,
    closed_manifold (count of units that are closed, manifold, single solids),
    units_ok (count passing every solid check),
    min_volume (mm^3), worst_volume_mismatch (relative, vs the manifest).
    """
    from manifold3d import Error
    from tqdm import tqdm

    failures: list[str] = []
    good = 0
    closed = 0
    min_volume = float("inf")
    worst_mismatch = 0.0
    cube = mm_per_unit ** 3
    for u in tqdm(units.values(), desc="checking solids", unit="unit", disable=not progress):
        if u.read_error is not None:
            failures.append(f"solids: {u.id}: {u.read_error}")
            continue
        ok = True
        defect = edge_defects(u.F, len(u.V))
        if defect:
            failures.append(f"solids: {u.id}: not closed/manifold: {defect}")
            ok = False
        else:
            m = to_manifold(u.V, u.F)
            status = m.status()
            if status != Error.NoError:
                failures.append(f"solids: {u.id}: manifold3d rejects the mesh ({status.name})")
                ok = False
            else:
                pieces = len(m.decompose())
                if pieces != 1:
                    failures.append(f"solids: {u.id}: {pieces} separate solids in one file, expected 1")
                    ok = False
                else:
                    u.manifold = m
                    closed += 1
        min_volume = min(min_volume, u.volume)
        if not u.volume > 0:
            failures.append(f"solids: {u.id}: volume {u.volume:.6g} mm^3 is not positive")
            ok = False
        recorded = u.info.get("volume")
        if isinstance(recorded, (int, float)) and not isinstance(recorded, bool):
            recorded_mm3 = float(recorded) * cube
            denom = max(abs(recorded_mm3), abs(u.volume), 1e-300)
            mismatch = abs(u.volume - recorded_mm3) / denom
            worst_mismatch = max(worst_mismatch, mismatch)
            if mismatch > VOLUME_REL_TOL:
                failures.append(
                    f"solids: {u.id}: file volume {u.volume:.9g} mm^3 differs from the manifest's "
                    f"{recorded_mm3:.9g} mm^3 (relative {mismatch:.2e} > {VOLUME_REL_TOL:g})"
                )
                ok = False
        else:
            failures.append(f"solids: {u.id}: manifest has no numeric volume")
            ok = False
        if ok:
            good += 1
    figures = {
        "units_checked": len(units),
        "closed_manifold": closed,
        "units_ok": good,
        "min_volume": None if min_volume == float("inf") else min_volume,
        "worst_volume_mismatch": worst_mismatch,
    }
    return figures, failures
