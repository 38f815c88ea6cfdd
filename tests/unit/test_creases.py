"""Folded surfaces (polyline walls, C0 knots): a lattice line on every crease, offset along the mitre.

A facet that straddles a fold cannot follow it at any density, and offsetting samples on
both sides of a concave fold along their own normals makes the offsets cross within a
thickness (units came out pinched or split: tests/designs/pinched-mesh-two-curves-0[23],
unit-fell-apart-two-curves-02). Measured here on the model itself.
"""

from __future__ import annotations

import numpy as np
import pytest

from brickwork.design import load_design


def _design(tmp_path, text):
    p = tmp_path / "d.toml"
    p.write_text(text, encoding="utf-8")
    return load_design(p)


POLY = """
units = "mm"
[form]
kind = "two-curves"
bottom = [[0, 0, 0], [22, 10, 0], [66, -10, 0], [88, 0, 0]]
top = [[0, 2, 80], [22, 12, 80], [66, -8, 80], [88, 2, 80]]
degree = 1
[grid]
rows = 1
columns = 2
[unit]
thickness = 12
void = true
label = "none"
allow_unlabelled = true
"""


def test_polyline_corners_are_lattice_lines(tmp_path):
    from brickwork.model import Model

    m = Model(_design(tmp_path, POLY))
    cu, cv = m.surface.creases()
    b, t = np.array([[0, 0, 0], [22, 10, 0], [66, -10, 0], [88, 0, 0]], float), \
        np.array([[0, 2, 80], [22, 12, 80], [66, -8, 80], [88, 2, 80]], float)
    expect = []
    for pts in (b, t):
        c = np.concatenate([[0], np.cumsum(np.linalg.norm(np.diff(pts, axis=0), axis=1))])
        expect += list(c[1:-1] / c[-1])
    assert np.allclose(np.sort(cu), np.unique(np.round(expect, 12)), atol=1e-12) and cv.size == 0
    lat = set(m.grid.lattice_u.tolist())
    boundary = set(m.grid.u.tolist())
    for c in cu:                      # on the lattice, or within 1 % of a step of a cell boundary
        assert c in lat or min(abs(c - x) for x in boundary) < 0.01


def test_offset_at_a_crease_is_the_mitre(tmp_path):
    from brickwork.model import Model

    m = Model(_design(tmp_path, POLY))
    T = m.thickness
    cu, _ = m.surface.creases()
    for c in cu:
        for v in (0.2, 0.5, 0.9):
            x = m.shell.points(c, v, T)
            s = m.surface.evaluate(c, v)
            for side in (-1e-7, 1e-7):           # each face's plane through the crease point
                n = m.surface.normal(c + side, v)
                assert abs(abs(np.dot(x - s, n)) - T) < 1e-6 * T
    # away from creases the offset is the plain normal one
    u = 0.5 * (cu[0] + cu[1])
    x = m.shell.points(u, 0.5, T)
    assert np.linalg.norm(x - m.surface.evaluate(u, 0.5)) == pytest.approx(T, rel=1e-12)


def test_polyline_wall_builds_and_checks(tmp_path):
    """Every unit of a folded, voided polyline wall is one closed solid and the check passes."""
    from brickwork.pipeline import build
    from brickwork.verify.check import run_check

    out = tmp_path / "out"
    build(_design(tmp_path, POLY), out, workers=1, progress=False)
    report = run_check(out)
    assert report.ok, report.failures[:5]
    assert report.figures["solids"]["ok"]
    # the back of a folded wall is each strip's offset sheet, meeting the next at the mitre:
    # measured against that, the facets are within the chord tolerance (no warning)
    surf = report.figures["surface"]
    assert surf["facets_measured"]["back"] > 0
    assert surf["worst_back"] <= surf["chord_tolerance"] and not report.warnings, report.warnings


def test_nurbs_c0_knots_are_creases():
    from brickwork.surfaces.nurbs import NurbsSurface

    # degree 2 in u with a double interior knot at 0.5 of the domain [1, 3]: only C0 there
    ku = np.array([1, 1, 1, 2, 2, 3, 3, 3], float)
    kv = np.array([0, 0, 1, 1], float)
    P = np.zeros((5, 2, 3))
    P[:, :, 0] = np.arange(5)[:, None]
    P[:, 1, 2] = 10
    P[2, :, 1] = 3                     # the corner at the double knot
    s = NurbsSurface(2, 1, P, np.ones((5, 2)), ku, kv)
    cu, cv = s.creases()
    assert np.allclose(cu, [0.5]) and cv.size == 0
    smooth = NurbsSurface(2, 1, P, np.ones((5, 2)), np.array([0, 0, 0, 1, 2, 3, 3, 3], float), kv)
    assert smooth.creases()[0].size == 0


def test_concave_folds_closer_than_the_offset_are_refused(tmp_path):
    """Corners of the two curves 2 mm apart, both folding towards the offset side of a 12 mm
    unit: the offsets of the strip between them would cross (the back folds over itself)."""
    from brickwork.errors import DesignError
    from brickwork.model import Model

    text = POLY.replace("top = [[0, 2, 80], [22, 12, 80], [66, -8, 80], [88, 2, 80]]",
                        "top = [[0, 2, 80], [20, 12, 80], [64, -8, 80], [88, 2, 80]]")
    with pytest.raises(DesignError) as exc:
        Model(_design(tmp_path, text))
    assert exc.value.key == "unit.thickness" and "fold" in str(exc.value)


def test_facets_beside_folds_are_refined_to_the_chord_tolerance():
    """The grid measures (and refines) the lattice the units get: crease lines in, mitred, each
    sample against its own strip's sheet, as the check does. tests/designs/pinched-mesh-two-
    curves-02 (twisted bilinear strips between six folds, 1 x 1 grid) kept one lattice segment
    in v (two segments) because the grid measured facets straddling the folds, called the whole cell a
    crease and withdrew its refinement: the check then warned front 0.137 / back 0.128 mm
    against the 0.1 mm chord tolerance."""
    from pathlib import Path

    from brickwork.grid import facet_standoff
    from brickwork.model import Model
    from brickwork.verify.deviation import SLACK, check_deviation
    from brickwork.verify.solids import LoadedUnit

    path = Path(__file__).resolve().parents[1] / "designs" / "pinched-mesh-two-curves-02.toml"
    model = Model(load_design(path))
    g = model.grid
    chord = model.design.unit.chord_tolerance
    assert np.isin(model.shell.creases[0], g.lattice_u).all()
    eu, ev, ed = facet_standoff(model.surface, model.sign, model.thickness, g.lattice_u, g.lattice_v,
                                0.0, model.shell)
    assert max(eu.max(), ev.max(), ed.max()) <= chord
    V, F = model.cell_mesh(0, 0)
    fig, failures = check_deviation({"A1": LoadedUnit(id="A1", row=0, column=0, info={}, V=V, F=F)}, model, 1.0)
    assert failures == []
    assert fig["worst_deviation"] <= SLACK * chord, fig
    # the grid's figure is the check's (same samples, both projected on their strips' sheets)
    assert max(eu.max(), ev.max(), ed.max()) == pytest.approx(fig["worst_deviation"], abs=1e-3 * chord)
