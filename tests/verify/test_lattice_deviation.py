"""The lattice keeps every facet within the chord tolerance of the surface (brickwork.grid), as
``brickwork check`` measures it (brickwork.verify.deviation)."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from brickwork.design import load_design
from brickwork.grid import facet_standoff, make_grid
from brickwork.model import Model
from brickwork.verify.check import run_check
from brickwork.verify.deviation import SLACK, check_deviation
from brickwork.verify.solids import LoadedUnit

EXAMPLES = Path(__file__).resolve().parents[2] / "examples"
NAMES = sorted(p.stem for p in EXAMPLES.glob("*.toml"))


@pytest.mark.parametrize("name", NAMES)
def test_every_example_lattice_within_the_chord_tolerance(name):
    """The check's own deviation measurement on every example's nominal cells (their front and
    back faces are the units' lattice facets, without the notches and labels): within the chord
    tolerance, no warning. (coons-wall stood off 0.189 mm with a 0.1 mm tolerance: each direction
    was within it, their sum on the facets' diagonals was not.)"""
    model = Model(load_design(EXAMPLES / f"{name}.toml"))
    g = model.grid
    units = {}
    for r in range(g.rows):
        for c in range(g.columns):
            V, F = model.cell_mesh(r, c)
            units[f"{r}-{c}"] = LoadedUnit(id=f"{r}-{c}", row=r, column=c, info={}, V=V, F=F)
    fig, failures = check_deviation(units, model, 1.0)
    chord = model.design.unit.chord_tolerance
    assert failures == []
    assert fig["facets_measured"]["front"] > 0 and fig["facets_measured"]["back"] > 0
    assert fig["worst_deviation"] <= SLACK * chord, fig
    # the grid's own figure agrees with the check's (same samples, both projected)
    eu, ev, ed = facet_standoff(model.surface, model.sign, model.thickness, g.lattice_u, g.lattice_v)
    assert max(eu.max(), ev.max(), ed.max()) == pytest.approx(fig["worst_deviation"], abs=1e-3 * chord)


def test_coons_wall_built_has_no_deviation_warning(built):
    """The written units of examples/coons-wall.toml: check.json has no surface warning."""
    report = run_check(built("coons-wall"))
    surface = report.figures["surface"]
    assert report.ok and report.warnings == [], report.warnings
    assert surface["worst_deviation"] <= SLACK * surface["chord_tolerance"]
    assert surface["facets_measured"]["front"] > 1000


class _Bowl:
    """z = k (x^2 + y^2) + w x y over [0, L]^2: curved the same way both ways (the sags add up on
    the diagonals), and twisted."""

    closed_u = False

    def __init__(self, L=100.0, k=2e-4, w=6e-4):
        self.L, self.k, self.w = L, k, w

    def frame(self, u, v):
        u, v = np.broadcast_arrays(np.asarray(u, float), np.asarray(v, float))
        x, y = self.L * u, self.L * v
        s = np.stack([x, y, self.k * (x * x + y * y) + self.w * x * y], axis=-1)
        zu = self.L * (2 * self.k * x + self.w * y)
        zv = self.L * (2 * self.k * y + self.w * x)
        su = np.stack([np.full_like(x, self.L), np.zeros_like(x), zu], axis=-1)
        sv = np.stack([np.zeros_like(x), np.full_like(x, self.L), zv], axis=-1)
        n = np.cross(su, sv)
        n /= np.linalg.norm(n, axis=-1, keepdims=True)
        return s, su, sv, n

    def evaluate(self, u, v):
        return self.frame(u, v)[0]


def test_measured_refinement_bounds_the_diagonal():
    """A twisted, doubly curved patch whose sag estimates (each direction and the twist within
    the tolerance on its own) leave its facets' diagonals beyond it: the lattice meets the
    tolerance on every facet sample (edges, diagonals, centroids; front and back), and is not
    much denser than needed: with one segment fewer in either direction, some facet stands off
    more than 0.9 x the tolerance."""
    from brickwork.grid import _lattice, _segments_needed, _twist_segments

    s, tol, T = _Bowl(), 0.1, 10.0
    u = v = np.linspace(0.0, 1.0, 3)
    nu0 = _segments_needed(s, 1.0, T, u, True, tol)
    nv0 = _segments_needed(s, 1.0, T, v, False, tol)
    nu0, nv0 = _twist_segments(s, 1.0, T, u, v, nu0, nv0, tol)
    estimate = facet_standoff(s, 1.0, T, _lattice(u, nu0)[0], _lattice(v, nv0)[0])
    assert estimate[2].max() > tol >= max(estimate[0].max(), estimate[1].max())

    g = make_grid(s, 2, 2, "parameter", T, 1.0, tol)
    eu, ev, ed = facet_standoff(s, 1.0, T, g.lattice_u, g.lattice_v)
    assert max(eu.max(), ev.max(), ed.max()) <= tol
    nu, nv = np.diff(g.col_index), np.diff(g.row_index)
    coarser = []
    for du, dv in ((1, 0), (0, 1)):
        lu, _ = _lattice(g.u, np.maximum(nu - du, 1))
        lv, _ = _lattice(g.v, np.maximum(nv - dv, 1))
        coarser.append(max(x.max() for x in facet_standoff(s, 1.0, T, lu, lv)))
    assert min(coarser) > 0.9 * tol, (nu, nv, coarser)
