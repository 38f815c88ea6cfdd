"""Blocks are closed and outward; neighbouring cells share their interface faces exactly."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from manifold3d import Manifold, Mesh64

from brickwork.design import load_design
from brickwork.model import Model
from brickwork.typology import parse_unit_id, row_letters, typology, unit_id
from brickwork.unit.block import A_MAX, A_MIN, B_MAX, B_MIN, block_mesh, signed_volume

EXAMPLES = Path(__file__).resolve().parents[2] / "examples"


def _manifold(v, f):
    return Manifold(Mesh64(vert_properties=np.array(v, dtype=np.float64), tri_verts=np.array(f, dtype=np.uint64)))


@pytest.mark.parametrize("handed", [1, -1])
def test_block_is_closed_and_outward(handed):
    a, b, c = np.meshgrid(np.linspace(0, 2, 4), np.linspace(0, 1, 3), np.linspace(0, 0.5, 2), indexing="ij")
    x = np.stack([a, handed * b, c], axis=-1)
    v, f, tags = block_mesh(x)
    assert signed_volume(v, f) == pytest.approx(1.0, rel=1e-12)
    m = _manifold(v, f)
    assert m.status().name == "NoError" and m.volume() == pytest.approx(1.0)
    assert set(np.unique(tags)) == set(range(6))


def test_triple_products_are_those_of_einsum_and_cross():
    # the manifest's volumes and the folds' choices rest on this: the plain arithmetic of
    # block._triple must give np.einsum's row sums of a . cross(b, c) bit for bit
    from brickwork.surfaces.base import cross
    from brickwork.unit.block import _triple

    rng = np.random.default_rng(7)
    for m in (1, 2, 3, 5, 12, 64, 257, 5000):
        a, b, c = (rng.standard_normal((m, 3)) * 10.0 ** rng.uniform(-3, 3, (m, 1)) for _ in range(3))
        want = np.einsum("ij,ij->i", a, cross(b, c))
        np.testing.assert_array_equal(_triple(a, b, c), want)
        v = np.concatenate([a, b, c])
        f = np.arange(3 * m).reshape(3, m).T
        assert signed_volume(v, f) == float(want.sum() / 6.0)


@pytest.mark.parametrize("name", ["shell", "coons-wall", "ring-wall"])
def test_neighbours_share_interface_triangles(name):
    m = Model(load_design(EXAMPLES / f"{name}.toml"))

    def face(row, col, tag):
        v, f, tags = m.cell_body(row, col)
        tri = v[f[tags == tag]]
        return {tuple(sorted(map(tuple, t))) for t in tri}

    last = m.columns - 1
    assert face(0, 0, A_MAX) == face(0, 1, A_MIN)
    assert face(0, 1, B_MAX) == face(1, 1, B_MIN)
    if m.grid.closed_u:
        assert face(1, last, A_MAX) == face(1, 0, A_MIN)
    a, b = m.cell_mesh(0, 0), m.cell_mesh(0, 1)
    assert (_manifold(*a) ^ _manifold(*b)).volume() == 0.0


def test_lattice_follows_chord_tolerance():
    """Facets of a curved shell stay within the chord tolerance of the true surface."""
    d = load_design(EXAMPLES / "shell.toml")
    m = Model(d)
    g = m.grid
    # midpoints between lattice samples, on the true surface vs on the chord
    um = 0.5 * (g.lattice_u[1:] + g.lattice_u[:-1])
    true = m.surface.evaluate(um[:, None], g.lattice_v[None, :])
    chord = 0.5 * (m.inner[1:] + m.inner[:-1])
    assert np.linalg.norm(true - chord, axis=-1).max() <= d.unit.chord_tolerance


def test_arc_length_spacing_is_equal_on_a_two_curves_wall():
    m = Model(load_design(EXAMPLES / "curved-wall.toml"))
    g = m.grid
    bottom = m.inner[g.col_index, 0]
    seg = np.linalg.norm(np.diff(bottom, axis=0), axis=1)
    # chords of equal arcs on a gently curved base line: within 1 %
    assert seg.max() / seg.min() < 1.01


def test_typology_and_ids():
    rows, cols = 3, 4
    got = [[typology(r, c, rows, cols) for c in range(cols)] for r in range(rows)]
    assert got == [["BLE", "BIB", "BIB", "BRE"], ["MLE", "IB", "IB", "MRE"], ["TLE", "TIB", "TIB", "TRE"]]
    assert typology(0, 0, 1, 1) == "BLE"
    assert typology(1, 0, 3, 5, closed_u=True) == "IB"
    assert [row_letters(i) for i in (0, 25, 26, 27, 701, 702)] == ["A", "Z", "AA", "AB", "ZZ", "AAA"]
    for r, c in [(0, 0), (25, 9), (26, 99), (702, 3)]:
        assert parse_unit_id(unit_id(r, c)) == (r, c)
    with pytest.raises(ValueError):
        parse_unit_id("a1")
