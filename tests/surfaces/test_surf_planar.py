import math

import numpy as np
import pytest

from brickwork.design.model import FormSpec
from brickwork.errors import DesignError
from brickwork.surfaces import Surface, make_surface, max_offset_thickness
from brickwork.surfaces.base import Reoriented


def rect(**kw):
    p = {"length": 1200.0, "height": 600.0}
    p.update(kw)
    return FormSpec("rectangle", p)


def test_rectangle_corners_and_direction(fdcheck):
    s = make_surface(rect(origin=(10.0, 20.0, 5.0), direction=(3.0, 4.0, 7.0)))
    assert isinstance(s, Surface) and s.kind == "rectangle" and not s.closed_u
    assert s.source_unit is None
    pts = s.evaluate(np.array([0, 1, 1, 0.0]), np.array([0, 0, 1, 1.0]))
    d = np.array([0.6, 0.8, 0.0])
    o = np.array([10.0, 20.0, 5.0])
    np.testing.assert_allclose(pts, [o, o + 1200 * d, o + 1200 * d + [0, 0, 600], o + [0, 0, 600]], atol=1e-9)
    n = s.normal(0.3, 0.4)
    np.testing.assert_allclose(n, np.cross(d, [0, 0, 1]), atol=1e-12)
    fdcheck(s)
    assert max_offset_thickness(s, 1) == math.inf
    assert max_offset_thickness(s, -1) == math.inf


def test_rectangle_vectorised_shapes():
    s = make_surface(rect())
    u, v = np.meshgrid(np.linspace(0, 1, 50), np.linspace(0, 1, 40), indexing="ij")
    assert s.evaluate(u, v).shape == (50, 40, 3)
    S, Su, Sv = s.derivatives(u, v)
    assert S.shape == Su.shape == Sv.shape == (50, 40, 3)
    assert s.evaluate(0.5, 0.5).shape == (3,)


def test_rectangle_frame_is_the_generic_frame_bit_for_bit():
    # the rectangle fills in its constant derivatives and normal; the generic frame computes
    # them at every point: the same bits, also on broadcast arguments and scalars
    s = make_surface(rect(origin=(10.0, 20.0, 5.0), direction=(3.0, -4.0, 7.0)))
    rng = np.random.default_rng(3)
    for u, v in [(rng.random(65), rng.random(65)), (rng.random((4, 1)), rng.random((1, 5))),
                 (0.3, 0.7), (rng.random((2, 3, 2)), 0.25)]:
        fast, generic = s.frame(u, v), Surface.frame(s, u, v)
        for a, b in zip(fast, generic):
            assert a.shape == b.shape and a.tobytes() == b.tobytes()
        uu, vv = np.broadcast_arrays(np.asarray(u, float), np.asarray(v, float))
        su = (s.evaluate(uu + 1e-3, vv) - s.evaluate(uu - 1e-3, vv)) / 2e-3
        np.testing.assert_allclose(fast[1], su, rtol=1e-9, atol=1e-6)


@pytest.mark.parametrize("kw,key", [
    ({"length": 0.0}, "form.length"),
    ({"height": -1.0}, "form.height"),
    ({"height": float("nan")}, "form.height"),
    ({"length": "long"}, "form.length"),
    ({"direction": (0.0, 0.0, 1.0)}, "form.direction"),
    ({"origin": (0.0, 0.0)}, "form.origin"),
    ({"origin": (0.0, float("inf"), 0.0)}, "form.origin"),
])
def test_rectangle_bad(kw, key):
    with pytest.raises(DesignError) as e:
        make_surface(rect(**kw))
    assert e.value.key == key


def test_missing_and_unknown():
    with pytest.raises(DesignError) as e:
        make_surface(FormSpec("rectangle", {"length": 10.0}))
    assert e.value.key == "form.height"
    with pytest.raises(DesignError) as e:
        make_surface(FormSpec("blob", {}))
    assert e.value.key == "form.kind"


CORNERS = ((0.0, 0.0, 0.0), (1000.0, 0.0, 0.0), (1100.0, 100.0, 800.0), (-50.0, 200.0, 700.0))


def test_quad_bilinear(fdcheck):
    s = make_surface(FormSpec("quad", {"corners": CORNERS}))
    P = np.array(CORNERS)
    np.testing.assert_allclose(s.evaluate([0, 1, 1, 0], [0, 0, 1, 1]), P, atol=1e-9)
    np.testing.assert_allclose(s.evaluate(0.5, 0.5), P.mean(axis=0), atol=1e-9)
    np.testing.assert_allclose(s.evaluate(0.25, 0.0), 0.75 * P[0] + 0.25 * P[1], atol=1e-9)
    fdcheck(s, rtol=1e-7)


@pytest.mark.parametrize("corners,word", [
    (((0, 0, 0), (10, 0, 0), (0, 0, 10), (10, 0, 10)), "without crossing"),      # bow-tie
    (((0, 0, 0), (10, 0, 0), (10, 0, 0), (10, 0, 0)), "without crossing"),       # collapsed
    (((0, 0, 0), (0, 0, 0), (0, 0, 0), (0, 0, 0)), "zero size"),                 # a point
    (((0, 0, 0), (10, 0, 0), (20, 0, 0), (30, 0, 0)), "without crossing"),       # a line
    (((0, 0, 0), (10, 0, 0), (10, 0, 10)), "exactly 4"),
    (((0, 0, 0), (10, 0, 0), (10, 0, 10), (0, 0)), "3D"),
    (((0, 0, 0), (10, 0, 0), (10, 0, 10), (0, float("nan"), 10)), "finite"),
])
def test_quad_bad_corners(corners, word):
    with pytest.raises(DesignError) as e:
        make_surface(FormSpec("quad", {"corners": tuple(tuple(map(float, c)) for c in corners)}))
    assert e.value.key == "form.corners"
    assert word in e.value.message


