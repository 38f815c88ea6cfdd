"""The unrolled elevation of the grid: where each cell corner goes on paper.

The surface is laid flat row line by row line (a row line is the isocurve
v = const between two rows, or the bottom or top edge):

* along each row line, the column boundaries are placed at their true arc
  length along that isocurve;
* going up a column boundary, each small step of the isocurve is split into its
  part along the surface's u direction and its part across it (within the
  tangent plane); the part across adds to the height, and on the left edge the
  part along shifts the whole next row line sideways (on a closed ring, which
  has no left edge, every row line is centred instead).

A flat design is drawn exactly (true shape, to scale); a developable one (a wall
curved in plan, a cone) is unrolled without stretching along the row lines; a
doubly curved one is approximated, every row line still at its true length.
Lengths are in millimetres; x to the right along u, y up along v.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

REFINE = 4  # samples per lattice step along every isocurve


@dataclass(frozen=True)
class Elevation:
    """Corner positions of every cell, unrolled (mm).

    Attributes
    ----------
    x, y : (rows + 1, columns + 1) float
        Position of the corner between row lines and column boundaries;
        cell (r, c) has corners (r, c), (r, c+1), (r+1, c+1), (r+1, c).
    exact : bool
        True when the layout follows the surface (False: a schematic grid of
        equal cells, used when the design surface cannot be rebuilt).
    """

    x: np.ndarray
    y: np.ndarray
    exact: bool = True

    def cell(self, r: int, c: int) -> np.ndarray:
        """(4, 2) corners of cell (r, c), counter-clockwise from bottom left."""
        i = [(r, c), (r, c + 1), (r + 1, c + 1), (r + 1, c)]
        return np.array([[self.x[a, b], self.y[a, b]] for a, b in i])


def _refined(t: np.ndarray, n: int = REFINE) -> np.ndarray:
    steps = np.linspace(0.0, 1.0, n + 1)[:-1]
    fine = (t[:-1, None] + np.diff(t)[:, None] * steps[None, :]).ravel()
    return np.concatenate([fine, t[-1:]])


def unrolled(model) -> Elevation:
    """The :class:`Elevation` of a :class:`~brickwork.model.Model`'s grid."""
    g = model.grid
    surf = model.surface
    uf = _refined(np.asarray(g.lattice_u, float))
    vf = _refined(np.asarray(g.lattice_v, float))
    ucol = uf[np.asarray(g.col_index) * REFINE]          # column boundaries, exactly g.u
    vrow = vf[np.asarray(g.row_index) * REFINE]

    # along each row line: arc length up to each column boundary
    pts = surf.evaluate(uf[None, :], vrow[:, None])                       # (R+1, nu, 3)
    seg = np.linalg.norm(np.diff(pts, axis=1), axis=-1)
    s = np.concatenate([np.zeros((len(vrow), 1)), np.cumsum(seg, axis=1)], axis=1)
    s = s[:, np.asarray(g.col_index) * REFINE]                            # (R+1, C+1)

    # up each column boundary: height across u, drift along u
    P, Su, _, _ = surf.frame(ucol[:, None], vf[None, :])                  # (C+1, nv, 3)
    d = np.diff(P, axis=1)
    uhat = Su[:, :-1] / np.maximum(np.linalg.norm(Su[:, :-1], axis=-1, keepdims=True), 1e-300)
    along = np.einsum("ijk,ijk->ij", d, uhat)
    across = np.linalg.norm(d - along[..., None] * uhat, axis=-1)
    height = np.concatenate([np.zeros((len(ucol), 1)), np.cumsum(across, axis=1)], axis=1)
    drift = np.concatenate([[0.0], np.cumsum(along[0])])
    idx = np.asarray(g.row_index) * REFINE
    y = height[:, idx].T                                                  # (R+1, C+1)
    if g.closed_u:   # a ring has no left edge to follow: centre every row line
        x = s - 0.5 * s[:, -1:]
    else:
        x = s + drift[idx][:, None]
    x = x - x.min()
    return Elevation(x=x, y=y, exact=True)


def schematic(rows: int, columns: int, width: float = 1.0, height: float = 1.0) -> Elevation:
    """Equal cells ``width`` x ``height``: the layout when the surface is not available."""
    x = np.tile(np.arange(columns + 1, dtype=float) * width, (rows + 1, 1))
    y = np.tile(np.arange(rows + 1, dtype=float)[:, None] * height, (1, columns + 1))
    return Elevation(x=x, y=y, exact=False)


def insertion_in_plane(model, units) -> np.ndarray:
    """Insertion directions seen in the elevation.

    Returns ``(n, 3)``: for each manifest entry, the components of its
    insertion direction along the surface's u direction (elevation x), across
    it within the tangent plane toward +v (elevation y), and along the surface
    normal, at the cell's centre.
    """
    g = model.grid
    r = np.array([e["row"] for e in units])
    c = np.array([e["column"] for e in units])
    um = 0.5 * (np.asarray(g.u)[c] + np.asarray(g.u)[c + 1])
    vm = 0.5 * (np.asarray(g.v)[r] + np.asarray(g.v)[r + 1])
    _, su, _, n = model.surface.frame(um, vm)
    uhat = su / np.linalg.norm(su, axis=-1, keepdims=True)
    vhat = np.cross(n, uhat)
    d = np.array([e["insertion_direction"] for e in units], dtype=float).reshape(-1, 3)
    d = d / np.maximum(np.linalg.norm(d, axis=-1, keepdims=True), 1e-300)
    return np.stack([np.einsum("ij,ij->i", d, uhat), np.einsum("ij,ij->i", d, vhat),
                     np.einsum("ij,ij->i", d, n)], axis=-1)


__all__ = ["Elevation", "unrolled", "schematic", "insertion_in_plane"]
