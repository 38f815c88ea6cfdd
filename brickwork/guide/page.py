"""The assembly guide as one HTML page with inline SVG, written as it goes.

The page is well-formed XML (polyglot XHTML: every element closed, text
escaped), needs no network and no script, and prints on A4 or Letter: the
text pages portrait, the elevation sheets landscape, one per page. Each unit is
one ``<g class="unit" data-id=... data-typology=... data-order=...>`` in the
elevation, so the page can also be checked by a program.
"""

from __future__ import annotations

from dataclasses import dataclass
from html import escape

import numpy as np

from brickwork.export.colours import (
    TYPOLOGY_COLOURS,
    TYPOLOGY_NAMES,
    hex_colour,
    text_colour,
)
from brickwork.export.folder import plate_of
from brickwork.guide.sheets import MARGIN_B, Sheet, cell_sizes
from brickwork.typology import TYPOLOGIES, row_letters

CSS = """
@page { margin: 10mm; }
@page sheet { size: landscape; margin: 10mm; }
body { font-family: "DejaVu Sans", Helvetica, Arial, sans-serif; font-size: 10pt; margin: 10mm; color: #000; }
h1 { font-size: 16pt; margin: 0 0 3mm 0; }
h2 { font-size: 12pt; margin: 5mm 0 2mm 0; }
table { border-collapse: collapse; }
td, th { border: 0.2mm solid #999; padding: 0.6mm 2mm; text-align: left; vertical-align: top; }
td.n { text-align: right; }
.swatch { display: inline-block; width: 8mm; height: 4mm; border: 0.2mm solid #000; }
.sheet { page: sheet; break-before: page; }
.sheet h2 { margin-top: 0; }
.sheet svg { display: block; max-width: 100%; height: auto; }
p.row { margin: 1mm 0; break-inside: avoid; }
span.part { white-space: nowrap; }
ol li { margin-bottom: 1mm; }
.note { font-style: italic; }
@media print { body { margin: 0; } }
""".strip()

ARROW_MIN_IN_PLANE = 0.25   # below this in-plane share a part goes mostly through the page


@dataclass(frozen=True)
class Guide:
    """Everything the page shows (lengths in mm unless named otherwise)."""

    title: str
    version: str
    rows: int
    columns: int
    closed_u: bool
    ring_closure: str | None
    units: list               # manifest entries in placement order (index = order)
    at: dict                  # (row, column) -> manifest entry
    elevation: object         # layout.Elevation
    arrows: np.ndarray | None  # (n, 3) in-plane x, y and normal share of the insertion direction
    sheets: list              # sheets.Sheet, in placement order
    overview: Sheet | None
    facts: list               # (label, value) rows of the summary table
    notes: list               # remarks shown under the summary
    view_side: str            # "back" or "front": the side of the units the drawing shows
    labelled: bool            # ids engraved on the parts
    plates: bool              # the manifest records plates


def _fmt(x: float) -> str:
    return f"{x:.2f}".rstrip("0").rstrip(".")


def _polygon(X, Y) -> str:
    return " ".join(f"{_fmt(a)},{_fmt(b)}" for a, b in zip(X, Y))


def plate_text(value) -> str:
    return f"plate {value}"


def write_page(fh, g: Guide) -> None:
    """Write the whole page to the text file ``fh``."""
    w = fh.write
    w('<?xml version="1.0" encoding="utf-8"?>\n<!DOCTYPE html>\n')
    w('<html xmlns="http://www.w3.org/1999/xhtml" lang="en">\n<head>\n<meta charset="utf-8"/>\n')
    w(f"<title>Assembly guide: {escape(g.title)}</title>\n<style>\n{CSS}\n</style>\n</head>\n<body>\n")
    w(f"<h1>Assembly guide: {escape(g.title)}</h1>\n")
    _summary(w, g)
    _legend(w, g)
    _instructions(w, g)
    if g.overview is not None:
        _overview(w, g)
    for sheet in g.sheets:
        _sheet(w, g, sheet)
    _row_lists(w, g)
    w(f'<p class="note">Made by brickwork {escape(g.version)} from manifest.json and units/*.stl.</p>\n')
    w("</body>\n</html>\n")


def _summary(w, g: Guide) -> None:
    w('<table class="facts">\n')
    for label, value in g.facts:
        w(f"<tr><th>{escape(label)}</th><td>{escape(value)}</td></tr>\n")
    w("</table>\n")
    for note in g.notes:
        w(f'<p class="note">{escape(note)}</p>\n')


