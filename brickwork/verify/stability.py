"""Stability while stacking: each unit, when it is placed, rests on units below it.

A mason stacking dry units checks that each one sits on what is already there.
Here a unit of the bottom row stands on the ground; any other unit must touch,
over some area, a unit of a lower row that was placed before it (the unit
below, or a diagonal one). A unit without such contact would hang.

Contact area between two units X and Y from the files: the area of X's
triangles whose centroid lies within ``CONTACT_GAP`` x the connector tolerance
(plus the design's joint gap: a unit laid on a mortar bed rests on it) of
a triangle of Y facing the opposite way (shared interface faces are coincident
up to float32 rounding, which leaves hair gaps and crossings of a few float32
steps that a union of the solids would not merge; the notch walls lie a whole
tolerance away and do not count). A unit *rests* when its contact with placed
units below is at least ``MIN_CONTACT`` of its nominal bottom face (or of a
sixth of its surface area when the nominal cells are unavailable).
"""

from __future__ import annotations

import numpy as np

from brickwork.verify.joints import cells_around, joint_gap_mm

MIN_CONTACT = 0.01
CONTACT_GAP = 0.1     # x the connector tolerance
BELOW = ((-1, -1), (-1, 0), (-1, 1))


def _in_box(V, F, lo, hi):
    """Which triangles of (V, F) lie inside the box [lo, hi]: those whose three vertices do."""
    inside = np.all((V >= lo) & (V <= hi), axis=1)
    return inside[F[:, 0]] & inside[F[:, 1]] & inside[F[:, 2]]


def contact_area(xV, xF, yV, yF, gap: float) -> float:
    """Area (mm^2) of the faces of mesh x that lie within ``gap`` of mesh y, facing it.

    A triangle of x counts (all of its area) when its centroid lies within ``gap``
    of a triangle of y whose outward normal is opposite to its own (within 25 degrees).
    Only triangles inside the overlap of the two bounding boxes (grown by ``gap``)
    take part. The distance is measured only where it can decide: for a centroid and a
    facing triangle whose box (grown by ``gap``) holds the centroid.
    """
    from brickwork.verify.fit import closest_points

    lo = np.maximum(xV.min(0), yV.min(0)) - gap
    hi = np.minimum(xV.max(0), yV.max(0)) + gap
    if np.any(hi < lo):
        return 0.0
    xt, yt = xV[xF[_in_box(xV, xF, lo, hi)]], yV[yF[_in_box(yV, yF, lo, hi)]]
    if not len(xt) or not len(yt):
        return 0.0
    xn = np.cross(xt[:, 1] - xt[:, 0], xt[:, 2] - xt[:, 0])
    area = 0.5 * np.linalg.norm(xn, axis=1)
    xn /= np.maximum(2.0 * area, 1e-300)[:, None]
    yn = np.cross(yt[:, 1] - yt[:, 0], yt[:, 2] - yt[:, 0])
    yn /= np.maximum(np.linalg.norm(yn, axis=1), 1e-300)[:, None]
    cen = xt.mean(1)
    grow = gap * (1.0 + 1e-9)          # a centroid outside the grown box is farther than gap, rounding included
    ylo, yhi = yt.min(1) - grow, yt.max(1) + grow
    touching = np.zeros(len(xt), dtype=bool)
    step = max(1, 2_000_000 // len(yt))
    for i in range(0, len(xt), step):
        c = cen[i:i + step]
        cand = (xn[i:i + step] @ yn.T) < -0.9                     # opposite
        for d in range(3):
            cand &= (c[:, None, d] >= ylo[None, :, d]) & (c[:, None, d] <= yhi[None, :, d])
        r, t = np.nonzero(cand)
        if not len(r):
            continue
        p = c[r]
        q = closest_points(p, yt[t, 0], yt[t, 1], yt[t, 2])
        near = np.einsum("...i,...i->...", q - p, q - p) <= gap * gap
        touching[i + r[near]] = True
    return float(area[touching].sum())


def check_stability(units: dict, manifest: dict, bottom_area=None, progress: bool = False):
    """Which units would hang when placed in the recorded order.

    ``bottom_area(row, col)`` gives the nominal area (mm^2) of a cell's bottom face
    (None: use a sixth of the unit's surface area). Returns ``(figures, failures)``;
    figures: units_checked, on_ground, resting, hanging [ids], min_contact_ratio,
    min_contact_unit.
    """
    from tqdm import tqdm

    grid = manifest.get("grid", {})
    rows, columns = int(grid.get("rows", 0)), int(grid.get("columns", 0))
    closed_u = bool(grid.get("closed_u", False))
    tol = float(manifest["design"]["connectors"]["tolerance"])
    # with a joint gap a unit rests on the mortar bed: faces a gap apart are in contact
    reach = joint_gap_mm(manifest) + CONTACT_GAP * tol
    cells = {(u.row, u.column): u.id for u in units.values()}

    def order(u):
        o = u.info.get("order")
        return float(o) if isinstance(o, (int, float)) and not isinstance(o, bool) else None

    failures: list[str] = []
    hanging: list[str] = []
    checked = ground = resting = 0
    worst = None
    worst_unit = None
    for x in tqdm(units.values(), desc="checking stability", unit="unit", disable=not progress):
        if x.manifold is None or order(x) is None:
            continue
        checked += 1
        if x.row == 0:
            ground += 1
            continue
        below = [units[b] for b in cells_around(cells, x.row, x.column, rows, columns, closed_u, BELOW)]
        below = [y for y in below if y.row < x.row and y.manifold is not None and order(y) is not None
                 and order(y) < order(x)]
        area = sum(contact_area(x.V, x.F, y.V, y.F, reach) for y in below)
        ref = bottom_area(x.row, x.column) if bottom_area is not None else None
        if not ref or not np.isfinite(ref) or ref <= 0:
            ref = x.manifold.surface_area() / 6.0
        ratio = area / ref
        if worst is None or ratio < worst:
            worst, worst_unit = ratio, x.id
        if ratio >= MIN_CONTACT:
            resting += 1
        else:
            hanging.append(x.id)
            names = ", ".join(y.id for y in below) or "none placed before it"
            failures.append(
                f"stability: {x.id} would hang when placed: contact {area:.4g} mm^2 with the units below it "
                f"({names}) is {ratio:.2%} of its bottom face (at least {MIN_CONTACT:.0%} needed)")
    figures = {
        "units_checked": checked,
        "on_ground": ground,
        "resting": resting,
        "hanging": hanging,
        "min_contact_ratio": worst,
        "min_contact_unit": worst_unit,
        "min_contact_needed": MIN_CONTACT,
    }
    return figures, failures


__all__ = ["check_stability", "contact_area"]
