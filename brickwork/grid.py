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
"""

from __future__ import annotations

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
    for _ in range(3):
        worst = np.zeros((len(u) - 1, len(v) - 1))
        s, _, _, n = surface.frame(u[:, None], v[None, :])
        for t in (0.0, thickness):
            x = s + sign * t * n
            d = x[1:, 1:] - x[1:, :-1] - x[:-1, 1:] + x[:-1, :-1]   # ~ X_uv du dv per cell
            worst = np.maximum(worst, np.linalg.norm(d, axis=-1))
        sag = worst / (4.0 * nu[:, None] * nv[None, :])
        if sag.max() <= chord_tol:
            break
        k = np.ceil(np.sqrt(np.maximum(sag / chord_tol, 1.0))).astype(int)
        nu = np.minimum(np.maximum(nu, nu * k.max(axis=1)), MAX_SEGMENTS)
        nv = np.minimum(np.maximum(nv, nv * k.max(axis=0)), MAX_SEGMENTS)
    return nu, nv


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

    def lattice(breaks, counts):
        vals = []
        idx = [0]
        for i, n in enumerate(counts):
            a, b = breaks[i], breaks[i + 1]
            vals.append(a + (b - a) * np.arange(n) / n)
            idx.append(idx[-1] + n)
        vals.append(np.array([breaks[-1]]))
        return np.concatenate(vals), np.array(idx)

    lu, ci = lattice(u, nu)
    lv, ri = lattice(v, nv)
    return Grid(rows, columns, closed_u, u, v, lu, lv, ci, ri)