def _legend(w, g: Guide) -> None:
    counts = {t: 0 for t in TYPOLOGIES}
    for e in g.units:
        counts[e["typology"]] += 1
    w('<h2>Typologies</h2>\n<table class="legend">\n<tr><th>colour</th><th>class</th><th>position</th>'
      "<th>parts</th></tr>\n")
    for t in TYPOLOGIES:
        col = hex_colour(TYPOLOGY_COLOURS[t])
        w(f'<tr data-typology="{t}"><td><span class="swatch" style="background:{col}"></span></td>'
          f'<td>{t}</td><td>{escape(TYPOLOGY_NAMES[t])}</td><td class="n count">{counts[t]}</td></tr>\n')
    w(f'<tr><th colspan="3">all parts</th><td class="n total">{len(g.units)}</td></tr>\n</table>\n')


def _instructions(w, g: Guide) -> None:
    n = len(g.units)
    last = g.units[-1]["id"] if g.units else "-"
    items = []
    if g.labelled:
        items.append(f"Check that you have all {n} parts. Each has its id engraved in the pocket on its back: "
                     "the row letter (A is the bottom row) and the column number, e.g. A1.")
    else:
        items.append(f"Check that you have all {n} parts and mark each with its id as it comes off the printer "
                     "(some or all parts have no engraved id): the row letter (A is the bottom row) and the "
                     "column number, e.g. A1.")
    if g.plates:
        items.append("Each cell of the drawing names the plate (print job) its part was printed on.")
    start = ("Start with the bottom row, row A, at column 1 (where the drawing begins; the ring has no end)"
             if g.closed_u else "Start with the bottom row, row A, at its left end, A1")
    items.append(f"{start}. Place the parts in the order of their step numbers, #1 to #{n} ({last} is the last): "
                 "each row from left to right, then the next row up.")
    items.append(f"The drawing shows the {g.view_side} of the parts. Hold each part that way and slide it into place "
                 "along its arrow: its notches (left and bottom) slide over the tabs of the parts already placed, "
                 "its own tabs (right and top) wait for the next ones. Do not force a part: it moves freely along "
                 "its arrow only.")
    if g.arrows is not None and np.any(np.hypot(g.arrows[:, 0], g.arrows[:, 1]) < ARROW_MIN_IN_PLANE):
        items.append("A circle instead of an arrow: the part moves mostly through the page, "
                     "\u2297 away from you, \u2299 toward you.")
    if g.closed_u and g.ring_closure:
        items.append("Closing the ring (the seam is the dashed line at both ends of the rows): "
                     f"{g.ring_closure}.")
    items.append("Keep the parts of a row together until the row is complete; a broken part can be printed again "
                 "from its own file, units/<id>.stl.")
    w("<h2>Assembly</h2>\n<ol>\n")
    for text in items:
        w(f"<li>{escape(text)}</li>\n")
    w("</ol>\n")


