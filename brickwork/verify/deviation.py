"""How far the assembled faces of the written units lie from the design surface.

Every unit has two faces that make up the assembled skin: the *front* (t = 0,
on the design surface) and the *back* (t = thickness, on its offset
``S + sign x thickness x N``). Both are meshed on the model's sample lattice, so
their vertices are lattice points (rounded to float32 in the files).

What is measured: the vertices of each unit file are matched to the lattice
points of the nominal model (within a few float32 steps); every triangle whose
three vertices are lattice points of the same face is a facet of that face
(facets touching a pocket rim or a label are left out: their boolean-made
vertices have no lattice parameters). On each facet, the centroid and the three
edge midpoints are projected onto the exact surface of that face (Gauss-Newton
in (u, v), started from the mean parameters of the facet's vertices, 4 steps,
finite-difference derivatives); the deviation is the distance from the sample
to its projection. The facets' vertices themselves deviate by the float32
rounding only, which is reported separately. The check passes when the worst
deviation is within the design's chord tolerance (plus 1 %, and float32
rounding).
"""

from __future__ import annotations

import numpy as np

from brickwork.unit.shell import project_on_sheets
from brickwork.unit.shell import strips as _strips
from brickwork.verify.solids import float32_step

_STEPS = 4
_BATCH = 200_000   # samples projected at once
SLACK = 1.01       # x chord tolerance


def _project(shell, closed_u: bool, p: np.ndarray, u: np.ndarray, v: np.ndarray, t: float,
             strips=((None, None), (None, None))) -> np.ndarray:
    """Distances (n,) from points p (n, 3) to X(., ., t) of ``shell``, Gauss-Newton from (u, v)
    (on a folded surface, to each sample's own strip's sheet: :func:`brickwork.unit.shell.sheet`)."""
    return project_on_sheets(shell, closed_u, p, u, v, t, strips, steps=_STEPS)


def check_deviation(units: dict, model, mm_per_unit: float, progress: bool = False):
    """Worst distance of the units' front and back facets from the design surface and its offset.

    ``model`` is the nominal :class:`brickwork.model.Model` rebuilt from the
    manifest (mm). Returns ``(figures, failures)``; figures: method,
    chord_tolerance, facets_measured {front, back}, samples, worst_front,
    worst_back, worst_deviation, worst_unit, vertex_rounding (mm).
    """
    from scipy.spatial import cKDTree
    from tqdm import tqdm

    g = model.grid
    shell = model.shell
    closed = bool(g.closed_u)
    cu, cv = (np.asarray(c, float) for c in getattr(shell, "creases", ((), ())))   # folds: see unit.shell.sheet
    lu, lv = np.asarray(g.lattice_u, float), np.asarray(g.lattice_v, float)
    nu = len(lu) - (1 if closed else 0)          # the seam column repeats the first one
    faces = {"front": (model.inner[:nu], 0.0), "back": (model.outer[:nu], float(model.thickness))}
    reach = max(float(np.abs(model.inner).max()), float(np.abs(model.outer).max()))
    ulp = float32_step(reach, mm_per_unit)
    match = 4.0 * ulp + 1e-12
    trees = {k: cKDTree(pts.reshape(-1, 3)) for k, (pts, _) in faces.items()}
    uu, vv = np.meshgrid(lu[:nu], lv, indexing="ij")
    uv = np.stack([uu.ravel(), vv.ravel()], axis=1)

    worst = {"front": 0.0, "back": 0.0}
    worst_unit = {"front": None, "back": None}
    counts = {"front": 0, "back": 0}
    vertex_dev = 0.0
    samples = 0
    pending = {"front": [], "back": []}     # (unit id, points, u, v)

    def flush(face):
        nonlocal samples
        items = pending[face]
        if not items:
            return
        t = faces[face][1]
        p = np.concatenate([x[1] for x in items])
        u = np.concatenate([x[2] for x in items])
        v = np.concatenate([x[3] for x in items])
        cen_u = np.concatenate([x[4] for x in items])
        cen_v = np.concatenate([x[5] for x in items])
        d = _project(shell, closed, p, u, v, t, (_strips(cu, cen_u), _strips(cv, cen_v)))
        samples += len(d)
        start = 0
        for uid, pts, *_ in items:
            m = float(d[start:start + len(pts)].max()) if len(pts) else 0.0
            start += len(pts)
            if m > worst[face]:
                worst[face], worst_unit[face] = m, uid
        items.clear()

    for u in tqdm(units.values(), desc="measuring surface", unit="unit", disable=not progress):
        if u.V is None or u.F is None or len(u.F) == 0:
            continue
        for face, tree in trees.items():
            dist, idx = tree.query(u.V, distance_upper_bound=match)
            on = np.isfinite(dist)
            if not on.any():
                continue
            vertex_dev = max(vertex_dev, float(dist[on].max()))
            tri = u.F[on[u.F].all(axis=1)]
            if not len(tri):
                continue
            counts[face] += len(tri)
            P = u.V[tri]                                  # (m, 3, 3)
            UV = uv[idx[tri]]                             # (m, 3, 2)
            if closed:                                    # unwrap facets across the seam
                uc = UV[..., 0]
                lo = uc.max(1, keepdims=True) - uc > 0.5
                UV = UV.copy()
                UV[..., 0] = np.where(lo, uc + 1.0, uc)
            mids = [(0, 1), (1, 2), (2, 0)]
            pts = np.concatenate([P.mean(1)] + [0.5 * (P[:, i] + P[:, j]) for i, j in mids])
            puv = np.concatenate([UV.mean(1)] + [0.5 * (UV[:, i] + UV[:, j]) for i, j in mids])
            cen = np.tile(UV.mean(1), (4, 1))             # each sample's facet centroid
            pending[face].append((u.id, pts, puv[:, 0], puv[:, 1], cen[:, 0], cen[:, 1]))
            if sum(len(x[1]) for x in pending[face]) >= _BATCH:
                flush(face)
    for face in pending:
        flush(face)

    chord = float(model.design.unit.chord_tolerance)
    limit = SLACK * chord + 4.0 * ulp
    overall = max(worst.values())
    failures = []
    for face in ("front", "back"):
        # a face with no lattice facet (a planar face that the booleans re-triangulated around a
        # pocket) is counted as 0 facets measured, not as a finding
        if worst[face] > limit:
            failures.append(
                f"surface: {worst_unit[face]}: its {face} face deviates {worst[face]:.4g} mm from the "
                f"{'design surface' if face == 'front' else 'offset surface'}, more than the chord tolerance "
                f"{chord:.4g} mm")
    figures = {
        "method": "facet centroids and edge midpoints projected onto the exact surface (front: t = 0, "
                  "back: t = thickness)",
        "chord_tolerance": chord,
        "facets_measured": dict(counts),
        "samples": samples,
        "worst_front": worst["front"],
        "worst_back": worst["back"],
        "worst_deviation": overall,
        "worst_unit": worst_unit["front"] if worst["front"] >= worst["back"] else worst_unit["back"],
        "vertex_rounding": vertex_dev,
    }
    return figures, failures


__all__ = ["check_deviation"]
