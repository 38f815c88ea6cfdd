"""The resolved model: a Design with its Surface, Grid and sample lattice.

``Model.from_design(design)`` builds the surface and the grid and evaluates
the lattice once; ``Model.from_manifest(manifest)`` rebuilds the same model
from a written ``manifest.json`` (``brickwork check`` re-reads the unit files
and only takes the nominal cells from the recorded design).
"""

from __future__ import annotations

from collections import OrderedDict
from functools import cached_property

import numpy as np

from .grid import Grid, make_grid
from .unit.block import block_mesh
from .unit.shell import Shell


class Model:
    """Surface + grid + lattice of one design (all lengths mm).

    Attributes
    ----------
    design : Design
    surface : Surface
    grid : Grid
    shell : Shell
    inner, outer : (nu, nv, 3) float
        Lattice points on the design surface (t = 0) and its offset (t = thickness).
    """

    def __init__(self, design, surface=None):
        from .surfaces import make_surface

        self.design = design
        self.surface = surface if surface is not None else make_surface(design.form)
        self.sign = -1.0 if design.unit.flip else 1.0
        self.thickness = design.unit.thickness
        self.shell = Shell(self.surface, self.sign, self.thickness)
        self.grid: Grid = make_grid(
            self.surface, design.grid.rows, design.grid.columns, design.grid.spacing,
            self.thickness, self.sign, design.unit.chord_tolerance,
        )
        # mortar joint / print oversize: each unit gives up half of it on every side it
        # shares with a neighbour, so the assembly keeps its design size
        self.joint_gap = float(getattr(design.printer, "joint_gap", 0.0) or 0.0)

    # -- the sample lattice -------------------------------------------------
    # Evaluated where it is needed: a worker evaluates the cells it builds (its memory does
    # not grow with the grid), whole-lattice figures run over blocks of columns, and the
    # full arrays (``inner``, ``outer``) exist only for what needs them all (the check).
    # A point's value does not depend on the batch it is evaluated in (every evaluation is
    # per point), so neighbours share their interface points exactly.

    _BLOCK_POINTS = 1 << 14      # points per block of whole-grid figures (their temporaries: a few MiB)

    def _lattice_uv(self, i0: int, i1: int, j0: int, j1: int):
        """(u, v) of lattice lines i0..i1 and j0..j1 (inclusive)."""
        g = self.grid
        u = np.array(g.lattice_u[i0:i1 + 1], dtype=float)
        v = np.asarray(g.lattice_v[j0:j1 + 1], dtype=float)
        if g.closed_u and i1 == len(g.lattice_u) - 1:
            u[-1] = g.lattice_u[0]      # the seam: the last lattice column is the first one, exactly
        return u, v

    def _lattice(self, i0: int, i1: int, j0: int, j1: int):
        """(inner, outer) lattice points of lattice lines i0..i1 x j0..j1 (inclusive)."""
        u, v = self._lattice_uv(i0, i1, j0, j1)
        return self._inner_outer(u[:, None], v[None, :])

    def _inner_outer(self, u, v):
        """(inner, outer) lattice points at parameters (u, v) (broadcast together): the
        surface and its offset by the thickness (mitred on crease lines)."""
        s, _, _, n = self.surface.frame(u, v)
        n = self.shell.mitred(u, v, n)   # on crease lines
        return s, s + self.sign * self.thickness * n

    def column_blocks(self):
        """Yield (c0, c1, inner, outer): the lattice of columns c0..c1-1 (lattice lines
        col_index[c0]..col_index[c1] inclusive, every row), a few tens of thousands of
        points at a time."""
        g = self.grid
        if "_whole" in self.__dict__:
            yield 0, g.columns, self.inner, self.outer
            return
        nv = len(g.lattice_v)
        ci = np.asarray(g.col_index)
        c0 = 0
        while c0 < g.columns:
            c1 = c0 + 1
            while c1 < g.columns and (ci[c1 + 1] - ci[c0] + 1) * nv <= self._BLOCK_POINTS:
                c1 += 1
            inner, outer = self._lattice(int(ci[c0]), int(ci[c1]), 0, nv - 1)
            yield c0, c1, inner, outer
            c0 = c1

    @cached_property
    def _whole(self):
        """(inner, outer) of the whole grid, joined from the column blocks (which share their
        boundary lattice line: it is kept once)."""
        parts = [(inner, outer) for _, _, inner, outer in self.column_blocks()]
        inner = np.concatenate([p[0][:-1] for p in parts[:-1]] + [parts[-1][0]])
        outer = np.concatenate([p[1][:-1] for p in parts[:-1]] + [parts[-1][1]])
        assert len(inner) == int(self.grid.col_index[-1]) + 1
        return inner, outer

    @property
    def inner(self) -> np.ndarray:
        """(nu, nv, 3) lattice points on the design surface (t = 0), the whole grid."""
        return self._whole[0]

    @property
    def outer(self) -> np.ndarray:
        """(nu, nv, 3) lattice points on the offset surface (t = thickness), the whole grid."""
        return self._whole[1]

    @cached_property
    def reach(self) -> float:
        """Largest |coordinate| of the lattice (mm)."""
        return max(float(max(np.abs(a).max(), np.abs(b).max())) for _, _, a, b in self.column_blocks())

    @classmethod
    def from_design(cls, design) -> "Model":
        return cls(design)

    @classmethod
    def from_manifest(cls, manifest: dict) -> "Model":
        from .design import design_from_dict

        return cls(design_from_dict(manifest["design"]))

    @property
    def rows(self) -> int:
        return self.grid.rows

    @property
    def columns(self) -> int:
        return self.grid.columns

    def neighbour(self, row: int, col: int, side: str):
        """(row, col) of the neighbour on ``side`` ("left", "right", "below", "above") or None."""
        g = self.grid
        if side == "below":
            return (row - 1, col) if row > 0 else None
        if side == "above":
            return (row + 1, col) if row < g.rows - 1 else None
        step = -1 if side == "left" else 1
        c = col + step
        if g.closed_u:
            if g.columns < 2:
                return None
            return (row, c % g.columns)
        return (row, c) if 0 <= c < g.columns else None

    def order(self, row: int, col: int) -> int:
        """Placement index: bottom row first, left to right."""
        return row * self.grid.columns + col

    # Per-process caches of the unit builder, kept for the cells of one tile of work
    # (a unit's build asks for its own and its neighbours' cells a dozen times, and the
    # joints it shares with them): dropped between tiles so that memory stays flat.
    _TILE_CACHES = ("_joints", "_insertion", "_tab_solids", "_cells")
    _CELLS_KEPT = 256         # the cell cache is also bounded (the check walks every cell)

    def drop_caches(self) -> None:
        """Forget the per-tile caches (joints, insertion directions, tab solids, cells)."""
        for name in self._TILE_CACHES:
            self.__dict__.pop(name, None)

    def _cell(self, row: int, col: int, lat=None):
        """[lattice, body or None] of a cell, from a small LRU cache (arrays read-only);
        ``lat``: the cell's lattice, evaluated by the caller (:meth:`cell_lattices`)."""
        cache = self.__dict__.get("_cells")
        if cache is None:
            cache = self.__dict__["_cells"] = OrderedDict()
        key = (row, col)
        hit = cache.get(key)
        if hit is not None:
            cache.move_to_end(key)
            return hit
        if lat is None:
            lat = self._inset_lattice(row, col) if self.joint_gap > 0.0 else self._plain_lattice(row, col)
        lat.flags.writeable = False
        hit = cache[key] = [lat, None]
        if len(cache) > self._CELLS_KEPT:
            cache.popitem(last=False)
        return hit

    def cell_lattices(self, cells) -> list:
        """:meth:`cell_lattice` of several cells; the plain lattices not cached yet are
        evaluated together, in one surface evaluation (the same points, bit for bit: every
        evaluation is per point), rather than one small evaluation per cell."""
        cache = self.__dict__.get("_cells") or {}
        todo = [c for c in dict.fromkeys(cells) if c not in cache]
        if len(todo) > 1 and self.joint_gap == 0.0 and "_whole" not in self.__dict__:
            g = self.grid
            grids = [self._lattice_uv(int(g.col_index[c]), int(g.col_index[c + 1]),
                                      int(g.row_index[r]), int(g.row_index[r + 1])) for r, c in todo]
            u = np.concatenate([np.repeat(u, len(v)) for u, v in grids])
            v = np.concatenate([np.repeat(v[None], len(u), axis=0).ravel() for u, v in grids])
            s, outer = self._inner_outer(u, v)
            at = 0
            for (row, col), (cu, cv) in zip(todo, grids):
                k = len(cu) * len(cv)
                lat = np.empty((len(cu), len(cv), 2, 3))
                lat[:, :, 0] = s[at:at + k].reshape(len(cu), len(cv), 3)
                lat[:, :, 1] = outer[at:at + k].reshape(len(cu), len(cv), 3)
                self._cell(row, col, lat)
                at += k
        return [self.cell_lattice(*c) for c in cells]

    def cell_lattice(self, row: int, col: int) -> np.ndarray:
        """(m+1, n+1, 2, 3) lattice points of a cell: u, v, t in {0, thickness} (read-only).

        With a ``joint_gap`` the cell is inset by half the gap on every side that
        has a neighbour (see :meth:`_inset_lattice`); free edges keep the design's.
        """
        return self._cell(row, col)[0]

    def _plain_lattice(self, row: int, col: int) -> np.ndarray:
        g = self.grid
        i0, i1 = int(g.col_index[col]), int(g.col_index[col + 1])
        j0, j1 = int(g.row_index[row]), int(g.row_index[row + 1])
        if "_whole" in self.__dict__:
            return np.stack([self.inner[i0:i1 + 1, j0:j1 + 1], self.outer[i0:i1 + 1, j0:j1 + 1]], axis=2)
        inner, outer = self._lattice(i0, i1, j0, j1)
        return np.stack([inner, outer], axis=2)

    def _inset_lattice(self, row: int, col: int) -> np.ndarray:
        """The cell's lattice with each interface side moved into the cell by joint_gap / 2.

        A side u = u0 moves to u0 + h |grad u| at every lattice point of it, front and
        back separately (|grad u| at depth t is the parameter step per millimetre
        across u faces, :meth:`Shell.gradient_norms`), so the side lies h mm inside the
        design's (to first order) at both faces; the interior lattice lines are spread
        linearly between the moved sides. Neighbours thus face each other across the
        whole gap, and a free edge stays where the design puts it.
        """
        g = self.grid
        h = 0.5 * self.joint_gap
        i0, i1 = g.col_index[col], g.col_index[col + 1]
        j0, j1 = g.row_index[row], g.row_index[row + 1]
        u = np.asarray(g.lattice_u[i0:i1 + 1], float)
        v = np.asarray(g.lattice_v[j0:j1 + 1], float)
        U, V, T = np.meshgrid(u, v, np.array([0.0, self.thickness]), indexing="ij")
        gu, gv = self.shell.gradient_norms(U, V, T)
        has = {s: self.neighbour(row, col, s) is not None for s in ("left", "right", "below", "above")}
        dl = h * gu[0] if has["left"] else np.zeros_like(gu[0])        # (n+1, 2)
        dr = h * gu[-1] if has["right"] else np.zeros_like(gu[-1])
        db = h * gv[:, 0] if has["below"] else np.zeros_like(gv[:, 0])  # (m+1, 2)
        dt = h * gv[:, -1] if has["above"] else np.zeros_like(gv[:, -1])
        su = ((u - u[0]) / (u[-1] - u[0]))[:, None, None]
        sv = ((v - v[0]) / (v[-1] - v[0]))[None, :, None]
        lo_u, hi_u = u[0] + dl[None], u[-1] - dr[None]
        lo_v, hi_v = v[0] + db[:, None], v[-1] - dt[:, None]
        Ui = lo_u + su * (hi_u - lo_u)
        Vi = lo_v + sv * (hi_v - lo_v)
        cu, cv = self.shell.creases      # lattice lines on a crease stay on it (see Shell.mitred)
        if cu.size:
            keep = np.isin(u, cu)[:, None, None] & (Ui > lo_u) & (Ui < hi_u)
            Ui = np.where(keep, u[:, None, None], Ui)
        if cv.size:
            keep = np.isin(v, cv)[None, :, None] & (Vi > lo_v) & (Vi < hi_v)
            Vi = np.where(keep, v[None, :, None], Vi)
        if not (np.isfinite(Ui).all() and np.isfinite(Vi).all()) or (hi_u <= lo_u).any() or (hi_v <= lo_v).any():
            from .errors import DesignError
            from .typology import unit_id

            raise DesignError(
                "printer.joint_gap",
                f"{self.joint_gap:g} mm leaves no room in unit {unit_id(row, col)}: the gap is as wide as "
                "the unit or the surface is degenerate there; use a smaller joint_gap or fewer rows/columns")
        return self.shell.points(Ui, Vi, T)

    def cell_mesh(self, row: int, col: int):
        """Nominal cell body (no connectors): (vertices (n,3) float64 mm, faces (m,3) int64)."""
        v, f, _ = self.cell_body(row, col)
        return v, f

    def cell_body(self, row: int, col: int):
        """(vertices, faces, tags) of the nominal cell with block face tags (A = u, B = v, C = t);
        read-only arrays."""
        hit = self._cell(row, col)
        if hit[1] is None:
            body = block_mesh(hit[0])
            for a in body:
                a.flags.writeable = False
            hit[1] = body
        return hit[1]

    @cached_property
    def bbox_diagonal(self) -> float:
        lo, hi = np.full(3, np.inf), np.full(3, -np.inf)
        for _, _, a, b in self.column_blocks():
            for pts in (a, b):
                lo = np.minimum(lo, pts.reshape(-1, 3).min(0))
                hi = np.maximum(hi, pts.reshape(-1, 3).max(0))
        return float(np.linalg.norm(hi - lo))