def _sheet(w, g: Guide, s: Sheet) -> None:
    rows = f"{row_letters(s.r0)}\u2013{row_letters(s.r1 - 1)}" if s.r1 - s.r0 > 1 else row_letters(s.r0)
    cols = f"{s.c0 + 1}\u2013{s.c1}" if s.c1 - s.c0 > 1 else f"{s.c0 + 1}"
    count = len(g.sheets)
    ratio = 1.0 / s.scale
    w(f'<section class="sheet" data-sheet="{s.number}">\n<h2>Elevation, sheet {s.number} of {count}: '
      f"rows {rows}, columns {cols}</h2>\n")
    w(f'<p class="note">Unrolled, seen from the {g.view_side}; scale 1:{ratio:.3g} printed at 100 %. '
      "Each cell: id, step number, " + ("plate, " if g.plates else "") + "insertion arrow.</p>\n")
    w(f'<svg xmlns="http://www.w3.org/2000/svg" width="{_fmt(s.width)}mm" height="{_fmt(s.height)}mm" '
      f'viewBox="0 0 {_fmt(s.width)} {_fmt(s.height)}" font-family="DejaVu Sans, Helvetica, Arial, sans-serif">\n')
    el = g.elevation
    cw, ch = cell_sizes(el)
    block_w = cw[s.r0:s.r1, s.c0:s.c1] * s.scale
    block_h = ch[s.r0:s.r1, s.c0:s.c1] * s.scale
    small = float(min(np.percentile(block_w, 10), 1.6 * np.percentile(block_h, 10)))
    font = float(np.clip(0.2 * small, 1.5, 5.0))
    for r in range(s.r0, s.r1):
        for c in range(s.c0, s.c1):
            _cell(w, g, s, g.at[(r, c)], font)
    # row letters on the left, column numbers under the bottom row
    for r in range(s.r0, s.r1):
        X, Y = s.paper(el.x[r:r + 2, s.c0].mean(), el.y[r:r + 2, s.c0].mean())
        w(f'<text class="rowname" x="{_fmt(X - 1.5)}" y="{_fmt(Y)}" font-size="{_fmt(max(font, 2.5))}" '
          f'text-anchor="end" dominant-baseline="central">{row_letters(r)}</text>\n')
    for c in range(s.c0, s.c1):
        X, Y = s.paper(el.x[s.r0, c:c + 2].mean(), el.y[s.r0, c:c + 2].mean())
        w(f'<text class="colname" x="{_fmt(X)}" y="{_fmt(Y + 0.5 * MARGIN_B)}" font-size="{_fmt(max(font, 2.5))}" '
          f'text-anchor="middle" dominant-baseline="central">{c + 1}</text>\n')
    if g.closed_u:
        for c, other, side in ((s.c0, g.columns, "left"), (s.c1, 1, "right")):
            if (side == "left" and c != 0) or (side == "right" and c != g.columns):
                continue
            X0, Y0 = s.paper(el.x[s.r0, c], el.y[s.r0, c])
            X1, Y1 = s.paper(el.x[s.r1, c], el.y[s.r1, c])
            w(f'<line class="seam" x1="{_fmt(X0)}" y1="{_fmt(Y0)}" x2="{_fmt(X1)}" y2="{_fmt(Y1)}" '
              'stroke="#000" stroke-width="0.8" stroke-dasharray="2 1"/>\n')
            edge = s.paper(el.x[s.r0:s.r1 + 1, c].max() if side == "right" else el.x[s.r0:s.r1 + 1, c].min(), 0)[0]
            xm, ym = edge + (3.5 if side == "right" else -5.0), 0.5 * (Y0 + Y1)
            w(f'<text class="seam" x="{_fmt(xm)}" y="{_fmt(ym)}" font-size="2.5" text-anchor="middle" '
              f'transform="rotate(-90 {_fmt(xm)} {_fmt(ym)})">ring closes: joins column {other}</text>\n')
    w("</svg>\n</section>\n")


def _cell(w, g: Guide, s: Sheet, e: dict, font: float) -> None:
    r, c = e["row"], e["column"]
    corners = g.elevation.cell(r, c)
    X, Y = s.paper(corners[:, 0], corners[:, 1])
    cx, cy = float(X.mean()), float(Y.mean())
    cw = 0.5 * (abs(X[1] - X[0]) + abs(X[2] - X[3]))
    chh = 0.5 * (abs(Y[3] - Y[0]) + abs(Y[2] - Y[1]))
    rgb = TYPOLOGY_COLOURS[e["typology"]]
    ink = text_colour(rgb)
    plate = plate_of(e)
    attrs = f'data-id="{escape(e["id"])}" data-typology="{e["typology"]}" data-order="{e["order"]}"'
    if plate is not None:
        attrs += f' data-plate="{escape(str(plate))}"'
    w(f'<g class="unit" {attrs}>\n<polygon points="{_polygon(X, Y)}" fill="{hex_colour(rgb)}" '
      'stroke="#000" stroke-width="0.3"/>\n')
    wide = cw >= chh
    tx = cx - 0.15 * cw if wide else cx
    lines = [(e["id"], "id", 1.0, "bold"), (f"#{e['order'] + 1}", "step", 0.8, "normal")]
    if plate is not None:
        lines.append((plate_text(plate), "plate", 0.7, "normal"))
    total = sum(size for _, _, size, _ in lines) * font * 1.15
    ty = (cy if wide else cy - 0.15 * chh) - 0.5 * total
    for text, cls, size, weight in lines:
        ty += size * font * 1.15
        w(f'<text class="{cls}" x="{_fmt(tx)}" y="{_fmt(ty - 0.2 * size * font)}" font-size="{_fmt(size * font)}" '
          f'font-weight="{weight}" text-anchor="middle" fill="{ink}">{escape(text)}</text>\n')
    if g.arrows is not None:
        ax, ay, an = (float(v) for v in g.arrows[e["order"]])
        acx, acy = (cx + 0.3 * cw, cy) if wide else (cx, cy + 0.3 * chh)
        length = 0.6 * min(chh, cw) if wide else 0.3 * chh
        inplane = float(np.hypot(ax, ay))
        if inplane < ARROW_MIN_IN_PLANE:
            sym = "\u2299" if an > 0 else "\u2297"
            w(f'<text class="arrow" x="{_fmt(acx)}" y="{_fmt(acy + 0.35 * font)}" font-size="{_fmt(font)}" '
              f'text-anchor="middle" fill="{ink}">{sym}</text>\n')
        else:
            dx, dy = ax / inplane, -ay / inplane           # paper y points down
            half = 0.5 * length
            x0, y0, x1, y1 = acx - dx * half, acy - dy * half, acx + dx * half, acy + dy * half
            head = min(0.35 * length, 1.2 * font)
            bx, by = x1 - dx * head, y1 - dy * head
            px, py = -dy * 0.45 * head, dx * 0.45 * head
            sw = max(0.25, 0.12 * font)
            w(f'<path class="arrow" d="M{_fmt(x0)},{_fmt(y0)} L{_fmt(bx)},{_fmt(by)}" stroke="{ink}" '
              f'stroke-width="{_fmt(sw)}" fill="none"/>\n')
            w(f'<polygon class="arrowhead" points="{_polygon([x1, bx + px, bx - px], [y1, by + py, by - py])}" '
              f'fill="{ink}"/>\n')
    w("</g>\n")


