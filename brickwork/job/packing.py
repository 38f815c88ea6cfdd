"""Packing units onto as few plates (print jobs) as possible (all lengths mm).

* :func:`pack_2d` (FDM, resin, concrete): footprint rectangles on the bed, a
  quarter turn allowed, ``spacing`` kept between any two. MaxRects with the
  best-short-side-fit rule (Jylänki, "A thousand ways to pack the bin", 2010),
  one plate at a time, largest footprints first.
* :func:`pack_3d` (powder): boxes in the build volume, in layers: the tallest
  remaining box sets a layer's height and the layer is filled in 2D as above;
  layers then go into plates first-fit by decreasing height.

Spacing is kept by packing every rectangle grown by ``spacing`` into a bed grown
by ``spacing``: two placed rectangles are then at least ``spacing`` apart and
each stays inside the real bed.

:func:`lower_bound` is the plate count no packing can beat: the total footprint
area (2D) or box volume (3D) over the plate's.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class Placement:
    """Where one item goes: ``plate`` (0-based), ``position`` (3,) of its box's minimum corner,
    ``turned`` (a quarter turn about the vertical), ``size`` (3,) of its box after the turn."""

    plate: int
    position: tuple
    turned: bool
    size: tuple


class MaxRects:
    """Free rectangles of one bin (``width`` x ``height``); ``insert`` places one rectangle."""

    def __init__(self, width: float, height: float):
        self.free = np.array([[0.0, 0.0, width, height]])

    def insert(self, w: float, h: float, allow_turn: bool = True):
        """Best-short-side-fit position ``(x, y, turned)`` for a ``w`` x ``h`` rectangle, or None."""
        f = self.free
        best = None
        for turned, (a, b) in ((False, (w, h)), (True, (h, w))):
            if turned and (not allow_turn or a == b):
                continue
            ok = (f[:, 2] >= a) & (f[:, 3] >= b)
            if not ok.any():
                continue
            dw, dh = f[:, 2] - a, f[:, 3] - b
            short = np.where(ok, np.minimum(dw, dh), np.inf)
            long = np.where(ok, np.maximum(dw, dh), np.inf)
            i = int(np.lexsort((f[:, 0], f[:, 1], long, short))[0])
            score = (short[i], long[i], f[i, 1], f[i, 0])
            if best is None or score < best[0]:
                best = (score, i, turned, a, b)
        if best is None:
            return None
        _, i, turned, a, b = best
        x, y = float(self.free[i, 0]), float(self.free[i, 1])
        self._split(x, y, a, b)
        return x, y, turned

    def could_hold(self, a: float, b: float) -> bool:
        """Whether some free rectangle holds ``a`` x ``b`` (a <= b), either way round."""
        fw, fh = self.free[:, 2], self.free[:, 3]
        return bool((((fw >= a) & (fh >= b)) | ((fw >= b) & (fh >= a))).any())

    def _split(self, x, y, w, h):
        f = self.free
        fx, fy, fw, fh = f.T
        hit = (fx < x + w) & (fx + fw > x) & (fy < y + h) & (fy + fh > y)
        keep = [f[~hit]]
        g = f[hit]
        gx, gy, gw, gh = g.T
        parts = [
            np.stack([gx, gy, x - gx, gh], axis=1),                       # left of it
            np.stack([np.full_like(gx, x + w), gy, gx + gw - (x + w), gh], axis=1),  # right
            np.stack([gx, gy, gw, y - gy], axis=1),                       # below
            np.stack([gx, np.full_like(gy, y + h), gw, gy + gh - (y + h)], axis=1),  # above
        ]
        for p in parts:
            keep.append(p[(p[:, 2] > 0) & (p[:, 3] > 0)])
        f = np.concatenate(keep)
        # drop rectangles inside another (and all but the first of equal ones)
        x0, y0 = f[:, 0], f[:, 1]
        x1, y1 = x0 + f[:, 2], y0 + f[:, 3]
        inside = ((x0[:, None] >= x0[None, :]) & (y0[:, None] >= y0[None, :])
                  & (x1[:, None] <= x1[None, :]) & (y1[:, None] <= y1[None, :]))
        np.fill_diagonal(inside, False)
        equal = inside & inside.T
        idx = np.arange(len(f))
        # i is redundant when inside some j, unless they are equal and i comes first
        redundant = (inside & ~(equal & (idx[:, None] < idx[None, :]))).any(axis=1)
        self.free = f[~redundant]


def _fill(order, dims2, width, height, spacing, allow_turn=True):
    """Place items of ``order`` (indices) in one bin; returns ({index: (x, y, turned)}, rest)."""
    bin_ = MaxRects(width + spacing, height + spacing)
    placed, rest, failed = {}, [], []
    small = np.sort(np.asarray([dims2[i] for i in order], dtype=np.float64), axis=1).min(axis=0)
    for k, i in enumerate(order):
        a, b = sorted(dims2[i])
        if any(a >= fa and b >= fb for fa, fb in failed):   # cannot fit where a smaller one did not
            rest.append(i)
            continue
        pos = bin_.insert(dims2[i][0] + spacing, dims2[i][1] + spacing, allow_turn)
        if pos is None:
            failed = [(fa, fb) for fa, fb in failed if not (fa >= a and fb >= b)] + [(a, b)]
            rest.append(i)
            if not bin_.could_hold(small[0] + spacing, small[1] + spacing):
                rest.extend(order[k + 1:])      # full: not even the smallest sides of any item fit
                break
        else:
            placed[i] = pos
    return placed, rest


def _check_sizes(sizes, bed):
    for i, s in enumerate(sizes):
        fits = all(x <= b for x, b in zip(s, bed)) or (
            len(s) >= 2 and s[0] <= bed[1] and s[1] <= bed[0] and all(x <= b for x, b in zip(s[2:], bed[2:])))
        if not fits:
            raise ValueError(f"item {i} ({' x '.join(f'{x:g}' for x in s)} mm) is larger than the bed")


def pack_2d(sizes, bed, spacing: float) -> list[Placement]:
    """Footprints (n, 3) boxes (x, y, height) on beds ``bed`` (x, y, z); one Placement per item."""
    sizes = [tuple(float(x) for x in s) for s in sizes]
    _check_sizes(sizes, bed)
    W, H = float(bed[0]), float(bed[1])
    order = sorted(range(len(sizes)), key=lambda i: (-round(sizes[i][0] * sizes[i][1], 9),
                                                     -round(max(sizes[i][:2]), 9), i))
    dims2 = [s[:2] for s in sizes]
    out: dict[int, Placement] = {}
    plate = 0
    while order:
        placed, order = _fill(order, dims2, W, H, spacing)
        if not placed:
            raise ValueError("internal error: an item fits the bed but not an empty plate")
        for i, (x, y, turned) in placed.items():
            sx, sy, sz = sizes[i]
            size = (sy, sx, sz) if turned else (sx, sy, sz)
            out[i] = Placement(plate, (x, y, 0.0), turned, size)
        plate += 1
    return [out[i] for i in range(len(sizes))]


def pack_3d(sizes, bed, spacing: float) -> list[Placement]:
    """Boxes (n, 3) in build volumes ``bed`` (x, y, z), in layers; one Placement per item."""
    sizes = [tuple(float(x) for x in s) for s in sizes]
    _check_sizes(sizes, bed)
    W, H, D = (float(b) for b in bed)
    order = sorted(range(len(sizes)), key=lambda i: (-round(sizes[i][2], 9),
                                                     -round(sizes[i][0] * sizes[i][1], 9), i))
    dims2 = [s[:2] for s in sizes]
    layers = []   # (height, {index: (x, y, turned)})
    while order:
        h = sizes[order[0]][2]
        placed, order = _fill(order, dims2, W, H, spacing)
        layers.append((h, placed))
    # layers into plates: first fit by decreasing height (they already come tallest first)
    plates: list[float] = []         # height used so far, spacing included
    where = []
    for h, _ in layers:
        for k, used in enumerate(plates):
            if used + h <= D + 1e-9:
                where.append((k, used))
                plates[k] = used + h + spacing
                break
        else:
            where.append((len(plates), 0.0))
            plates.append(h + spacing)
    out: dict[int, Placement] = {}
    for (h, placed), (k, z) in zip(layers, where):
        for i, (x, y, turned) in placed.items():
            sx, sy, sz = sizes[i]
            size = (sy, sx, sz) if turned else (sx, sy, sz)
            out[i] = Placement(k, (x, y, z), turned, size)
    return [out[i] for i in range(len(sizes))]


def lower_bound(sizes, bed, three_d: bool, spacing: float = 0.0) -> int:
    """No packing uses fewer plates: ceil(total footprint area / bed area), or volume / bed volume.

    With ``spacing`` every item and the bed are grown by it first (the packing
    problem with spacing is exactly the one of grown items in the grown bed),
    which gives a higher bound that is still one no packing can beat.
    """
    if len(sizes) == 0:
        return 0
    s = np.asarray(sizes, dtype=np.float64) + spacing
    b = np.asarray(bed, dtype=np.float64) + spacing
    if three_d:
        need = float(np.prod(s, axis=1).sum()) / float(np.prod(b))
    else:
        need = float((s[:, 0] * s[:, 1]).sum()) / float(b[0] * b[1])
    return max(1, math.ceil(need - 1e-9))


def plate_count(placements) -> int:
    return 1 + max(p.plate for p in placements) if placements else 0
