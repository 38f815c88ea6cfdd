"""Engraved labels: glyph outlines from the DejaVu font that ships inside matplotlib.

No font is downloaded at run time; outlines are cached per label text.
"""

from __future__ import annotations

from functools import lru_cache

import numpy as np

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


def text_outline(text: str):
    """Closed glyph contours of ``text`` at unit font size, laid out from cached glyphs.

    Returns
    -------
    polygons : tuple of (k, 2) float arrays (even-odd fill gives the glyphs)
    bbox : (x0, y0, x1, y1)
    """
    polys = []
    x = 0.0
    for ch in text:
        if ch.isspace():  # matplotlib raises on whitespace-only paths (GEOMETRY-NOTES)
            x += 0.35
            continue
        glyph, advance = _glyph(ch)
        polys.extend(p + (x, 0.0) for p in glyph)
        x += advance
    if not polys:
        raise ValueError("empty label")
    allp = np.concatenate(polys)
    x0, y0 = allp.min(0)
    x1, y1 = allp.max(0)
    return tuple(polys), (float(x0), float(y0), float(x1), float(y1))


def fit_label(text: str, width: float, height: float, min_height: float):
    """Scale and centre the label to fit a width x height box (mm).

    The text runs along the width, or turned a quarter (reading upwards) when
    that lets it be larger, as on tall, narrow units.

    Returns (polygons in mm centred on the origin, text height) or None when
    the text would be smaller than ``min_height``.
    """
    polys, (x0, y0, x1, y1) = text_outline(text)
    tw, th = x1 - x0, y1 - y0
    along = min(0.8 * height / th, 0.85 * width / tw)
    turned = min(0.8 * width / th, 0.85 * height / tw)
    scale = min(max(along, turned), MAX_TEXT_HEIGHT_MM / th)
    if scale * th < min_height:
        return None
    cx, cy = (x0 + x1) / 2, (y0 + y1) / 2
    out = [(p - (cx, cy)) * scale for p in polys]
    if turned > along:
        out = [np.stack([-q[:, 1], q[:, 0]], axis=1) for q in out]
    return [np.ascontiguousarray(q) for q in out], scale * th


def engraved_block(rings, box, depth: float, height: float):
    """Closed mesh of a block with text engraved into its floor, built directly (no boolean).

    The block is ``box`` = (x0, y0, x1, y1) from z = ``depth`` (its floor) to
    ``depth + height``; the text's outline ``rings`` (counter-clockwise outer
    contours and clockwise holes, as :meth:`manifold3d.CrossSection.to_polygons`
    gives them; strictly inside the box) runs from the floor down to z = 0. Cut
    from a unit, it is the pocket and the label in one: the letters' walls meet the
    floor exactly, where a label solid crossing the pocket floor would leave the
    boolean to find (and triangulate) every crossing.

    Returns (vertices (n, 3), triangles (m, 3)), outward-facing.
    """
    from manifold3d import triangulate

    rings = [np.asarray(r, dtype=np.float64) for r in rings]
    sizes = [len(r) for r in rings]
    n = sum(sizes)
    g = np.concatenate(rings)                                   # (n, 2)
    x0, y0, x1, y1 = box
    rect = np.array([[x0, y0], [x1, y0], [x1, y1], [x0, y1]], dtype=np.float64)
    top = depth + height
    verts = np.concatenate([
        np.column_stack([g, np.zeros(n)]),                      # letters' bottoms: 0 .. n-1
        np.column_stack([g, np.full(n, depth)]),                # letters on the floor: n .. 2n-1
        np.column_stack([rect, np.full(4, depth)]),             # floor corners: 2n .. 2n+3
        np.column_stack([rect, np.full(4, top)]),               # top corners: 2n+4 .. 2n+7
    ])
    # each ring's edges i -> next(i); the solid lies to the left of every edge
    starts = np.cumsum([0] + sizes[:-1])
    i = np.arange(n)
    nxt = i + 1
    for s, k in zip(starts, sizes):
        nxt[s + k - 1] = s
    tris = [triangulate(rings)[:, ::-1]]                       # letters' bottoms, facing -z
    tris += [np.column_stack([i, nxt, nxt + n]), np.column_stack([i, nxt + n, i + n])]   # letters' walls
    # the floor: the box with the letters as holes (rings reversed), facing -z
    holes = [r[::-1] for r in rings]
    floor = triangulate([rect] + holes)
    # polygon point k of triangulate's numbering -> vertex: the rectangle, then each
    # reversed ring, whose point j is the ring's point (k - 1 - j)
    index = np.empty(4 + n, dtype=np.int64)
    index[:4] = 2 * n + np.arange(4)
    for s, k in zip(starts, sizes):
        index[4 + s:4 + s + k] = n + s + (k - 1 - np.arange(k))
    tris.append(index[floor][:, ::-1])
    c = 2 * n + np.arange(4)
    cn = np.roll(c, -1)
    tris += [np.column_stack([c, cn, cn + 4]), np.column_stack([c, cn + 4, c + 4])]     # box walls
    t = c + 4
    tris.append(np.array([[t[0], t[1], t[2]], [t[0], t[2], t[3]]]))                   # box top, +z
    return verts, np.concatenate(tris).astype(np.int64)