def _overview(w, g: Guide) -> None:
    s = g.overview
    el = g.elevation
    w(f'<section class="sheet" data-sheet="0">\n<h2>Overview: the whole grid on {len(g.sheets)} sheets</h2>\n'
      f'<p class="note">Unrolled, seen from the {g.view_side}; scale 1:{1.0 / s.scale:.3g} printed at 100 %. '
      "The numbers are the sheets that follow.</p>\n")
    w(f'<svg xmlns="http://www.w3.org/2000/svg" width="{_fmt(s.width)}mm" height="{_fmt(s.height)}mm" '
      f'viewBox="0 0 {_fmt(s.width)} {_fmt(s.height)}" font-family="DejaVu Sans, Helvetica, Arial, sans-serif">\n')
    thin = 0.05 if g.rows * g.columns > 2000 else 0.15
    for e in g.units:
        corners = el.cell(e["row"], e["column"])
        X, Y = s.paper(corners[:, 0], corners[:, 1])
        w(f'<polygon class="cell" points="{_polygon(X, Y)}" fill="{hex_colour(TYPOLOGY_COLOURS[e["typology"]])}" '
          f'stroke="#000" stroke-width="{thin}"/>\n')
    for sheet in g.sheets:
        xs = el.x[sheet.r0:sheet.r1 + 1, sheet.c0:sheet.c1 + 1]
        ys = el.y[sheet.r0:sheet.r1 + 1, sheet.c0:sheet.c1 + 1]
        X0, Y0 = s.paper(xs.min(), ys.max())
        X1, Y1 = s.paper(xs.max(), ys.min())
        size = float(np.clip(0.3 * min(X1 - X0, Y1 - Y0), 2.0, 12.0))
        w(f'<rect class="block" x="{_fmt(X0)}" y="{_fmt(Y0)}" width="{_fmt(X1 - X0)}" height="{_fmt(Y1 - Y0)}" '
          'fill="none" stroke="#000" stroke-width="0.5"/>\n')
        w(f'<text class="block" x="{_fmt(0.5 * (X0 + X1))}" y="{_fmt(0.5 * (Y0 + Y1) + 0.35 * size)}" '
          f'font-size="{_fmt(size)}" font-weight="bold" text-anchor="middle" fill="#000" fill-opacity="0.8">'
          f"{sheet.number}</text>\n")
    w("</svg>\n</section>\n")


def _row_lists(w, g: Guide) -> None:
    w('<section class="rows">\n<h2>Parts by row, in placement order</h2>\n')
    for r in range(g.rows):
        where = "bottom row" if r == 0 else ("top row" if r == g.rows - 1 else f"row {r + 1} from the bottom")
        w(f'<p class="row" data-row="{r}"><b>Row {row_letters(r)}</b> ({where}): ')
        entries = sorted((g.at[(r, c)] for c in range(g.columns)), key=lambda e: e["order"])
        parts = []
        for e in entries:
            extra = f" ({escape(plate_text(plate_of(e)))})" if plate_of(e) is not None else ""
            parts.append(f'<span class="part" data-id="{escape(e["id"])}">#{e["order"] + 1} '
                         f"{escape(e['id'])}{extra}</span>")
        w(" \u00b7 ".join(parts))
        w("</p>\n")
    w("</section>\n")


__all__ = ["Guide", "write_page", "CSS"]
