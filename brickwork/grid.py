"""Division of a surface along isocurves into rows x columns cells.

The cell boundaries are isocurves u = const (between columns) and v = const
(between rows). With ``spacing = "arc-length"`` the boundaries are placed at
equal arc length along the isocurves (averaged over the surface, as the
thesis's divide function does on each curve); with ``"parameter"`` at equal
parameter steps.

Inside every cell the surface is sampled on a tensor lattice whose density
follows a chord tolerance: the samples of a column are shared by every cell
of that column, and those of a row by every cell of the row, so neighbouring
units see exactly the same points on their common interface.

The density is first estimated from second differences (sag along u, along v,
and the twist of a facet), each within the tolerance on its own; then the
facets the units are made of (each lattice quad split along its (i, j) -
(i + 1, j + 1) diagonal, on the design surface and on its offset) are measured:
the edge midpoints and triangle centroids are projected onto the exact surface
(as ``brickwork.verify.deviation`` does). On a facet's diagonal the sags of both
directions and the twist add up, so a lattice that keeps each within the
tolerance can leave the diagonal at up to three times it; columns and rows whose
facets stand off by more are refined until none does (or MAX_SEGMENTS).
"""

from __future__ import annotations

import functools
from dataclasses import dataclass

import numpy as np

MAX_SEGMENTS = 48  # per cell edge; a finer need means the grid is too coarse


@dataclass(frozen=True)
class Grid:
    """Cell boundaries and sample lattice in parameter space.

    Attributes
    ----------
    rows, columns : int
    closed_u : bool
        The grid wraps in u: column ``columns - 1`` is followed by column 0.
    u : (columns + 1,) float
        Column boundaries, u[0] = 0, u[-1] = 1.
    v : (rows + 1,) float
        Row boundaries.
    lattice_u : (nu,) float
        All sample u values, boundaries included, increasing.
    lattice_v : (nv,) float
    col_index : (columns + 1,) int
        Index into lattice_u of each column boundary.
    row_index : (rows + 1,) int
    """

    rows: int
    columns: int
    closed_u: bool
    u: np.ndarray
    v: np.ndarray
    lattice_u: np.ndarray
    lattice_v: np.ndarray
    col_index: np.ndarray
    row_index: np.ndarray

    def column_of(self, c: int) -> int:
        """Column index with wrap-around on closed grids (None-free: caller checks range)."""
        return c % self.columns if self.closed_u else c


def _cumulative_length(points: np.ndarray, axis: int) -> np.ndarray:
    seg = np.linalg.norm(np.diff(points, axis=axis), axis=-1)
    shape = list(seg.shape)
    shape[axis] = 1
    return np.concatenate([np.zeros(shape), np.cumsum(seg, axis=axis)], axis=axis)


def _arc_length_breaks(surface, count: int, along_u: bool, samples: int) -> np.ndarray:
    """Parameter values dividing the mean isocurve into ``count`` equal lengths."""
    s = np.linspace(0.0, 1.0, samples)
    other = np.linspace(0.0, 1.0, 17)
    if along_u:
        pts = surface.evaluate(s[:, None], other[None, :])  # (samples, 17, 3)
        cum = _cumulative_length(pts, axis=0).mean(axis=1)
    else:
        pts = surface.evaluate(other[:, None], s[None, :])  # (17, samples, 3)
        cum = _cumulative_length(pts, axis=1).mean(axis=0)
    cum = cum / cum[-1]
    targets = np.linspace(0.0, 1.0, count + 1)
    breaks = np.interp(targets, cum, s)
    breaks[0], breaks[-1] = 0.0, 1.0
    return breaks


