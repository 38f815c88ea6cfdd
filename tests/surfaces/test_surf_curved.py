import math

import numpy as np
import pytest

from brickwork.design.model import FormSpec
from brickwork.errors import DesignError
from brickwork.surfaces import make_surface, max_offset_thickness
from brickwork.surfaces.curves import ArcLengthCurve


def pts(a):
    return tuple(tuple(float(c) for c in p) for p in a)


def arc(n, r=100.0, z=0.0, a0=0.0, a1=np.pi, squeeze=1.0):
    t = np.linspace(a0, a1, n) ** squeeze if squeeze != 1.0 else np.linspace(a0, a1, n)
    return pts([(r * np.cos(x), r * np.sin(x), z) for x in t])


def _equal_lengths(curve_pts, k=10):
    dense = np.asarray(curve_pts)
    seg = np.linalg.norm(np.diff(dense, axis=0), axis=1)
    cum = np.concatenate([[0], np.cumsum(seg)])
    step = (len(dense) - 1) // k
    lengths = np.diff(cum[::step])
    return np.ptp(lengths) / lengths.mean()


def test_two_curves_arc_length_spacing(fdcheck):
    # bottom: unevenly spaced points on a spline-ish wave; top: an arc with few points
    x = np.linspace(0, 1, 12) ** 1.7
    bottom = pts([(1000 * s, 200 * np.sin(3 * s), 0.0) for s in x])
    top = pts([(1000 * s, 150 * np.sin(3 * s) + 30, 900.0) for s in np.linspace(0, 1, 5)])
    s = make_surface(FormSpec("two-curves", {"bottom": bottom, "top": top}))
    assert s.kind == "two-curves" and not s.closed_u
    u = np.linspace(0, 1, 20001)
    for v in (0.0, 1.0):
        assert _equal_lengths(s.evaluate(u, v)) < 1e-3
    # interpolates its points, endpoints exactly
    np.testing.assert_allclose(s.evaluate(0.0, 0.0), bottom[0], atol=1e-9)
    np.testing.assert_allclose(s.evaluate(1.0, 1.0), top[-1], atol=1e-9)
    b = s.evaluate(u, 0.0)
    for p in bottom:
        assert np.min(np.linalg.norm(b - np.array(p), axis=1)) < 0.05
    # ruled: straight between the N-th points
    np.testing.assert_allclose(s.evaluate(0.3, 0.25), 0.75 * s.evaluate(0.3, 0) + 0.25 * s.evaluate(0.3, 1),
                               atol=1e-9)
    fdcheck(s)


def test_arc_equal_chords():
    c = ArcLengthCurve(np.array(arc(25)), 3, "form.bottom")
    p = c(np.linspace(0, 1, 11))
    d = np.linalg.norm(np.diff(p, axis=0), axis=1)
    assert np.ptp(d) / d.mean() < 1e-3
    assert abs(c.length - 100 * np.pi) / (100 * np.pi) < 1e-4
    # |dC/du| is the length
    np.testing.assert_allclose(np.linalg.norm(c.derivative(np.linspace(0, 1, 7)), axis=1), c.length, rtol=1e-3)


def test_two_curves_polylines_exact():
    bottom = pts([(0, 0, 0), (300, 0, 0), (300, 100, 0)])        # length 400
    top = pts([(0, 0, 500), (400, 0, 500)])
    s = make_surface(FormSpec("two-curves", {"bottom": bottom, "top": top, "degree": 1}))
    np.testing.assert_allclose(s.evaluate(0.75, 0.0), (300, 0, 0), atol=1e-9)
    np.testing.assert_allclose(s.evaluate(0.875, 0.0), (300, 50, 0), atol=1e-9)
    np.testing.assert_allclose(s.evaluate(0.875, 1.0), (350, 0, 500), atol=1e-9)


def test_two_curves_ring_closed_and_thickness(fdcheck):
    ring_b = arc(17, a1=2 * np.pi)
    ring_t = arc(17, z=300.0, a1=2 * np.pi)
    s = make_surface(FormSpec("two-curves", {"bottom": ring_b, "top": ring_t}))
    assert s.closed_u
    np.testing.assert_allclose(s.evaluate(1.25, 0.3), s.evaluate(0.25, 0.3), atol=1e-9)
    # smooth across the seam (periodic interpolation)
    _, su0, _ = s.derivatives(0.0, 0.5)
    _, su1, _ = s.derivatives(1.0 - 1e-9, 0.5)
    np.testing.assert_allclose(su0, su1, rtol=0, atol=1e-6 * np.linalg.norm(su0))
    # the normal points outwards; offsetting inwards is limited by the radius
    n = s.normal(0.0, 0.5)
    assert n[0] > 0.99
    assert max_offset_thickness(s, 1) == math.inf
    assert abs(max_offset_thickness(s, -1) - 100.0) < 2.0
    fdcheck(s)


