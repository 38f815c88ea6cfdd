"""Bed fit before building: estimate cell boxes from the surface, choose or refuse a grid.

The estimate samples each cell of a candidate grid on a small lattice of its
design surface and offset surface (``SAMPLES`` x ``SAMPLES`` points on each),
adds the tabs it will carry (``protrusion x thickness`` beyond its right and
top interfaces, at the middle of the thickness), and bounds those points by
the better of the axis-aligned and principal-axes boxes, compared with the
bed side by side after sorting (a box fits in a box when its sorted sides do).
That box holds the sampled points, so it errs on the large side, except for
the curvature between samples, which the safety margin covers.

* :func:`resolve_grid` is ``[grid] fit = "bed"`` (CLI ``--fit-bed``): the
  fewest units rows x columns whose every estimated box fits the bed with
  ``safety_margin(printer)`` to spare.
* :func:`refuse_oversized` stops a build before any unit is made when a
  nominal cell (without tabs) cannot fit the bed even in its minimum-volume box.
* :func:`grid_suggestion` is the sentence the errors end with.

The units built are verified exactly afterwards, in their print orientation
(:mod:`brickwork.job.plates`).
"""

from __future__ import annotations

import math
from dataclasses import replace
from functools import lru_cache

import numpy as np

from brickwork.errors import DesignError

SAMPLES = 5                   # per cell side, edges included
SAFETY_FRACTION = 0.03        # of the bed's smallest side ...
SAFETY_MIN_MM = 2.0           # ... and at least this
MAX_SEARCH = 400              # rows or columns tried at most


def safety_margin(printer) -> float:
    """Room (mm) that ``fit = "bed"`` leaves between an estimated unit box and the bed."""
    return max(SAFETY_MIN_MM, SAFETY_FRACTION * min(printer.bed), printer.spacing / 2.0)


class CellEstimator:
    """Estimated boxes of the cells of any rows x columns grid of one design (mm)."""

    def __init__(self, design, surface):
        self.design = design
        self.surface = surface
        self.sign = -1.0 if design.unit.flip else 1.0
        self.T = design.unit.thickness
        self.tab = design.connectors.protrusion * self.T
        self.closed = bool(getattr(surface, "closed_u", False))
        self._breaks = lru_cache(maxsize=None)(self._breaks_uncached)

    def _breaks_uncached(self, count: int, along_u: bool) -> np.ndarray:
        if self.design.grid.spacing == "arc-length":
            from brickwork.grid import _arc_length_breaks

            return _arc_length_breaks(self.surface, count, along_u, max(513, 16 * count + 1))
        return np.linspace(0.0, 1.0, count + 1)

    def lengths(self) -> tuple[float, float]:
        """Longest isocurve along u and along v (mm)."""
        s = np.linspace(0.0, 1.0, 257)
        o = np.linspace(0.0, 1.0, 9)
        pu = self.surface.evaluate(s[:, None], o[None, :])
        pv = self.surface.evaluate(o[:, None], s[None, :])
        lu = np.linalg.norm(np.diff(pu, axis=0), axis=-1).sum(axis=0).max()
        lv = np.linalg.norm(np.diff(pv, axis=1), axis=-1).sum(axis=1).max()
        return float(lu), float(lv)

    def points(self, rows: int, columns: int, tabs: bool = True) -> np.ndarray:
        """(columns, rows, p, 3) sample points of every cell (mm), tabs included when ``tabs``."""
        k = SAMPLES
        u, v = self._breaks(columns, True), self._breaks(rows, False)
        frac = np.linspace(0.0, 1.0, k)
        U = (u[:-1, None] + np.diff(u)[:, None] * frac).ravel()
        W = (v[:-1, None] + np.diff(v)[:, None] * frac).ravel()
        s, su, sv, n = self.surface.frame(U[:, None], W[None, :])
        off = self.sign * n
        shape = (columns, k, rows, k, 3)
        pts = [s.reshape(shape), (s + self.T * off).reshape(shape)]
        if tabs:
            d = self.design.connectors.depth
            su_hat = su / np.maximum(np.linalg.norm(su, axis=-1, keepdims=True), 1e-300)
            sv_hat = sv / np.maximum(np.linalg.norm(sv, axis=-1, keepdims=True), 1e-300)
            for t in (0.5 * (1 - d) * self.T, 0.5 * (1 + d) * self.T):
                base = (s + t * off).reshape(shape)
                right = base + self.tab * su_hat.reshape(shape)
                top = base + self.tab * sv_hat.reshape(shape)
                mask_r = np.zeros(shape[:4] + (1,), dtype=bool)
                mask_t = np.zeros(shape[:4] + (1,), dtype=bool)
                last_c = columns if (self.closed and columns > 1) else columns - 1
                mask_r[:last_c, k - 1, :, 1:k - 1] = True
                mask_t[:, 1:k - 1, :rows - 1, k - 1] = True
                # points of cells without a tab on that side stay on the cell (no growth)
                pts.append(np.where(mask_r, right, base))
                pts.append(np.where(mask_t, top, base))
        P = np.stack(pts, axis=0)                          # (q, columns, k, rows, k, 3)
        P = P.transpose(1, 3, 0, 2, 4, 5)                  # (columns, rows, q, k, k, 3)
        return P.reshape(columns, rows, -1, 3)

    def boxes(self, rows: int, columns: int, tabs: bool = True) -> np.ndarray:
        """(columns, rows, 3) sorted sides (largest first) of each cell's estimated box (mm)."""
        P = self.points(rows, columns, tabs)
        aabb = np.ptp(P, axis=2)
        C = P - P.mean(axis=2, keepdims=True)
        _, _, axes = np.linalg.svd(C, full_matrices=False)          # (c, r, 3, 3)
        pca = np.ptp(np.einsum("crpk,crjk->crpj", C, axes), axis=2)
        a, b = -np.sort(-aabb, axis=-1), -np.sort(-pca, axis=-1)
        return np.where((np.prod(a, axis=-1) <= np.prod(b, axis=-1))[..., None], a, b)

    def worst_margin(self, rows: int, columns: int, bed) -> float:
        bed_sorted = -np.sort(-np.asarray(bed, dtype=np.float64))
        return float(np.min(bed_sorted - self.boxes(rows, columns)))