def _segments_needed(surface, sign, thickness, breaks, along_u, chord_tol, dense_per_cell=8):
    """Segments per cell along one direction so that chords stay within chord_tol.

    The sag of a chord over a parameter step h is about |X''| h^2 / 8; X''
    is estimated by second differences on a dense sampling of the inner and
    the offset surface along several isocurves.
    """
    ncell = len(breaks) - 1
    k = dense_per_cell
    # dense parameter samples inside each cell: (ncell, k+1)
    frac = np.linspace(0.0, 1.0, k + 1)
    dense = breaks[:-1, None] + (breaks[1:] - breaks[:-1])[:, None] * frac[None, :]
    flat = dense.ravel()
    other = np.linspace(0.0, 1.0, 9)
    if along_u:
        s, _, _, n = surface.frame(flat[:, None], other[None, :])
    else:
        s, _, _, n = surface.frame(other[None, :], flat[:, None])
    # s: (len(flat), 9, 3)
    worst = np.zeros(ncell)
    for t in (0.0, thickness):
        x = (s + sign * t * n).reshape(ncell, k + 1, len(other), 3)
        h = (breaks[1:] - breaks[:-1]) / k
        d2 = x[:, 2:] - 2 * x[:, 1:-1] + x[:, :-2]  # ~ X'' h^2
        acc = np.linalg.norm(d2, axis=-1).max(axis=(1, 2)) / np.maximum(h, 1e-300) ** 2
        worst = np.maximum(worst, acc)
    width = breaks[1:] - breaks[:-1]
    need = np.sqrt(worst * width**2 / (8.0 * chord_tol))
    return np.clip(np.ceil(need).astype(int), 1, MAX_SEGMENTS)


