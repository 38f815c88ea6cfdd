"""Engraved labels: glyph outlines from the DejaVu font that ships inside matplotlib.

No font is downloaded at run time; outlines are cached per label text.
"""

from __future__ import annotations

from functools import lru_cache

import numpy as np

from ..surfaces.base import split_rows

_FONT = None
MAX_TEXT_HEIGHT_MM = 10.0   # big enough to read across a room; larger only costs triangles


def _font():
    global _FONT
    if _FONT is None:
        from matplotlib.font_manager import FontProperties

        _FONT = FontProperties(family="DejaVu Sans", weight="bold")
    return _FONT


@lru_cache(maxsize=None)
def _glyph(ch: str):
    """Contours of one character at unit font size and its advance width (cached: ids reuse
    the same few dozen characters)."""
    from matplotlib.textpath import TextPath, TextToPath

    polys = []
    for p in TextPath((0.0, 0.0), ch, size=1.0, prop=_font()).to_polygons():
        p = np.asarray(p, dtype=float)
        if len(p) > 1 and np.allclose(p[0], p[-1]):
            p = p[:-1]
        if len(p) >= 3:
            polys.append(p)
    width, _, _ = TextToPath().get_text_width_height_descent(ch, _font(), ismath=False)
    return tuple(polys), width / _font().get_size_in_points()


def _laid_out(text: str):
    """(points, sizes, bbox): the points (n, 2) of every closed contour of ``text`` at unit
    font size, laid out from cached glyphs one after another, the contours' sizes, and the
    points' (x0, y0, x1, y1). Held in one array, they are moved and scaled in one operation
    each, not contour by contour."""
    contours, shifts = [], []
    x = 0.0
    for ch in text:
        if ch.isspace():  # matplotlib raises on whitespace-only paths (GEOMETRY-NOTES)
            x += 0.35
            continue
        glyph, advance = _glyph(ch)
        contours.extend(glyph)
        shifts.extend([(x, 0.0)] * len(glyph))
        x += advance
    if not contours:
        raise ValueError("empty label")
    sizes = [len(p) for p in contours]
    points = np.concatenate(contours)
    points += np.repeat(np.array(shifts), sizes, axis=0)
    x0, y0 = points.min(0)
    x1, y1 = points.max(0)
    return points, sizes, (float(x0), float(y0), float(x1), float(y1))


def text_outline(text: str):
    """Closed glyph contours of ``text`` at unit font size, laid out from cached glyphs.

    Returns
    -------
    polygons : tuple of (k, 2) float arrays (even-odd fill gives the glyphs)
    bbox : (x0, y0, x1, y1)
    """
    points, sizes, bbox = _laid_out(text)
    return tuple(split_rows(points, sizes)), bbox


def fit_label(text: str, width: float, height: float, min_height: float):
    """Scale and centre the label to fit a width x height box (mm).

    The text runs along the width, or turned a quarter (reading upwards) when
    that lets it be larger, as on tall, narrow units.

    Returns (polygons in mm centred on the origin, text height) or None when
    the text would be smaller than ``min_height``.
    """
    points, sizes, (x0, y0, x1, y1) = _laid_out(text)
    tw, th = x1 - x0, y1 - y0
    along = min(0.8 * height / th, 0.85 * width / tw)
    turned = min(0.8 * width / th, 0.85 * height / tw)
    scale = min(max(along, turned), MAX_TEXT_HEIGHT_MM / th)
    if scale * th < min_height:
        return None
    cx, cy = (x0 + x1) / 2, (y0 + y1) / 2
    out = (points - (cx, cy)) * scale
    if turned > along:
        out = np.stack([-out[:, 1], out[:, 0]], axis=1)
    return split_rows(out, sizes), scale * th


