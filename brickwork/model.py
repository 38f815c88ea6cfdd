"""The resolved model: a Design with its Surface, Grid and sample lattice.

``Model.from_design(design)`` builds the surface and the grid and evaluates
the lattice once; ``Model.from_manifest(manifest)`` rebuilds the same model
from a written ``manifest.json`` (``brickwork check`` re-reads the unit files
and only takes the nominal cells from the recorded design).
"""

from __future__ import annotations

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
        g = self.grid
        s, _, _, n = self.surface.frame(g.lattice_u[:, None], g.lattice_v[None, :])
        if g.closed_u:  # the seam: the last lattice column is the first one, exactly
            s[-1] = s[0]
            n[-1] = n[0]
        self.inner = s
        self.outer = s + self.sign * self.thickness * n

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

    def cell_lattice(self, row: int, col: int) -> np.ndarray:
        """(m+1, n+1, 2, 3) lattice points of a cell: u, v, t in {0, thickness}."""
        g = self.grid
        i0, i1 = g.col_index[col], g.col_index[col + 1]
        j0, j1 = g.row_index[row], g.row_index[row + 1]
        return np.stack([self.inner[i0:i1 + 1, j0:j1 + 1], self.outer[i0:i1 + 1, j0:j1 + 1]], axis=2)

    def cell_mesh(self, row: int, col: int):
        """Nominal cell body (no connectors): (vertices (n,3) float64 mm, faces (m,3) int64)."""
        v, f, _ = self.cell_body(row, col)
        return v, f

    def cell_body(self, row: int, col: int):
        """(vertices, faces, tags) of the nominal cell with block face tags (A = u, B = v, C = t)."""
        return block_mesh(self.cell_lattice(row, col))

    @cached_property
    def bbox_diagonal(self) -> float:
        pts = np.concatenate([self.inner.reshape(-1, 3), self.outer.reshape(-1, 3)])
        return float(np.linalg.norm(pts.max(0) - pts.min(0)))
