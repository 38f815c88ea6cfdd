"""The weight-reducing pocket in the back of a unit (thesis 3.4.8) and the label area.

The pocket is a box in shell coordinates from the back face (t = thickness,
plus an overcut) down to ``(1 - void_depth) x thickness``. Its border is inset
from every side of the cell by ``void_ratio`` x that side's length (thesis:
length / 4), and never less than what keeps ``min_wall`` of material to the
tab roots and the notches on that side. Metric insets become parameter steps
with the largest gradient over the cell (the slowest surface speed), so
uneven parameterisations never shrink a wall.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from ..errors import DesignError
from ..grid import offset_reach
from ..surfaces.base import row_norms
from ..typology import unit_id
from .connectors import joint_gap, protrusion, tab_root


@dataclass(frozen=True)
class Pocket:
    u0: float
    u1: float
    v0: float
    v1: float
    t_floor: float       # t of the pocket floor (or of the back face when there is no void)
    t_top: float         # t of the pocket top (beyond the back face)
    width: float         # mm, along u at the floor
    height: float        # mm, along v at the floor
    # (|grad u|, |grad v|) at the box's centre on the floor, which limit width and height
    # (the label is mapped with them); None when the box is empty
    centre_gradients: tuple | None = None
    # mm, the shorter of the mean steps of the cell's lattice along u and v on the back face
    # (builder._label_edge: the edge length that keeps the chord tolerance)
    step: float = np.inf
    # the pocket's lattice (pocket_lattice), evaluated with the centre's gradients; None
    # for the label area of a unit without a void, or a box that is empty
    lattice: np.ndarray | None = field(default=None, compare=False, repr=False)


def _back_steps(model, row, col):
    """Lengths (mm) of the edges of the cell's lattice on its back face: along u (m, n+1)
    and along v (m+1, n). The pocket's width and height are its bottom and top (left and
    right) edges' mean lengths; the label's refinement length is their mean step."""
    back = model.cell_lattice(row, col)[:, :, 1]
    return row_norms(np.diff(back, axis=0)), row_norms(np.diff(back, axis=1))


def pocket_region(model, row: int, col: int, has: dict, void: bool) -> Pocket:
    """Parameter box of the pocket (void=True) or of the label area on the back face."""
    g = model.grid
    d = model.design
    T = model.thickness
    tol = d.connectors.tolerance
    wall = d.min_wall
    p = protrusion(model)
    r = tab_root(model)
    u0, u1 = g.u[col], g.u[col + 1]
    v0, v1 = g.v[row], g.v[row + 1]
    along_u, along_v = _back_steps(model, row, col)
    width = float(along_u[:, [0, -1]].sum(0).mean())      # the bottom and top edges
    height = float(along_v[[0, -1]].sum(1).mean())        # the left and right edges
    half_gap = 0.5 * joint_gap(model)   # sides set back by it; tabs rooted r past that, notches reach it further
    notch_in = p + tol + half_gap + wall
    root_in = r + half_gap + wall
    need = {
        "left": notch_in if has["left"] else wall,
        "right": root_in if has["right"] else wall,
        "bottom": notch_in if has["bottom"] else wall,
        "top": root_in if has["top"] else wall,
    }
    ratio = d.unit.void_ratio if void else 0.0
    inset = {
        "left": max(ratio * width, need["left"]),
        "right": max(ratio * width, need["right"]),
        "bottom": max(ratio * height, need["bottom"]),
        "top": max(ratio * height, need["top"]),
    }
    t_floor = (1.0 - d.unit.void_depth) * T if void else T
    top = offset_reach(T, d.unit.chord_tolerance)
    # slowest surface speed over the cell -> largest parameter step per mm (on a 5 x 5 grid)
    su = np.linspace(u0, u1, 5)
    sv = np.linspace(v0, v1, 5)
    gu, gv = model.shell.gradient_norms(su[None, :, None], sv[None, None, :], np.array([t_floor, T])[:, None, None])
    gmax_u, gmax_v = float(np.nanmax(gu)), float(np.nanmax(gv))
    pu0 = u0 + inset["left"] * gmax_u
    pu1 = u1 - inset["right"] * gmax_u
    pv0 = v0 + inset["bottom"] * gmax_v
    pv1 = v1 - inset["top"] * gmax_v
    if model.shell.folded:
        pu0, pu1, pv0, pv1 = _clear_of_folds(model, pu0, pu1, pv0, pv1)
    w = width - inset["left"] - inset["right"]
    h = height - inset["bottom"] - inset["top"]
    centre = lattice = None
    if pu1 > pu0 and pv1 > pv0:
        # the label is laid out in mm around the box's centre and mapped with the gradients
        # there (builder._label_solid): the room it has is the box's parameter span at that
        # scale. Where the surface speed varies over the cell (the insets above use the
        # slowest), that is less than the metric estimate, and a label sized by the latter
        # ran past the pocket's walls (sealed cavities under the floor).
        uc, vc = 0.5 * (pu0 + pu1), 0.5 * (pv0 + pv1)
        if void:
            # the pocket's lattice in the same evaluation of the surface
            lu, lv = _lattice_lines(model, row, col, pu0, pu1, pv0, pv1)
            lattice, (gc_u, gc_v) = model.shell.points_and_gradient_norms(
                lu[:, None, None], lv[None, :, None], np.array([t_floor, T, top]), uc, vc, t_floor)
        else:
            gc_u, gc_v = model.shell.gradient_norms(uc, vc, t_floor)
        centre = (float(gc_u), float(gc_v))
        w = min(w, (pu1 - pu0) / centre[0])
        h = min(h, (pv1 - pv0) / centre[1])
    if void and (pu1 <= pu0 or pv1 <= pv0 or min(w, h) < 2 * wall):
        raise DesignError(
            "unit.void",
            f"the pocket does not fit in unit {unit_id(row, col)} ({width:.1f} x {height:.1f} mm with "
            f"tabs and notches needing {max(inset['left'], inset['right']):.1f} / "
            f"{max(inset['bottom'], inset['top']):.1f} mm insets); set void = false, use fewer "
            "rows/columns, or a smaller void_ratio",
        )
    step = float(min(along_u.mean(), along_v.mean()))
    return Pocket(pu0, pu1, pv0, pv1, t_floor, top, max(w, 0.0), max(h, 0.0), centre, step, lattice)


def pocket_lattice(model, row, col, pk: Pocket) -> np.ndarray:
    """(A, B, 3, 3) lattice of the pocket, as dense as the cell's lattice, at three levels:
    the floor, the back face and the top beyond it. Levels (0, 2) are the block that is cut;
    levels (0, 1) are the part of it inside the unit (the removed volume). (pocket_region
    evaluates it with the box's centre, for a void.)"""
    if pk.lattice is not None:
        return pk.lattice
    su, sv = _lattice_lines(model, row, col, pk.u0, pk.u1, pk.v0, pk.v1)
    t = np.array([pk.t_floor, model.thickness, pk.t_top])
    return model.shell.points(su[:, None, None], sv[None, :, None], t)


def _lattice_lines(model, row, col, u0, u1, v0, v1):
    """The u and v lines of the pocket lattice over the box [u0, u1] x [v0, v1]."""
    g = model.grid
    if model.shell.folded:
        # a folded surface: the cell's own lattice lines inside the pocket (one on every
        # crease, see grid._with_creases) and its borders, so the pocket's facets follow the
        # body's; samples that straddle a fold would be offset along the normals of its two
        # sides, and within a thickness of a concave fold those offsets cross, leaving a
        # self-intersecting block (units pinched, or split by slivers)
        lu = np.asarray(g.lattice_u[g.col_index[col]:g.col_index[col + 1] + 1], float)
        lv = np.asarray(g.lattice_v[g.row_index[row]:g.row_index[row + 1] + 1], float)
        return _inside(lu, u0, u1), _inside(lv, v0, v1)
    m = int(g.col_index[col + 1] - g.col_index[col])
    n = int(g.row_index[row + 1] - g.row_index[row])
    return np.linspace(u0, u1, m + 1), np.linspace(v0, v1, n + 1)


def _inside(lattice: np.ndarray, lo: float, hi: float) -> np.ndarray:
    """``lo``, the lattice values strictly inside (lo, hi) (not within 1e-6 of the span of
    either end), ``hi``."""
    gap = 1e-6 * (hi - lo)
    inner = lattice[(lattice > lo + gap) & (lattice < hi - gap)]
    return np.concatenate([[lo], inner, [hi]])


def _keep_outs(model):
    """Per crease direction, (creases, (k, 2) keep-out before / after): see grid._keep_out."""
    cached = model.__dict__.get("_keep_outs")
    if cached is None:
        from ..grid import _keep_out

        reach = offset_reach(model.thickness, model.design.unit.chord_tolerance)
        cached = tuple((c, _keep_out(model.surface, model.sign, reach, c, along) if c.size else np.zeros((0, 2)))
                       for c, along in zip(model.shell.creases, (True, False)))
        model.__dict__["_keep_outs"] = cached
    return cached


def _clear_of_folds(model, u0, u1, v0, v1):
    """Pocket borders moved out of the zone beside a concave fold where no lattice line may
    lie (its offset would pass the mitre): each border moves onto the crease or to the
    zone's far edge, whichever shrinks the pocket."""
    (cu, ku), (cv, kv) = _keep_outs(model)

    def clear(lo, hi, creases, keep):
        for c, (a, b) in zip(creases, keep):
            if c - a < lo < c:
                lo = c
            elif c < lo < c + b:
                lo = c + b
            if c < hi < c + b:
                hi = c
            elif c - a < hi < c:
                hi = c - a
        return lo, hi

    u0, u1 = clear(u0, u1, cu, ku)
    v0, v1 = clear(v0, v1, cv, kv)
    return u0, u1, v0, v1
