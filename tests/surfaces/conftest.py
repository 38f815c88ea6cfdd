import numpy as np
import pytest


def fd_check(surface, n=7, h=1e-6, rtol=1e-5, lo=0.02, hi=0.98):
    """Analytic derivatives agree with central finite differences of evaluate()."""
    rng = np.random.default_rng(1)
    u = rng.uniform(lo, hi, n * n)
    v = rng.uniform(lo, hi, n * n)
    s, su, sv = surface.derivatives(u, v)
    np.testing.assert_allclose(s, surface.evaluate(u, v), rtol=0, atol=1e-9 * (1 + np.abs(s).max()))
    fu = (surface.evaluate(u + h, v) - surface.evaluate(u - h, v)) / (2 * h)
    fv = (surface.evaluate(u, v + h) - surface.evaluate(u, v - h)) / (2 * h)
    scale = max(np.abs(su).max(), np.abs(sv).max())
    np.testing.assert_allclose(su, fu, rtol=0, atol=rtol * scale)
    np.testing.assert_allclose(sv, fv, rtol=0, atol=rtol * scale)


def cylinder_nurbs(radius=100.0, height=50.0, full=True):
    """Rational degree-2 (u) x degree-1 (v) cylinder params; full or a quarter."""
    w = np.sqrt(0.5)
    if full:
        ring = [(1, 0), (1, 1), (0, 1), (-1, 1), (-1, 0), (-1, -1), (0, -1), (1, -1), (1, 0)]
        ws = [1, w, 1, w, 1, w, 1, w, 1]
        knots_u = (0, 0, 0, 0.25, 0.25, 0.5, 0.5, 0.75, 0.75, 1, 1, 1)
    else:
        ring = [(1, 0), (1, 1), (0, 1)]
        ws = [1, w, 1]
        knots_u = (0, 0, 0, 1, 1, 1)
    pts = tuple(
        tuple((radius * x, radius * y, z, wi) for z in (0.0, height)) for (x, y), wi in zip(ring, ws)
    )
    return {"degree_u": 2, "degree_v": 1, "points": pts, "knots_u": knots_u, "knots_v": (0, 0, 1, 1)}


@pytest.fixture
def fdcheck():
    return fd_check


@pytest.fixture
def cylinder():
    return cylinder_nurbs