def _edges(n=9, bulge=150.0):
    t = np.linspace(0, 1, n)
    bottom = [(1000 * x, bulge * np.sin(np.pi * x), 0.0) for x in t]
    right = [(1000.0, 0.0, 800 * x) for x in t[:: max(1, n // 3)]] + [(1000.0, 0.0, 800.0)]
    top = [(1000 * (1 - x), 0.0, 800 + 100 * np.sin(np.pi * x)) for x in t]
    left = [(0.0, 0.0, 800.0), (0.0, 0.0, 0.0)]
    clean = lambda pts: tuple(tuple(float(c) for c in p) for p in pts)  # noqa: E731
    right = list(dict.fromkeys(clean(right)))
    return [clean(bottom), tuple(right), clean(top), clean(left)]


def test_quad_coons_boundary_and_arc_length(fdcheck):
    edges = _edges()
    s = make_surface(FormSpec("quad", {"edges": tuple(edges)}))
    # corners
    np.testing.assert_allclose(s.evaluate([0, 1, 1, 0], [0, 0, 1, 1]),
                               [edges[0][0], edges[0][-1], edges[2][0], edges[2][-1]], atol=1e-9)
    # boundary follows the edge curves: interpolated points lie on it
    u = np.linspace(0, 1, 2001)
    bot = s.evaluate(u, 0 * u)
    for p in edges[0]:
        assert np.min(np.linalg.norm(bot - np.array(p), axis=1)) < 0.5
    # the straight left edge stays straight
    left = s.evaluate(0 * u, u)
    np.testing.assert_allclose(left[:, :2], 0.0, atol=1e-9)
    # arc-length: equal steps in u give equal lengths along the bottom edge
    k = 10
    dense = s.evaluate(np.linspace(0, 1, 20001), 0.0)
    seg = np.linalg.norm(np.diff(dense, axis=0), axis=1)
    cum = np.concatenate([[0], np.cumsum(seg)]).reshape(-1)
    idx = np.linspace(0, 20000, k + 1).astype(int)
    lengths = np.diff(cum[idx])
    assert np.ptp(lengths) / lengths.mean() < 1e-3
    fdcheck(s)


def test_quad_coons_straight_edges_equal_bilinear():
    P = np.array(CORNERS)
    edges = tuple(tuple(map(tuple, np.array([P[i], P[(i + 1) % 4]]))) for i in range(4))
    c = make_surface(FormSpec("quad", {"edges": edges}))
    b = make_surface(FormSpec("quad", {"corners": CORNERS}))
    u, v = np.meshgrid(np.linspace(0, 1, 9), np.linspace(0, 1, 9))
    # straight edges of different lengths: arc-length equals linear parameter
    np.testing.assert_allclose(c.evaluate(u, v), b.evaluate(u, v), atol=1e-9)


def test_quad_edges_degree1():
    edges = _edges(n=5)
    s = make_surface(FormSpec("quad", {"edges": tuple(edges), "degree": 1}))
    pts = s.evaluate(np.linspace(0, 1, 5), 0.0)
    assert pts.shape == (5, 3)


def test_quad_bad_edges():
    edges = _edges()
    bad = list(edges)
    bad[1] = tuple((x + 5.0, y, z) for x, y, z in edges[1])
    with pytest.raises(DesignError) as e:
        make_surface(FormSpec("quad", {"edges": tuple(bad)}))
    assert e.value.key == "form.edges" and "closed loop" in e.value.message
    with pytest.raises(DesignError) as e:
        make_surface(FormSpec("quad", {"edges": tuple(edges[:3])}))
    assert e.value.key == "form.edges"
    bad = list(edges)
    bad[3] = ((0.0, 0.0, 800.0),)
    with pytest.raises(DesignError) as e:
        make_surface(FormSpec("quad", {"edges": tuple(bad)}))
    assert e.value.key == "form.edges" and "at least 2" in e.value.message
    # an edge reversed -> the loop is not closed
    bad = list(edges)
    bad[2] = tuple(reversed(edges[2]))
    with pytest.raises(DesignError) as e:
        make_surface(FormSpec("quad", {"edges": tuple(bad)}))
    assert e.value.key == "form.edges"
    # a degenerate edge (pole): the top edge collapsed to a point
    P = [(0.0, 0.0, 0.0), (10.0, 0.0, 0.0), (5.0, 0.0, 10.0), (5.0, 0.0, 10.0)]
    tri = ((P[0], P[1]), (P[1], P[2]), (P[2], P[3]), (P[3], P[0]))
    with pytest.raises(DesignError) as e:
        make_surface(FormSpec("quad", {"edges": tri}))
    assert e.value.key == "form.edges"
    with pytest.raises(DesignError) as e:
        make_surface(FormSpec("quad", {}))
    assert e.value.key == "form.corners"


def test_reorientation(fdcheck):
    base = make_surface(FormSpec("quad", {"corners": CORNERS}))
    s = make_surface(FormSpec("quad", {"corners": CORNERS}, swap_uv=True, reverse_u=True))
    assert isinstance(s, Reoriented)
    rng = np.random.default_rng(0)
    u, v = rng.uniform(0, 1, 50), rng.uniform(0, 1, 50)
    np.testing.assert_allclose(s.evaluate(u, v), base.evaluate(v, 1 - u), atol=1e-9)
    fdcheck(s, rtol=1e-7)
    r = make_surface(FormSpec("quad", {"corners": CORNERS}, reverse_v=True))
    np.testing.assert_allclose(r.normal(u, v), -base.normal(u, 1 - v), atol=1e-12)
    fdcheck(r, rtol=1e-7)