def _twist_segments(surface, sign, thickness, u, v, nu, nv, chord_tol):
    """Refine columns and rows where a facet's diagonal leaves the surface.

    A twisted cell (a non-planar quad, a saddle) is not flat between its
    isocurves: the two triangles of a facet meet the true surface only along
    their edges, and its middle stands off by |X_uv| du dv / 4. Both directions
    of such cells are split until that stays within the chord tolerance.
    """
    worst = np.zeros((len(u) - 1, len(v) - 1))
    step = max(1, _STANDOFF_BLOCK // len(v))     # cell corners in blocks of columns (memory flat)
    for i in range(0, len(u) - 1, step):
        s, _, _, n = surface.frame(u[i:i + step + 1, None], v[None, :])
        for t in (0.0, thickness):
            x = s + sign * t * n
            d = x[1:, 1:] - x[1:, :-1] - x[:-1, 1:] + x[:-1, :-1]   # ~ X_uv du dv per cell
            worst[i:i + step] = np.maximum(worst[i:i + step], np.linalg.norm(d, axis=-1))
    for _ in range(3):
        sag = worst / (4.0 * nu[:, None] * nv[None, :])
        if sag.max() <= chord_tol:
            break
        k = np.ceil(np.sqrt(np.maximum(sag / chord_tol, 1.0))).astype(int)
        nu = np.minimum(np.maximum(nu, nu * k.max(axis=1)), MAX_SEGMENTS)
        nv = np.minimum(np.maximum(nv, nv * k.max(axis=0)), MAX_SEGMENTS)
    return nu, nv


REFINE_TARGET = 1.0    # x chord tolerance: what the measured facets are refined to (the check allows 1.01)
_REFINE_ROUNDS = 6
CREASE_MIN = 1.5       # x target: below it a cell is a crease only if refining does not help at all
_GN_STEPS = 2


def _lattice(breaks, counts):
    """Sample values with ``counts[i]`` equal steps in cell i, and the index of every break."""
    vals = []
    idx = [0]
    for i, n in enumerate(counts):
        a, b = breaks[i], breaks[i + 1]
        vals.append(a + (b - a) * np.arange(n) / n)
        idx.append(idx[-1] + n)
    vals.append(np.array([breaks[-1]]))
    return np.concatenate(vals), np.array(idx)


def _standoff_folded(shell, closed_u, surface, sign, t, p, u, v, bound):
    """:func:`_standoff_smooth` on a folded surface: to each sample's own strip's sheet."""
    from .unit.shell import project_on_sheets, sheet, strips

    shape = p.shape[:-1]
    p, u, v = p.reshape(-1, 3), np.broadcast_to(u, shape).ravel(), np.broadcast_to(v, shape).ravel()
    bounds = (strips(shell.creases[0], u), strips(shell.creases[1], v))
    d = np.linalg.norm(p - sheet(shell, u, v, np.full_like(u, t), bounds), axis=-1)
    far = d > bound
    if far.any():
        cut = tuple((lo if lo is None else lo[far], hi if hi is None else hi[far]) for lo, hi in bounds)
        d[far] = np.minimum(d[far], project_on_sheets(shell, closed_u, p[far], u[far], v[far], t, cut))
    return d.reshape(shape)


def _standoff_smooth(surface, sign, t, p, u, v, bound):
    """Distances (...,) from points p (..., 3) to the face X(., ., t), starting from (u, v).

    The distance to X(u, v) is an upper bound; only points farther than ``bound`` from it
    are projected (Gauss-Newton in the tangent plane, _GN_STEPS steps) for the true figure.
    """
    s, _, _, n = surface.frame(u, v)
    d = np.linalg.norm(p - (s + sign * t * n), axis=-1)
    far = d > bound
    if not far.any():
        return d
    pf, uf, vf = p[far], u[far], v[far]
    for _ in range(_GN_STEPS):
        s, su, sv, n = surface.frame(uf, vf)
        r = pf - (s + sign * t * n)
        a, b, c = (su * su).sum(-1), (su * sv).sum(-1), (sv * sv).sum(-1)
        ru, rv = (su * r).sum(-1), (sv * r).sum(-1)
        det = a * c - b * b
        det = np.where(np.abs(det) > 0, det, 1.0)
        uf = np.clip(uf + (c * ru - b * rv) / det, 0.0, 1.0)
        vf = np.clip(vf + (a * rv - b * ru) / det, 0.0, 1.0)
    s, _, _, n = surface.frame(uf, vf)
    d[far] = np.minimum(d[far], np.linalg.norm(pf - (s + sign * t * n), axis=-1))
    return d


def facet_standoff(surface, sign, thickness, lu, lv, bound=0.0, shell=None):
    """Measured stand-off (mm) of the lattice's facets from the surface and its offset.

    Returns ``(eu, ev, ed)``: per quad (len(lu) - 1, len(lv) - 1), the worst over both faces
    of its u-edge midpoints, of its v-edge midpoints, and of its diagonal midpoint and two
    triangle centroids (quad (i, j) split along (i, j) - (i + 1, j + 1), as the units are).
    Figures up to ``bound`` may be upper bounds (the distance to the surface point at the
    sample's parameters, not projected). With the ``shell`` of a folded surface the lattice
    points on crease lines are offset along their mitre (:meth:`Shell.mitred`), as the units'
    are, and every sample is measured against its own strip's sheet (:func:`sheet`), as
    ``brickwork check`` measures it (the lattice must have a line on every crease).
    """
    lu, lv = np.asarray(lu, float), np.asarray(lv, float)
    # in blocks of lattice columns (every value is per point: the same figures), so the
    # measurement's temporaries stay a few MiB however large the grid
    step = max(1, _STANDOFF_BLOCK // max(len(lv), 1))
    if len(lu) - 1 > step:
        parts = [_facet_standoff(surface, sign, thickness, lu[i:i + step + 1], lv, bound, shell)
                 for i in range(0, len(lu) - 1, step)]
        return tuple(np.concatenate([p[k] for p in parts]) for k in range(3))
    return _facet_standoff(surface, sign, thickness, lu, lv, bound, shell)


_STANDOFF_BLOCK = 1 << 14      # lattice points per block of facet_standoff


def _facet_standoff(surface, sign, thickness, lu, lv, bound, shell=None):
    U, V = np.meshgrid(lu, lv, indexing="ij")
    s, _, _, n = surface.frame(U, V)
    folded = shell is not None and shell.folded
    if folded:
        n = shell.mitred(U, V, n)
        _standoff = functools.partial(_standoff_folded, shell, bool(getattr(surface, "closed_u", False)))
    else:
        _standoff = _standoff_smooth
    du, dv = np.diff(lu)[:, None], np.diff(lv)[None, :]
    u0, v0 = lu[:-1, None] + 0 * dv, lv[None, :-1] + 0 * du
    shape = (len(lu) - 1, len(lv) - 1)
    eu, ev, ed = np.zeros(shape), np.zeros(shape), np.zeros(shape)
    for t in (0.0, thickness):
        X = s + sign * t * n
        uh = 0.5 * (U[1:] + U[:-1])
        e = _standoff(surface, sign, t, 0.5 * (X[1:] + X[:-1]), uh, V[1:], bound)        # (nu-1, nv)
        eu = np.maximum(eu, np.maximum(e[:, 1:], e[:, :-1]))
        e = _standoff(surface, sign, t, 0.5 * (X[:, 1:] + X[:, :-1]), U[:, 1:], 0.5 * (V[:, 1:] + V[:, :-1]), bound)
        ev = np.maximum(ev, np.maximum(e[1:], e[:-1]))
        x00, x10, x01, x11 = X[:-1, :-1], X[1:, :-1], X[:-1, 1:], X[1:, 1:]
        for p, a, b in (((x00 + x11) / 2, 0.5, 0.5), ((x00 + x10 + x11) / 3, 2 / 3, 1 / 3),
                        ((x00 + x11 + x01) / 3, 1 / 3, 2 / 3)):
            ed = np.maximum(ed, _standoff(surface, sign, t, p, u0 + a * du, v0 + b * dv, bound))
    return eu, ev, ed


def _quad_factors(eu, ev, ed, target):
    """Per quad, the refinement factors (fu, fv) >= 1 that bring it to ``target``.

    The edge sags scale with the square of their step; a diagonal or centroid that stands
    off e_d with edge sags A (along u) and B (along v) is modelled as A x^2 + B y^2 + C x y
    (x, y: the fractions of the steps kept, C = e_d - A - B >= 0 the twist), and gets the
    largest x y on that ellipse (the fewest new facets), no fraction above 1."""
    fu = np.sqrt(np.maximum(eu / target, 1.0))
    fv = np.sqrt(np.maximum(ev / target, 1.0))
    bad = ed > target
    if bad.any():
        A, B = eu[bad] + 1e-12 * target, ev[bad] + 1e-12 * target
        C = np.maximum(ed[bad] - A - B, 0.0)
        xy = target / (2.0 * np.sqrt(A * B) + C)
        x = np.sqrt(xy) * (B / A) ** 0.25
        y = np.sqrt(xy) * (A / B) ** 0.25
        hi_x, hi_y = x > 1.0, y > 1.0          # that direction is fine as it is: solve for the other
        y = np.where(hi_x, _root(B, C, A - target), y)
        x = np.where(hi_y, _root(A, C, B - target), x)
        x, y = np.clip(x, 1e-3, 1.0), np.clip(y, 1e-3, 1.0)
        fu[bad] = np.maximum(fu[bad], 1.0 / x)
        fv[bad] = np.maximum(fv[bad], 1.0 / y)
    return fu, fv


def _refine_measured(surface, sign, thickness, nu, nv, chord_tol, lattice, shell=None):
    """Refine columns / rows until every facet lies within REFINE_TARGET x chord_tol.

    Each round measures the facets (:func:`facet_standoff`) and asks, per grid cell, for the
    segments that bring its quads to the target (:func:`_quad_factors`); a column takes the
    most its cells ask for (rows likewise). Refinement has to pay: a cell still above the
    target after being refined whose stand-off fell by less than two thirds of the promised
    factor (in log terms: it fell linearly or not at all, as at a crease of the surface or a
    jump in its offset, which no lattice fixes; a cell within CREASE_MIN x the target has only
    to fall by 3 %) is a crease: its requests are withdrawn, and
    it keeps the counts it started with. So smooth surfaces are refined to the target and
    creased ones cost at most one round of trial.

    ``lattice(nu, nv) -> (lu, ci, lv, ri)`` makes the lattice that is measured, the one the
    units get (equal steps, :func:`_lattice`); on a folded surface with a line on
    every fold (:func:`_with_creases`), measured with the folded ``shell`` as the check
    measures it (:func:`facet_standoff`), so that facets beside a fold are refined like any
    other (a fold inside a facet is what the pay test above withdraws; the units have none).
    """
    target = REFINE_TARGET * chord_tol
    n0u, n0v = np.array(nu, dtype=int), np.array(nv, dtype=int)
    nu, nv = n0u.copy(), n0v.copy()
    want_u = np.broadcast_to(n0u[:, None], (len(n0u), len(n0v))).copy()     # (columns, rows)
    want_v = np.broadcast_to(n0v[None, :], (len(n0u), len(n0v))).copy()
    crease = np.zeros(want_u.shape, dtype=bool)
    prev = None                                                            # (stand-off, nu, nv)
    for _ in range(_REFINE_ROUNDS):
        lu, ci, lv, ri = lattice(nu, nv)
        cell, ku, kv = _cell_standoff(surface, sign, thickness, lu, ci, lv, ri, target, shell)
        if prev is not None:
            e0, pu, pv = prev
            refined = (nu[:, None] != pu[:, None]) | (nv[None, :] != pv[None, :])
            # a cell well above the target must fall by two thirds of the promised factor; one
            # just above it (where the counts' rounding decides) only has to fall at all
            paid = np.where(e0 > CREASE_MIN * target,
                            cell <= np.exp(np.log(np.maximum(e0, 1e-300)) / 3.0 + 2.0 * np.log(target) / 3.0),
                            cell < 0.97 * e0)
            new = (e0 > target) & (cell > target) & refined & ~paid & ~crease
            crease |= new
            want_u[new], want_v[new] = n0u[np.nonzero(new)[0]], n0v[np.nonzero(new)[1]]
        over = (cell > target) & ~crease
        if over.any():
            ask_u = np.ceil(nu[:, None] * ku - 1e-9).astype(int)
            ask_v = np.ceil(nv[None, :] * kv - 1e-9).astype(int)
            want_u = np.where(over, np.maximum(want_u, ask_u), want_u)
            want_v = np.where(over, np.maximum(want_v, ask_v), want_v)
        new_u = np.minimum(np.maximum(n0u, np.where(crease, 0, want_u).max(axis=1)), MAX_SEGMENTS)
        new_v = np.minimum(np.maximum(n0v, np.where(crease, 0, want_v).max(axis=0)), MAX_SEGMENTS)
        if np.array_equal(new_u, nu) and np.array_equal(new_v, nv):
            break
        prev = (cell, nu, nv)
        nu, nv = new_u, new_v
    return nu, nv


def _cell_standoff(surface, sign, thickness, lu, ci, lv, ri, target, shell):
    """Per grid cell (columns, rows): the worst measured stand-off of its facets and the
    refinement factors (ku, kv) its quads ask for (:func:`_quad_factors`; 1 where the cell
    is within the target). Measured in blocks of whole columns of cells, each reduced to its
    cells at once, so that no array of every facet of the grid is ever held (the figures are
    per point and per cell: the same as measuring the whole lattice in one go)."""
    columns, rows = len(ci) - 1, len(ri) - 1
    cell = np.zeros((columns, rows))
    ku, kv = np.ones((columns, rows)), np.ones((columns, rows))
    per_column = max(1, _STANDOFF_BLOCK // max(len(lv), 1))       # lattice columns per block
    c0 = 0
    while c0 < columns:
        c1 = c0 + 1
        while c1 < columns and ci[c1 + 1] - ci[c0] <= per_column:
            c1 += 1
        i0, i1 = int(ci[c0]), int(ci[c1])
        eu, ev, ed = facet_standoff(surface, sign, thickness, lu[i0:i1 + 1], lv, target, shell)
        starts = np.asarray(ci[c0:c1]) - i0
        worst = np.maximum(np.maximum(eu, ev), ed)
        cell[c0:c1] = np.maximum.reduceat(np.maximum.reduceat(worst, starts, axis=0), ri[:-1], axis=1)
        if (cell[c0:c1] > target).any():
            fu, fv = _quad_factors(eu, ev, ed, target)
            ku[c0:c1] = np.maximum.reduceat(np.maximum.reduceat(fu, starts, axis=0), ri[:-1], axis=1)
            kv[c0:c1] = np.maximum.reduceat(np.maximum.reduceat(fv, starts, axis=0), ri[:-1], axis=1)
        c0 = c1
    return cell, ku, kv


def _root(a, b, c):
    """Positive root of a y^2 + b y + c = 0 (c < 0), elementwise; 1 where there is none (c >= 0)."""
    disc = np.sqrt(np.maximum(b * b - 4.0 * a * c, 0.0))
    with np.errstate(divide="ignore", invalid="ignore"):
        y = np.where(a > 0, (-b + disc) / (2.0 * np.where(a > 0, a, 1.0)), -c / np.where(b > 0, b, 1.0))
    return np.where(c < 0, y, 1.0)


def make_grid(surface, rows: int, columns: int, spacing: str, thickness: float, sign: float,
              chord_tolerance: float) -> Grid:
    """Divide ``surface`` into a Grid (see module docstring)."""
    closed_u = bool(getattr(surface, "closed_u", False))
    if spacing == "arc-length":
        u = _arc_length_breaks(surface, columns, True, max(513, 16 * columns + 1))
        v = _arc_length_breaks(surface, rows, False, max(513, 16 * rows + 1))
    else:
        u = np.linspace(0.0, 1.0, columns + 1)
        v = np.linspace(0.0, 1.0, rows + 1)
    nu = _segments_needed(surface, sign, thickness, u, True, chord_tolerance)
    nv = _segments_needed(surface, sign, thickness, v, False, chord_tolerance)
    nu, nv = _twist_segments(surface, sign, thickness, u, v, nu, nv, chord_tolerance)
    cu, cv = surface.creases() if hasattr(surface, "creases") else (np.empty(0), np.empty(0))
    folds, shell = [None, None], None
    if len(cu) or len(cv):
        # a line on every fold that matters, none within the keep-out beside a concave one,
        # measured and refined as the units get it (the deepest offset any solid of a unit
        # reaches is the pocket's top, see unit/void.py)
        from .unit.shell import Shell

        reach = offset_reach(thickness, chord_tolerance)
        for k, (c, along, breaks) in enumerate(((cu, True, u), (cv, False, v))):
            c = _significant(surface, reach, c, along) if len(c) else c
            if len(c):
                folds[k] = (breaks, c, _keep_out(surface, sign, reach, c, along))
        shell = Shell(surface, sign, thickness)

    def lattice(nu, nv):
        out = []
        for counts, breaks, fold in ((nu, u, folds[0]), (nv, v, folds[1])):
            vals, index = _lattice(breaks, counts)
            if fold is not None:
                vals, index = _with_creases(vals, *fold)
            out += [vals, index]
        return tuple(out)

    nu, nv = _refine_measured(surface, sign, thickness, nu, nv, chord_tolerance, lattice, shell)
    lu, ci, lv, ri = lattice(nu, nv)
    return Grid(rows, columns, closed_u, u, v, lu, lv, ci, ri)


def _crease_sides(surface, c, along_u, samples=9):
    """Both sides of crease ``c`` at ``samples`` points along it: (n_lo, n_hi, x_lo, x_hi),
    the unit normals and the derivatives across the crease just before and just after it."""
    a = np.linspace(0.0, 1.0, samples)
    out = []
    for d in (-1e-7, 1e-7):
        pu, pv = (np.full_like(a, c + d), a) if along_u else (a, np.full_like(a, c + d))
        _, su, sv, n = surface.frame(pu, pv)
        out.append((n, su if along_u else sv))
    (n_lo, x_lo), (n_hi, x_hi) = out
    return n_lo, n_hi, x_lo, x_hi


def _fold_angles(surface, creases, along_u):
    """(k,) largest angle (rad) between the normals on either side of each crease."""
    out = np.zeros(len(creases))
    for k, c in enumerate(np.asarray(creases, float)):
        n_lo, n_hi, _, _ = _crease_sides(surface, c, along_u)
        out[k] = float(np.arccos(np.clip(np.einsum("ij,ij->i", n_lo, n_hi), -1.0, 1.0)).max())
    return out


def _significant(surface, reach, creases, along_u):
    """The creases whose fold matters: an offset of ``reach`` mm moves the mitre by at least a
    micrometre (a polyline point that is nearly on a straight stretch folds by far less, and
    taking it as a crease would only put lines, and clashes, where there is nothing to fold)."""
    creases = np.asarray(creases, float)
    return creases[reach * np.tan(0.5 * _fold_angles(surface, creases, along_u)) >= 1e-3]


def _keep_out(surface, sign, reach, creases, along_u):
    """(k, 2) parameter distances before / after each crease that must hold no lattice line.

    On the side a fold turns towards (a concave fold for the offset), the offsets of the two
    faces meet at the mitre, ``reach x tan(angle / 2)`` mm short of where each face's own
    offset would end: a lattice line closer than that to the crease would be offset past
    the mitre, and the offset facets between them would fold over (a self-intersecting
    solid). Convex folds need none (their offsets part, and the mitre closes the gap)."""
    out = np.zeros((len(creases), 2))
    for k, c in enumerate(np.asarray(creases, float)):
        n_lo, n_hi, x_lo, x_hi = _crease_sides(surface, c, along_u)
        half = 0.5 * np.arccos(np.clip(np.einsum("ij,ij->i", n_lo, n_hi), -1.0, 1.0))
        concave = sign * np.einsum("ij,ij->i", n_hi - n_lo, x_lo) < 0
        depth = np.where(concave, reach * np.tan(np.minimum(half, 1.5)), 0.0)   # mm
        out[k] = 1.05 * np.array([np.max(depth / np.linalg.norm(x, axis=1)) for x in (x_lo, x_hi)])
    return out


def offset_reach(thickness: float, chord_tolerance: float) -> float:
    """The deepest offset any solid of a unit reaches: the pocket's top, beyond the back face
    by a tenth of the thickness (at least 5 x the chord tolerance) so that it cuts cleanly."""
    return thickness + max(0.1 * thickness, 5.0 * chord_tolerance)


_SNAP = 0.2       # x lattice step: a line that close to a crease moves onto it


def _with_creases(vals, breaks, creases, keep_out=None):
    """Lattice values with a line on every crease (a polyline corner, a C0 knot), and the
    index of every break: facets then never straddle a fold (which no density cures),
    and the offset of the crease line is mitred (:meth:`Shell.mitred`). A crease within a
    fifth of a step of a lattice line moves that line onto it, so that no sliver of facets
    lies beside a fold (a cell boundary stays; within a hundredth of a step it is the fold's line).
    Lines within ``keep_out`` (:func:`_keep_out`) of a concave crease are dropped."""
    vals = np.array(vals, dtype=float)
    fixed = np.isin(vals, breaks)
    creases = np.asarray(creases, float)
    if keep_out is not None:
        drop = np.zeros(len(vals), bool)
        for c, (lo, hi) in zip(creases, keep_out):
            near = lambda x: ((x > c - lo) & (x < c)) | ((x > c) & (x < c + hi))   # noqa: E731
            drop |= near(vals)
            clash = np.concatenate([np.asarray(breaks, float)[near(np.asarray(breaks, float))],
                                    creases[near(creases)]])
            if clash.size:
                from .errors import DesignError

                what = "a cell boundary" if np.isin(clash, breaks).any() else "another fold"
                raise DesignError(
                    "unit.thickness",
                    f"the surface folds towards its offset side at parameter {c:.4g} (a polyline corner or "
                    f"a C0 knot) and {what} lies within thickness x tan(fold / 2) of it (at {clash[0]:.4g}): "
                    "the back of the units would fold over itself there; use a thinner unit, flip = true, "
                    "corners of the two curves at the same place along the wall, other rows/columns, or "
                    "smooth curves (degree 3)")
        vals = vals[~drop | fixed]
        fixed = np.isin(vals, breaks)
    add = []
    for c in creases:
        if not (vals[0] < c < vals[-1]):
            continue
        k = int(np.searchsorted(vals, c))
        step = vals[k] - vals[k - 1]
        near = k if vals[k] - c <= c - vals[k - 1] else k - 1
        off = abs(vals[near] - c)
        if fixed[near]:
            if off > 1e-2 * step:       # (within a hundredth of a step the boundary is the fold's line)
                add.append(c)
        elif off > _SNAP * step:
            add.append(c)
        else:
            vals[near] = c
    vals = np.unique(np.concatenate([vals, add]))
    return vals, np.searchsorted(vals, breaks)
