"""The engraved label stays inside its pocket (or label area) in parameter space.

The label is laid out in mm around the area's centre and mapped to (u, v) with the
surface's gradients there (brickwork/unit/builder.py::_label_solid). Sized by the area's
metric estimate on a surface whose speed varies over the cell, it ran past the pocket's
walls and left sealed cavities under the floor (tests/designs/unit-fell-apart-two-curves-03,
now refused: its pocket is 3 mm tall). Measured here on the fitted glyph outlines.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

ROOT = Path(__file__).resolve().parents[2]


@pytest.mark.parametrize("path", [
    ROOT / "tests" / "designs" / "unit-fell-apart-two-curves-03.toml",   # B1 refused (no room), A1 checked
    ROOT / "tests" / "designs" / "label-room-two-curves-01.toml",
    ROOT / "examples" / "curved-wall.toml",
    ROOT / "examples" / "shell.toml",
    ROOT / "examples" / "coons-wall.toml",
])
def test_every_label_footprint_lies_inside_its_area(path):
    from brickwork.design import load_design
    from brickwork.errors import DesignError
    from brickwork.model import Model
    from brickwork.typology import unit_id
    from brickwork.unit.label import fit_label
    from brickwork.unit.void import pocket_region

    m = Model(load_design(path))
    d = m.design
    g = m.grid
    checked = 0
    for r in range(g.rows):
        for c in range(g.columns):
            has = {"left": m.neighbour(r, c, "left") is not None and c > 0 or (g.closed_u and g.columns > 1),
                   "right": m.neighbour(r, c, "right") is not None,
                   "bottom": r > 0, "top": r < g.rows - 1}
            try:
                pk = pocket_region(m, r, c, has, d.unit.void)
            except DesignError as exc:          # no room for a pocket: refused, naming the key
                assert exc.key == "unit.void"
                continue
            text = d.unit.label_text.format(id=unit_id(r, c), row=r + 1, column=c + 1)
            fitted = fit_label(text, pk.width, pk.height, d.unit.label_min_height)
            if fitted is None:
                continue
            pts = np.concatenate([np.asarray(p, float) for p in fitted[0]])
            gu, gv = m.shell.gradient_norms(0.5 * (pk.u0 + pk.u1), 0.5 * (pk.v0 + pk.v1), pk.t_floor)
            u = 0.5 * (pk.u0 + pk.u1) + float(gu) * pts[:, 0]
            v = 0.5 * (pk.v0 + pk.v1) + float(gv) * pts[:, 1]
            slack = 1e-9
            assert pk.u0 - slack <= u.min() and u.max() <= pk.u1 + slack, (r, c)
            assert pk.v0 - slack <= v.min() and v.max() <= pk.v1 + slack, (r, c)
            checked += 1
    assert checked > 0
