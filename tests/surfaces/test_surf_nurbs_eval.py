"""NurbsSurface evaluates through scipy's C routine with cached arguments: bit-identical to NdBSpline."""

import pickle

import numpy as np

from brickwork.surfaces.nurbs import from_arrays


def _rational_surface():
    rng = np.random.default_rng(7)
    nu, nv, p, q = 7, 5, 3, 2
    gu, gv = np.meshgrid(np.linspace(0, 300, nu), np.linspace(0, 120, nv), indexing="ij")
    pts = np.stack([gu, gv, 20 * np.sin(gu / 90) + rng.uniform(-3, 3, gu.shape)], axis=-1)
    w = rng.uniform(0.6, 1.8, (nu, nv))
    ku = [0, 0, 0, 0, 0.2, 0.45, 0.7, 1, 1, 1, 1]          # interior knots, non-uniform
    kv = [2, 2, 2, 2.5, 3, 4, 4, 4]                         # domain not [0, 1]
    return from_arrays(p, q, pts, w, ku, kv)


def _reference(surf, u, v):
    """The pre-cache evaluation: NdBSpline.__call__ on the knot-domain coordinates."""
    (a, b), (c, d) = surf.domain_u, surf.domain_v
    u, v = np.broadcast_arrays(np.asarray(u, float), np.asarray(v, float))
    xi = np.stack([a + u * (b - a), c + v * (d - c)], axis=-1)
    h, hu, hv = (surf._spline(xi, nu=nu) for nu in ((0, 0), (1, 0), (0, 1)))
    w = h[..., 3:4]
    s = h[..., :3] / w
    su = (hu[..., :3] - s * hu[..., 3:4]) / w * (b - a)
    sv = (hv[..., :3] - s * hv[..., 3:4]) / w * (d - c)
    return s, su, sv


def test_cached_evaluation_is_bit_identical_to_ndbspline():
    surf = _rational_surface()
    assert surf.rational
    assert surf._fast is not None, "the pinned scipy's evaluate_ndbspline was not usable"
    rng = np.random.default_rng(3)
    cases = [
        (rng.random(61), rng.random(61)),                              # 1-D
        (rng.random((4, 9)), rng.random((4, 9))),                      # 2-D
        (np.linspace(0, 1, 11)[:, None], np.linspace(0, 1, 6)[None]),  # broadcast, edges and knots
        (np.float64(0.45), np.float64(1.0)),                           # scalars
    ]
    for u, v in cases:
        got = surf.derivatives(u, v)
        want = _reference(surf, u, v)
        for g, w in zip(got, want):
            assert g.shape == w.shape
            assert np.array_equal(g, w)
        assert np.array_equal(surf.evaluate(u, v), want[0])


def test_public_fallback_and_pickle_give_the_same_values():
    surf = _rational_surface()
    u, v = np.random.default_rng(5).random((2, 40))
    fast = surf.derivatives(u, v)
    clone = pickle.loads(pickle.dumps(surf))                 # Dask ships the surface pickled
    slow = _rational_surface()
    slow._fast = None                                        # another scipy: the public call
    for a, b, c in zip(fast, clone.derivatives(u, v), slow.derivatives(u, v)):
        assert np.array_equal(a, b)
        assert np.array_equal(a, c)