@pytest.mark.parametrize("params,key,word", [
    ({"bottom": ((0.0, 0.0, 0.0),), "top": ((0.0, 0.0, 1.0), (1.0, 0.0, 1.0))}, "form.bottom", "at least 2"),
    ({"bottom": ((0.0, 0.0, 0.0), (1.0, 0.0, 0.0)), "top": ((0.0, 1.0), (1.0, 1.0))}, "form.top", "3D"),
    ({"bottom": ((0.0, 0.0, 0.0), (1.0, 0.0, float("nan"))), "top": ((0.0, 0.0, 1.0), (1.0, 0.0, 1.0))},
     "form.bottom", "finite"),
    ({"bottom": ((0.0, 0.0, 0.0), (1.0, 0.0, 0.0)), "top": ((0.0, 0.0, 1.0), (1.0, 0.0, 1.0)), "degree": 0},
     "form.degree", "degree"),
    ({"bottom": ((0.0, 0.0, 0.0), (0.0, 0.0, 0.0)), "top": ((0.0, 0.0, 1.0), (1.0, 0.0, 1.0))},
     "form.bottom", "coincide"),
    ({"top": ((0.0, 0.0, 1.0), (1.0, 0.0, 1.0))}, "form.bottom", "required"),
])
def test_two_curves_bad_input(params, key, word):
    with pytest.raises(DesignError) as e:
        make_surface(FormSpec("two-curves", params))
    assert e.value.key == key
    assert word in e.value.message


def test_two_curves_coincident_and_crossing():
    b = arc(9)
    with pytest.raises(DesignError) as e:
        make_surface(FormSpec("two-curves", {"bottom": b, "top": b}))
    assert e.value.key == "form.top" and "must not touch or cross" in e.value.message
    # top dips below the bottom in the middle of a vertical wall -> crossing
    bottom = pts([(0, 0, 0), (500, 0, 0), (1000, 0, 0)])
    top = pts([(0, 0, 100), (500, 0, -100), (1000, 0, 100)])
    with pytest.raises(DesignError) as e:
        make_surface(FormSpec("two-curves", {"bottom": bottom, "top": top, "degree": 1}))
    assert e.value.key == "form.top" and "cross" in e.value.message
    # the top curve touches the bottom at one point
    bottom = pts([(0, 0, 0), (500, 0, 0), (1000, 0, 0)])
    top = pts([(0, 0, 100), (500, 0, 0), (1000, 0, 100)])
    with pytest.raises(DesignError) as e:
        make_surface(FormSpec("two-curves", {"bottom": bottom, "top": top}))
    assert e.value.key == "form.top"
    assert "u=0.5" in e.value.message


def test_nurbs_quarter_cylinder(cylinder, fdcheck):
    s = make_surface(FormSpec("surface", cylinder(full=False)))
    assert not s.closed_u
    rng = np.random.default_rng(3)
    u, v = rng.uniform(0, 1, 2000), rng.uniform(0, 1, 2000)
    p = s.evaluate(u, v)
    np.testing.assert_allclose(np.hypot(p[:, 0], p[:, 1]), 100.0, rtol=0, atol=1e-9)
    np.testing.assert_allclose(p[:, 2], 50.0 * v, atol=1e-9)
    np.testing.assert_allclose(s.evaluate([0, 1], [0, 1]), [(100, 0, 0), (0, 100, 50)], atol=1e-9)
    np.testing.assert_allclose(s.evaluate(0.5, 0.0), (100 / np.sqrt(2), 100 / np.sqrt(2), 0), atol=1e-9)
    fdcheck(s)
    # normal: Su (counter-clockwise) x Sv (+z) points outwards
    assert s.normal(0.5, 0.5) @ np.array([1, 1, 0]) > 0
    assert max_offset_thickness(s, 1) == math.inf
    assert abs(max_offset_thickness(s, -1) - 100.0) < 1e-3 * 100


def test_nurbs_full_cylinder_closed(cylinder, fdcheck):
    s = make_surface(FormSpec("surface", cylinder(full=True)))
    assert s.closed_u
    np.testing.assert_allclose(s.evaluate(1.1, 0.2), s.evaluate(0.1, 0.2), atol=1e-9)
    p = s.evaluate(np.linspace(0, 1, 101), 0.7)
    np.testing.assert_allclose(np.hypot(p[:, 0], p[:, 1]), 100.0, atol=1e-9)
    fdcheck(s)
    # the same cylinder with u, v exchanged wraps in v: rejected unless swapped back
    c = cylinder(full=True)
    pts_t = tuple(zip(*c["points"]))
    swapped = {"degree_u": 1, "degree_v": 2, "points": pts_t, "knots_u": c["knots_v"], "knots_v": c["knots_u"]}
    with pytest.raises(DesignError) as e:
        make_surface(FormSpec("surface", swapped))
    assert e.value.key == "form" and "swap_uv" in e.value.message
    ok = make_surface(FormSpec("surface", swapped, swap_uv=True))
    assert ok.closed_u
    np.testing.assert_allclose(ok.evaluate(0.3, 0.6), s.evaluate(0.3, 0.6), atol=1e-9)
    fdcheck(ok)