def engraved_block(rings, box, depth: float, height: float, step: float = np.inf):
    """Closed mesh of a block with text engraved into its floor, built directly (no boolean).

    The block is ``box`` = (x0, y0, x1, y1) from z = ``depth`` (its floor) to
    ``depth + height``; the text's outline ``rings`` (counter-clockwise outer
    contours and clockwise holes, as :meth:`manifold3d.CrossSection.to_polygons`
    gives them; strictly inside the box) runs from the floor down to z = 0. Cut
    from a unit, it is the pocket and the label in one: the letters' walls meet the
    floor exactly, where a label solid crossing the pocket floor would leave the
    boolean to find (and triangulate) every crossing.

    The box's rim is divided into equal segments no longer than ``step`` along x and y,
    its top into a grid of them and its walls into upright quads, so that a block later
    bent onto a curved unit needs no refinement there (only the floor's triangles, between
    the rim and the letters, may still have longer edges in x, y).

    Returns (vertices (n, 3), triangles (m, 3)), outward-facing.
    """
    from manifold3d import triangulate

    rings = [np.asarray(r, dtype=np.float64) for r in rings]
    sizes = np.array([len(r) for r in rings])
    n = int(sizes.sum())
    x0, y0, x1, y1 = box
    nx = max(1, int(np.ceil((x1 - x0) / step)))
    ny = max(1, int(np.ceil((y1 - y0) / step)))
    xs, ys = np.linspace(x0, x1, nx + 1), np.linspace(y0, y1, ny + 1)
    k = 2 * (nx + ny)                                           # points on the rim
    top = depth + height
    # vertices: letters' bottoms 0 .. n-1, letters on the floor n .. 2n-1, the floor's
    # rim 2n .. 2n+k-1 (counter-clockwise from (x0, y0): bottom, right, top, left side),
    # the top's grid (nx+1) x (ny+1) from 2n+k, x-major
    verts = np.empty((2 * n + k + (nx + 1) * (ny + 1), 3))
    g = verts[:n, :2]
    np.concatenate(rings, out=g)
    verts[n:2 * n, :2] = g
    verts[:n, 2] = 0.0
    verts[n:2 * n + k, 2] = depth
    rim = verts[2 * n:2 * n + k, :2]
    a, b, c = nx, nx + ny, 2 * nx + ny
    rim[:a, 0], rim[:a, 1] = xs[:-1], y0
    rim[a:b, 0], rim[a:b, 1] = x1, ys[:-1]
    rim[b:c, 0], rim[b:c, 1] = xs[:0:-1], y1
    rim[c:, 0], rim[c:, 1] = x0, ys[:0:-1]
    grid = verts[2 * n + k:].reshape(nx + 1, ny + 1, 3)
    grid[..., 0] = xs[:, None]
    grid[..., 1] = ys[None, :]
    grid[..., 2] = top
    # each ring's edges i -> next(i); the solid lies to the left of every edge
    starts = np.cumsum(sizes) - sizes
    i = np.arange(n)
    nxt = i + 1
    nxt[starts + sizes - 1] = starts
    # the floor: the rim with the letters as holes (rings reversed), facing -z; polygon
    # point j of triangulate's numbering -> vertex: the rim's, then each reversed ring's,
    # whose point q is the ring's point (m - 1 - q): vertex n + s + m - 1 - (j - s)
    # for point j of the ring of m points from s
    floor = triangulate([rim.copy()] + [r[::-1] for r in rings])
    index = np.empty(k + n, dtype=np.int64)
    index[:k] = 2 * n + np.arange(k)
    index[k:] = n + np.repeat(2 * starts + sizes - 1, sizes) - i
    # the top grid's vertex of rim point j (same x, y): its (ix, iy) in the grid
    ix = np.concatenate([np.arange(nx), np.full(ny, nx), np.arange(nx, 0, -1), np.zeros(ny, int)])
    iy = np.concatenate([np.zeros(nx, int), np.arange(ny), np.full(nx, ny), np.arange(ny, 0, -1)])
    base = 2 * n + k
    cr = 2 * n + np.arange(k)
    crn = cr + 1
    crn[-1] = cr[0]
    up = base + ix * (ny + 1) + iy
    upn = np.concatenate([up[1:], up[:1]])
    q = base + (np.arange(nx)[:, None] * (ny + 1) + np.arange(ny)[None, :]).ravel()
    bottoms = triangulate(rings)
    floor = index[floor]
    # triangles (columns of corners), outward-facing: the letters' bottoms (facing -z),
    # the letters' walls, the floor (-z), the box's walls, the top (+z)
    corners = [
        [bottoms[:, 2], i, i, floor[:, 2], cr, cr, q, q],
        [bottoms[:, 1], nxt, nxt + n, floor[:, 1], crn, upn, q + ny + 1, q + ny + 2],
        [bottoms[:, 0], nxt + n, i + n, floor[:, 0], upn, up, q + ny + 2, q + 1],
    ]
    faces = np.empty((sum(len(p) for p in corners[0]), 3), dtype=np.int64)
    for j, column in enumerate(corners):
        np.concatenate(column, out=faces[:, j])
    return verts, faces
