"""Tabs, grown notches and insertion directions, measured on the geometry itself."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from manifold3d import Manifold, Mesh64

from brickwork.design import load_design
from brickwork.errors import DesignError
from brickwork.model import Model
from brickwork.unit.block import A_MIN, B_MIN, block_mesh
from brickwork.unit.builder import unit_joints
from brickwork.unit.connectors import (
    _tilted,
    insertion_direction,
    insertion_directions,
    joint,
    joints,
    notch_lattice,
    notch_pieces,
)

EXAMPLES = Path(__file__).resolve().parents[2] / "examples"


def _manifold(v, f):
    return Manifold(Mesh64(vert_properties=np.array(v, dtype=np.float64), tri_verts=np.array(f, dtype=np.uint64)))


@pytest.fixture(scope="module", params=[None, "curved-wall", "non-standard-wall"], ids=["default", "curved", "skewed"])
def model(request):
    name = request.param
    return Model(load_design(None if name is None else EXAMPLES / f"{name}.toml"))


def test_grown_tab_clears_the_tab_by_the_tolerance(model):
    """Tab vertices beyond the interface lie `tolerance` from the grown tab's walls (within 1 %)."""
    tol = model.design.connectors.tolerance
    for side, r, c in [("right", 0, 0), ("top", 0, 1), ("right", model.rows - 1, model.columns - 2)]:
        j = joint(model, side, r, c)
        gv, gf, _ = block_mesh(j.notch)
        tab = _manifold(*block_mesh(j.tab)[:2])
        beyond = tab ^ _manifold(*model.cell_mesh(*j.receiver))   # the part in the receiver
        assert beyond.volume() > 0
        assert (beyond - _manifold(gv, gf)).volume() < 1e-9 * beyond.volume()  # grown contains it
        ends = j.tab[:, -1].reshape(-1, 3)                       # the tab's end face, all sections
        dist = _distance_to_mesh(ends, gv[gf])
        assert dist.min() >= 0.99 * tol and dist.max() <= 1.01 * tol  # the check allows 3 %


def _distance_to_mesh(points, tris):
    """Exact distance from each point to a triangle soup (brute force, small meshes)."""
    p = points[:, None, :]
    a, b, c = tris[None, :, 0], tris[None, :, 1], tris[None, :, 2]

    def seg(p, x, y):
        d = y - x
        t = np.clip(np.einsum("...i,...i", p - x, d) / np.einsum("...i,...i", d, d), 0, 1)
        return np.linalg.norm(p - (x + t[..., None] * d), axis=-1)

    n = np.cross(b - a, c - a)
    n = n / np.linalg.norm(n, axis=-1, keepdims=True)
    h = np.einsum("...i,...i", p - a, n)
    q = p - h[..., None] * n
    inside = ((np.einsum("...i,...i", np.cross(b - a, q - a), n) >= 0)
              & (np.einsum("...i,...i", np.cross(c - b, q - b), n) >= 0)
              & (np.einsum("...i,...i", np.cross(a - c, q - c), n) >= 0))
    edge = np.minimum(np.minimum(seg(p, a, b), seg(p, b, c)), seg(p, c, a))
    return np.where(inside, np.abs(h), edge).min(axis=1)


def test_notch_pieces_clear_the_tab_by_exactly_the_tolerance(model):
    """The swept notch (lengthwise joints) keeps the tab exactly ``tolerance`` from its walls."""
    from manifold3d import OpType

    for side, r, c in (("right", 0, 0), ("top", 0, 0)):
        j = joint(model, side, r, c)
        notch = Manifold.batch_boolean(notch_pieces(j), OpType.Add)
        tab = _manifold(*block_mesh(j.tab)[:2])
        assert (tab - notch).volume() <= 1e-9 * tab.volume()          # the tab lies inside
        lo, hi = np.asarray(notch.bounding_box()).reshape(2, 3)
        walls = Manifold.cube(hi - lo + 10.0).translate(lo - 5.0) - notch
        gap = tab.min_gap(walls, 3 * j.tolerance)
        assert 0.999 * j.tolerance <= gap <= 1.001 * j.tolerance, (side, gap / j.tolerance)