def test_nurbs_knot_domain_mapping():
    # unclamped-start domain [2, 5]: same as [0, 1] after mapping
    c = {"degree_u": 1, "degree_v": 1, "points": (((0, 0, 0), (0, 0, 10)), ((10, 0, 0), (10, 0, 10))),
         "knots_u": (2, 2, 5, 5), "knots_v": (-1, -1, 1, 1)}
    s = make_surface(FormSpec("surface", c))
    np.testing.assert_allclose(s.evaluate(0.5, 0.25), (5, 0, 2.5), atol=1e-12)


def _bad(c, **kw):
    d = dict(c)
    d.update(kw)
    return d


@pytest.mark.parametrize("change,key,word", [
    ({"knots_u": (0, 0, 0, 1, 1, 1, 1)}, "form.knots_u", "expected 12 values (count 9 + degree 2 + 1), got 7"),
    ({"knots_u": (0, 0, 0, 0.5, 0.25, 0.5, 0.5, 0.75, 0.75, 1, 1, 1)}, "form.knots_u", "non-decreasing"),
    ({"knots_v": (0, 0, 1, float("nan"))}, "form.knots_v", "finite"),
    ({"knots_v": (1, 1, 1, 1)}, "form.knots_v", "empty"),
    ({"knots_v": "0 0 1 1"}, "form.knots_v", "expected"),
    ({"degree_u": 0}, "form.degree_u", ">= 1"),
    ({"degree_v": 1.5}, "form.degree_v", ">= 1"),
    ({"degree_v": 5}, "form.points", "at least"),
])
def test_nurbs_bad(cylinder, change, key, word):
    with pytest.raises(DesignError) as e:
        make_surface(FormSpec("surface", _bad(cylinder(full=True), **change)))
    assert e.value.key == key
    assert word in e.value.message


def test_nurbs_bad_points(cylinder):
    c = cylinder(full=False)
    pts_ = [list(r) for r in c["points"]]
    for mutate, word in [
        (lambda p: p[1].__setitem__(0, (70.0, 70.0, 0.0, 0.0)), "> 0"),
        (lambda p: p[1].__setitem__(0, (70.0, 70.0, 0.0, -1.0)), "> 0"),
        (lambda p: p[1].__setitem__(0, (70.0, float("inf"), 0.0)), "finite"),
        (lambda p: p[1].__setitem__(0, (70.0, 70.0)), "3D"),
        (lambda p: p[1].pop(), "same number"),
    ]:
        q = [list(r) for r in pts_]
        mutate(q)
        with pytest.raises(DesignError) as e:
            make_surface(FormSpec("surface", _bad(c, points=tuple(map(tuple, q)))))
        assert e.value.key == "form.points", word
        assert word in e.value.message


def test_nurbs_pole_rejected():
    # a cone: the top row of control points collapsed to the apex -> degenerate edge
    c = {"degree_u": 1, "degree_v": 1,
         "points": (((0, 0, 0), (5, 5, 10)), ((10, 0, 0), (5, 5, 10)), ((10, 10, 0), (5, 5, 10))),
         "knots_u": (0, 0, 0.5, 1, 1), "knots_v": (0, 0, 1, 1)}
    with pytest.raises(DesignError) as e:
        make_surface(FormSpec("surface", c))
    assert e.value.key == "form.points" and "pole" in e.value.message


def test_nurbs_saddle_thickness(fdcheck):
    # z = x*y/100 over [-50, 50]^2 as a bicubic-ish (degree 2) Bezier patch: both curvature signs
    g = np.linspace(-50, 50, 3)
    pts_ = tuple(tuple((float(x), float(y), float(x * y / 100.0)) for y in g) for x in g)
    c = {"degree_u": 2, "degree_v": 2, "points": pts_, "knots_u": (0, 0, 0, 1, 1, 1), "knots_v": (0, 0, 0, 1, 1, 1)}
    s = make_surface(FormSpec("surface", c))
    fdcheck(s)
    t_plus, t_minus = max_offset_thickness(s, 1), max_offset_thickness(s, -1)
    # curvature of z = xy/a peaks at the centre: k = 1/a -> t = 100
    assert abs(t_plus - 100.0) < 1.0 and abs(t_minus - 100.0) < 1.0