def _make_surface(design):
    from brickwork.surfaces import make_surface

    return make_surface(design.form)


def fewest_units(design, surface=None, margin: float | None = None):
    """(rows, columns, worst estimated margin mm) of the fewest-unit grid whose estimated boxes fit.

    Raises DesignError("printer") when no grid up to ``MAX_SEARCH`` rows and columns fits.
    """
    from brickwork.design import MAX_UNITS

    printer = design.printer
    surface = surface if surface is not None else _make_surface(design)
    est = CellEstimator(design, surface)
    margin = safety_margin(printer) if margin is None else margin
    bed = np.asarray(printer.bed, dtype=np.float64)
    lu, lv = est.lengths()
    if est.T + 2 * margin > float(bed.max()) and est.T > float(np.sort(bed)[1]):
        raise DesignError("printer", f"units {est.T:g} mm thick cannot fit the bed of {printer.name} "
                                     f"({' x '.join(f'{b:g}' for b in bed)} mm) whatever the grid")
    # a curved cell's arc may be longer than the bed's diagonal while its chord fits: start at 1
    c_lo = 3 if est.closed else 1
    r_lo = 1
    c_hi = min(MAX_SEARCH, max(c_lo, math.ceil(4 * lu / bed.min()) + 1))
    r_hi = min(MAX_SEARCH, max(r_lo, math.ceil(4 * lv / bed.min()) + 1))

    def fits(r, c):
        return est.worst_margin(r, c, bed) >= margin

    best = None
    for r in range(r_lo, r_hi + 1):
        if best is not None and r * c_lo > best[0]:
            break
        if not fits(r, c_hi):
            continue
        lo, hi = c_lo, c_hi                        # smallest c that fits, assuming more columns help
        while lo < hi:
            mid = (lo + hi) // 2
            if fits(r, mid):
                hi = mid
            else:
                lo = mid + 1
        n = r * lo
        m = est.worst_margin(r, lo, bed)
        if n <= MAX_UNITS and (best is None or n < best[0] or (n == best[0] and m > best[3] + 1e-9)):
            best = (n, r, lo, m)
    if best is None:
        raise DesignError("printer", f"no grid up to {r_hi} rows x {c_hi} columns gives units that fit the "
                                     f"bed of {printer.name} ({' x '.join(f'{b:g}' for b in bed)} mm) with "
                                     f"{margin:.3g} mm to spare; choose a larger printer or a thinner unit")
    return best[1], best[2], best[3]