def test_insertion_never_moves_into_a_placed_neighbour(model):
    for r in range(model.rows):
        for c in range(model.columns):
            d = insertion_direction(model, r, c)
            assert np.linalg.norm(d) == pytest.approx(1.0)
            v, f, tags = model.cell_body(r, c)
            n = np.cross(v[f[:, 1]] - v[f[:, 0]], v[f[:, 2]] - v[f[:, 0]])
            n /= np.linalg.norm(n, axis=1, keepdims=True)
            if c > 0:
                assert (n[tags == A_MIN] @ d).min() >= -1e-9   # slides along or away from the left unit
            if r > 0:
                assert (n[tags == B_MIN] @ d).min() >= -1e-9   # comes down onto the unit below
            # and moves downwards along the wall: against the row direction
            lat = model.cell_lattice(r, c)
            up = lat[:, -1].mean(axis=(0, 1)) - lat[:, 0].mean(axis=(0, 1))
            assert d @ up < 0


def test_joints_computed_together_are_the_joints_computed_one_at_a_time(model):
    """joints() does the arithmetic of all the joints under way together (edges, twists,
    section planes): each joint, its notch and its notch lattice are the same bit for bit
    as when it is computed alone."""
    g = model.grid
    keys = list(dict.fromkeys(k for r in range(g.rows) for c in range(g.columns) for k in unit_joints(model, r, c)))

    def bits(j):
        arrays = [j.tab, j.sweep, np.array([j.sweep_length])]
        if j.planes is not None:
            arrays += [j.planes, j.notch, notch_lattice(j, 1e-3)]
        return [np.ascontiguousarray(a).tobytes() for a in arrays]

    model.drop_caches()
    together = [bits(j) for j in joints(model, keys)]
    alone = []
    for key in keys:
        model.__dict__.pop("_joints", None)
        alone.append(bits(joints(model, [key])[0]))
    model.drop_caches()
    assert together == alone


def test_insertion_directions_computed_together_are_those_computed_one_at_a_time(model):
    """insertion_directions() evaluates the cells' lattices together (Model.cell_lattices)
    and their constraint normals in one go: each direction and lattice is the same bit for
    bit as when its unit is computed alone."""
    cells = [(r, c) for r in range(model.rows) for c in range(model.columns)]
    model.drop_caches()
    together = [d.tobytes() for d in insertion_directions(model, cells)]
    lattices = [model.cell_lattice(*rc).tobytes() for rc in cells]
    alone, alone_lattices = [], []
    for rc in cells:
        model.drop_caches()
        alone.append(insertion_direction(model, *rc).tobytes())
        alone_lattices.append(model.cell_lattice(*rc).tobytes())
    model.drop_caches()
    assert together == alone
    assert lattices == alone_lattices


def test_a_unit_that_cannot_slide_in_straight_is_refused():
    m = Model(load_design(None))
    opposed = np.array([[1.0, 0.0, 0.0], [-1.0, 0.0, 0.0]])    # faces no direction can leave
    with pytest.raises(DesignError, match="cannot be slid into place"):
        _tilted(m, 1, 1, m.cell_lattice(1, 1), opposed)


def test_spaced_is_linspace_bit_for_bit():
    # connectors._spaced repeats np.linspace's arithmetic without its set-up: the same bits,
    # for scalars and for rows of ends, including steps that underflow and reversed spans
    from brickwork.unit.connectors import _spaced

    rng = np.random.default_rng(7)
    for n in (2, 3, 5, 11):
        for lo, hi in [(0.0, 1.0), (1.0, 0.0), (0.25, 0.25), (-3.7, 12.9), (1e-300, 2e-300),
                       tuple(rng.uniform(-1, 1, 2))]:
            assert np.array_equal(_spaced(lo, hi, n), np.linspace(lo, hi, n))
        lo, hi = rng.uniform(-5, 5, (2, 4))
        lo[1] = hi[1]                       # one row of zero steps
        got = _spaced(lo, hi, n)
        assert got.shape == (4, n)
        for i in range(4):
            assert np.array_equal(got[i], np.linspace(lo[i], hi[i], n))
