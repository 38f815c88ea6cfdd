"""The pocket with the label engraved in its floor, built as one solid (no boolean between them).

brickwork/unit/label.py::engraved_block builds the block directly; the builder cuts it from
the unit in place of a pocket block and a label prism crossing its floor
(brickwork/unit/builder.py::_engraved_pocket). Checked here: the block is one closed solid
of exactly the box's and the letters' volume, and units cut with it are the units cut with
the two solids apart, to within the pocket floor's chords.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from manifold3d import CrossSection, FillRule, Manifold, Mesh64

ROOT = Path(__file__).resolve().parents[2]


@pytest.mark.parametrize("text", ["D11", "AB8", "Q0", "%&@", "R12C7", "i"])
def test_engraved_block_is_one_closed_solid_of_the_box_and_the_letters(text):
    from brickwork.unit.label import engraved_block, fit_label

    polys, height = fit_label(text, 30.0, 12.0, 1.0)
    cs = CrossSection(polys, FillRule.EvenOdd).simplify(0.01 * height)
    rings = cs.to_polygons()
    box, depth, tall = (-16.0, -7.0, 16.0, 7.0), 0.8, 6.0
    v, f = engraved_block(rings, box, depth, tall)
    m = Manifold(Mesh64(vert_properties=v, tri_verts=f.astype(np.uint64)))
    assert m.status().name == "NoError"
    assert len(m.decompose()) == 1 and m.genus() == 0
    expected = (box[2] - box[0]) * (box[3] - box[1]) * tall + cs.area() * depth
    assert m.volume() == pytest.approx(expected, rel=1e-12)
    # the letters are wells below the floor: every vertex below z = depth is a letter's
    below = v[:, 2] < depth
    assert below.sum() == sum(len(r) for r in rings)


@pytest.mark.parametrize("example, limit", [
    ("standard-wall", 1e-7),     # flat: the same solid
    ("curved-wall", 2e-3),       # curved: the pocket floor's facets differ (refined vs lattice)
    ("coons-wall", 3e-3),
])
def test_units_cut_with_the_engraved_pocket_match_the_two_solids_cut_apart(example, limit, monkeypatch):
    from brickwork.design import load_design
    from brickwork.model import Model
    from brickwork.unit import builder

    model = Model(load_design(ROOT / "examples" / f"{example}.toml"))
    g = model.grid
    cells = [(r, c) for r in range(g.rows) for c in range(g.columns)][::3][:12]
    calls = []
    real = builder._engraved_pocket

    def counted(*a):
        out = real(*a)
        calls.append(out is not None)
        return out

    monkeypatch.setattr(builder, "_engraved_pocket", counted)
    joined = [builder.build_unit(model, r, c) for r, c in cells]
    assert calls and all(calls), "every labelled unit with a pocket gets the engraved pocket"
    monkeypatch.setattr(builder, "_engraved_pocket", lambda *a: None)
    apart = [builder.build_unit(Model(load_design(ROOT / "examples" / f"{example}.toml")), r, c)
             for r, c in cells]
    for a, b in zip(joined, apart):
        assert a.labelled and b.labelled
        assert a.removed["label"] == b.removed["label"] and a.removed["void"] == b.removed["void"]
        # (on the flat wall, where both floors are flat, to float32 rounding: the letters are
        # cut as deep and as wide; on curved walls the floors' facets differ by their chords)
        assert abs(a.volume - b.volume) <= limit * b.removed["void"], (a.id, a.volume, b.volume)