def resolve_grid(design, surface=None):
    """``(design, surface)`` with rows and columns chosen when ``design.grid.fit == "bed"``.

    The chosen grid is put into the design (and so into the manifest), with a
    note saying what was chosen and why.
    """
    if getattr(design.grid, "fit", "none") != "bed":
        return design, surface
    surface = surface if surface is not None else _make_surface(design)
    margin = safety_margin(design.printer)
    rows, cols, worst = fewest_units(design, surface, margin)
    note = (f"grid chosen to fit the bed of {design.printer.name}: {rows} rows x {cols} columns = "
            f"{rows * cols} units, the fewest whose estimated boxes (tabs included) all fit with at least "
            f"{margin:.3g} mm to spare (tightest: {worst:.3g} mm); each built unit is then checked exactly")
    design = replace(design, grid=replace(design.grid, rows=rows, columns=cols),
                     notes=tuple(design.notes) + (note,))
    from brickwork.design.schema import _check_numbers

    _check_numbers(design)
    return design, surface


def grid_suggestion(design, model=None) -> str:
    """"the smallest grid that fits is R rows x C columns ..." (or why there is none)."""
    try:
        surface = model.surface if model is not None else None
        rows, cols, _ = fewest_units(design, surface, margin=0.0)
    except DesignError as exc:
        return exc.message
    g = design.grid
    return (f"the smallest grid whose units would fit is about {rows} rows x {cols} columns (this one is "
            f"{g.rows} x {g.columns}); set [grid] fit = \"bed\" (or --fit-bed) to choose it with a safety margin")


def _lattice_extents(model):
    """(columns, rows, 3) sorted sides of each cell's axis-aligned box, from the model's
    lattice (exact for the cell's body: its faces are flat between lattice points), or
    None for rings (whose last column wraps to the first lattice line)."""
    g = model.grid
    if g.closed_u:
        return None
    ri = np.asarray(g.row_index)
    blocks = []
    for c0, c1, inner, outer in model.column_blocks():      # lattice lines col_index[c0..c1]
        ci = np.asarray(g.col_index[c0:c1 + 1]) - g.col_index[c0]
        out = []
        for red, pick in ((np.minimum, np.minimum(inner, outer)), (np.maximum, np.maximum(inner, outer))):
            # per cell, lattice lines ci[k]..ci[k+1] inclusive (reduceat stops before ci[k+1])
            a = red(red.reduceat(pick, ci[:-1], axis=0), pick[ci[1:]])
            out.append(red(red.reduceat(a, ri[:-1], axis=1), a[:, ri[1:]]))
        blocks.append(out[1] - out[0])
    return -np.sort(-np.concatenate(blocks), axis=-1)


def refuse_oversized(model) -> None:
    """DesignError("grid") before building when a nominal cell cannot fit the bed in any orientation."""
    design = model.design
    printer = design.printer
    bed_sorted = -np.sort(-np.asarray(printer.bed, dtype=np.float64))
    ext = _lattice_extents(model)
    if ext is not None and np.all(bed_sorted - ext >= 0):
        return          # every cell's axis-aligned box already fits: nothing to estimate
    est = CellEstimator(design, model.surface)
    g = model.grid
    est._breaks = lambda count, along_u: np.asarray(g.u if along_u else g.v, dtype=np.float64)
    boxes = est.boxes(g.rows, g.columns, tabs=False)
    suspects = np.argwhere(np.min(bed_sorted - boxes, axis=-1) < 0)
    if not len(suspects):
        return
    import trimesh

    from brickwork.typology import unit_id

    bad = []
    for c, r in suspects:
        V, _ = model.cell_mesh(int(r), int(c))
        _, ext = trimesh.bounds.oriented_bounds(np.asarray(V, dtype=np.float64))
        ext = -np.sort(-np.asarray(ext))
        if np.min(bed_sorted - ext) < 0:
            bad.append((unit_id(int(r), int(c)), ext))
    if bad:
        shown = ", ".join(f"{i} ({' x '.join(f'{x:.1f}' for x in e)} mm)" for i, e in bad[:5])
        more = f" and {len(bad) - 5} more" if len(bad) > 5 else ""
        bed = " x ".join(f"{b:g}" for b in printer.bed)
        raise DesignError("grid", f"{len(bad)} unit(s) are larger than the bed of {printer.name} ({bed} mm) "
                                  f"in any orientation even without their tabs: {shown}{more}; "
                                  + grid_suggestion(design, model))
