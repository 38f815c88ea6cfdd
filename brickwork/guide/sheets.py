"""Splitting the elevation into sheets that print legibly, and placing them on paper.

A sheet is a landscape drawing area of at most :data:`BOX_W` x :data:`BOX_H`
mm, which fits A4 (277 x 190 mm inside 10 mm margins) and US Letter (259 x 196
mm). Cells are drawn to one scale per sheet; a grid whose cells would come out
smaller than :data:`MIN_CELL_W` x :data:`MIN_CELL_H` on one sheet is cut into
blocks of rows and columns, one sheet each, taken in placement order (bottom
rows first, left to right).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

BOX_W, BOX_H = 250.0, 165.0          # mm of paper: the whole SVG of a sheet
MARGIN_L, MARGIN_R, MARGIN_T, MARGIN_B = 8.0, 9.0, 3.0, 7.0
MIN_CELL_W, MIN_CELL_H = 17.0, 11.0  # mm of paper: room for id, step, plate and arrow


@dataclass(frozen=True)
class Sheet:
    """Rows r0..r1-1 and columns c0..c1-1 drawn at ``scale`` paper mm per model mm."""

    number: int
    r0: int
    r1: int
    c0: int
    c1: int
    scale: float
    x0: float          # model x, y at the drawing's left and top edges
    y1: float
    width: float       # paper mm of the whole SVG
    height: float

    def paper(self, x, y):
        """Model (x, y) in mm -> paper (X, Y) in mm, y down."""
        return (MARGIN_L + (np.asarray(x) - self.x0) * self.scale,
                MARGIN_T + (self.y1 - np.asarray(y)) * self.scale)


def _fit(elev, r0, r1, c0, c1, number) -> Sheet:
    x = elev.x[r0:r1 + 1, c0:c1 + 1]
    y = elev.y[r0:r1 + 1, c0:c1 + 1]
    bw = max(float(x.max() - x.min()), 1e-9)
    bh = max(float(y.max() - y.min()), 1e-9)
    box_w = BOX_W - MARGIN_L - MARGIN_R
    box_h = BOX_H - MARGIN_T - MARGIN_B
    scale = min(box_w / bw, box_h / bh)
    return Sheet(number, r0, r1, c0, c1, scale, float(x.min()), float(y.max()),
                 MARGIN_L + bw * scale + MARGIN_R, MARGIN_T + bh * scale + MARGIN_B)


def cell_sizes(elev) -> tuple[np.ndarray, np.ndarray]:
    """(widths, heights) of every cell in model mm: mean of its two edges each way."""
    w = 0.5 * (np.diff(elev.x, axis=1)[:-1] + np.diff(elev.x, axis=1)[1:])
    h = 0.5 * (np.diff(elev.y, axis=0)[:, :-1] + np.diff(elev.y, axis=0)[:, 1:])
    return np.abs(w), np.abs(h)


def plan(elev) -> list[Sheet]:
    """The sheets of an elevation, in placement order."""
    rows, cols = elev.x.shape[0] - 1, elev.x.shape[1] - 1
    whole = _fit(elev, 0, rows, 0, cols, 1)
    w, h = cell_sizes(elev)
    # a few odd small cells should not multiply the sheets: the tenth percentile decides
    need = max(MIN_CELL_W / max(float(np.percentile(w, 10)), 1e-9),
               MIN_CELL_H / max(float(np.percentile(h, 10)), 1e-9))
    if whole.scale >= need:
        return [whole]
    box_w = BOX_W - MARGIN_L - MARGIN_R
    box_h = BOX_H - MARGIN_T - MARGIN_B
    per_c = max(1, min(cols, math.floor(box_w / (float(np.mean(w)) * need))))
    per_r = max(1, min(rows, math.floor(box_h / (float(np.mean(h)) * need))))
    per_c = math.ceil(cols / math.ceil(cols / per_c))     # even blocks: no thin last sheet
    per_r = math.ceil(rows / math.ceil(rows / per_r))
    out = []
    for r0 in range(0, rows, per_r):
        for c0 in range(0, cols, per_c):
            out.append(_fit(elev, r0, min(rows, r0 + per_r), c0, min(cols, c0 + per_c), len(out) + 1))
    return out


def overview(elev) -> Sheet:
    """The whole grid on one sheet (number 0)."""
    rows, cols = elev.x.shape[0] - 1, elev.x.shape[1] - 1
    return _fit(elev, 0, rows, 0, cols, 0)


__all__ = ["Sheet", "plan", "overview", "cell_sizes", "BOX_W", "BOX_H"]
