"""Complex-curved form given inline as a NURBS surface.

Params: ``degree_u``, ``degree_v``, ``points`` (grid ``points[i][j]`` = [x, y, z]
or [x, y, z, w], i along u; x, y, z are Euclidean, w > 0 the weight),
``knots_u``, ``knots_v`` (full knot vectors, count + degree + 1 values each).
Evaluated with scipy ``NdBSpline`` on homogeneous coordinates (w x, w y, w z, w),
then divided by w; derivatives by the quotient rule. The knot domain
[knots[p], knots[-p-1]] maps to the unit square.

A unit evaluates the surface some 15 times on small arrays (30-70 points), where
the ``NdBSpline.__call__`` wrapper (argument checks, re-deriving the flattened
coefficients and their strides on every call) cost twice the evaluation itself.
:meth:`NurbsSurface._hom` therefore calls the C routine behind it
(``scipy.interpolate._dierckx.evaluate_ndbspline``, scipy pinned in pyproject.toml)
with those arguments prepared once: the very same routine on the very same
inputs, so every value is bit-for-bit what ``NdBSpline.__call__`` returns. When
that private routine is missing or has another signature (another scipy), the
public call is used.
"""

from __future__ import annotations


import numpy as np
from scipy.interpolate import NdBSpline

try:  # the C routine behind NdBSpline.__call__ (see the module docstring)
    from scipy.interpolate._dierckx import evaluate_ndbspline as _evaluate_ndbspline
except ImportError:  # pragma: no cover - another scipy
    _evaluate_ndbspline = None

from ..errors import DesignError
from .base import Surface
from .validate import as_numbers, as_degree, require


_NU = {nu: np.array(nu, dtype=np.int64) for nu in ((0, 0), (1, 0), (0, 1))}


def _call_fast(args, xi, nu):
    t, len_t, k, extrapolate, c1r, num_c_tr, strides, indices = args
    return _evaluate_ndbspline(xi, t, len_t, k, nu, extrapolate, c1r, num_c_tr, strides, indices)


def _c0_knots(knots: np.ndarray, degree: int) -> np.ndarray:
    """The interior knot values of multiplicity >= degree: where the spline is only C0."""
    inner = knots[degree + 1:len(knots) - degree - 1]
    vals, counts = np.unique(inner, return_counts=True)
    return vals[counts >= degree]


def _c0_somewhere(knots: np.ndarray, degree: int) -> bool:
    """True when the spline is only C0 somewhere inside its domain (or everywhere: degree 1)."""
    return degree < 2 or bool(_c0_knots(knots, degree).size)


class NurbsSurface(Surface):
    """Tensor-product rational B-spline surface, domain mapped to [0, 1]^2."""

    kind = "surface"

    def __init__(self, degree_u: int, degree_v: int, points: np.ndarray, weights: np.ndarray,
                 knots_u: np.ndarray, knots_v: np.ndarray):
        self.degree_u = int(degree_u)
        self.degree_v = int(degree_v)
        self.points = np.asarray(points, dtype=float)          # (nu, nv, 3) Euclidean
        self.weights = np.asarray(weights, dtype=float)        # (nu, nv)
        self.knots_u = np.asarray(knots_u, dtype=float)
        self.knots_v = np.asarray(knots_v, dtype=float)
        p, q = self.degree_u, self.degree_v
        self.domain_u = (float(self.knots_u[p]), float(self.knots_u[-p - 1]))
        self.domain_v = (float(self.knots_v[q]), float(self.knots_v[-q - 1]))
        hom = np.concatenate([self.points * self.weights[..., None], self.weights[..., None]], axis=-1)
        self._spline = NdBSpline((self.knots_u, self.knots_v), hom, (p, q))
        self.rational = not np.allclose(self.weights, self.weights.flat[0])
        # tangent-continuous (C1 or better) where every interior knot's multiplicity
        # stays below the degree; degree 1 or full-multiplicity knots can fold
        self.may_fold = _c0_somewhere(self.knots_u, p) or _c0_somewhere(self.knots_v, q)
        self._fast = self._fast_args()

    def _fast_args(self):
        """Arguments of ``evaluate_ndbspline`` as ``NdBSpline.__call__`` derives them (None: use the call)."""
        if _evaluate_ndbspline is None:
            return None
        sp = self._spline
        try:
            c1 = sp._c.reshape(sp._c.shape[:2] + (-1,))
            strides = np.asarray([st // c1.dtype.itemsize for st in c1.strides], dtype=np.int64)
            args = (sp._t, sp._len_t, sp._k, bool(sp.extrapolate), c1.ravel(), c1.shape[-1], strides,
                    sp._indices_k1d)
            probe = np.array([[self.domain_u[0], self.domain_v[0]], [self.domain_u[1], self.domain_v[1]],
                              [0.5 * sum(self.domain_u), 0.3 * self.domain_v[0] + 0.7 * self.domain_v[1]]])
            for nu in ((0, 0), (1, 0), (0, 1)):
                got = _call_fast(args, probe, np.array(nu, dtype=np.int64))
                if not np.array_equal(got, sp(probe, nu=nu)):
                    return None
        except Exception:  # noqa: BLE001 - a private routine of another scipy: fall back
            return None
        return args

    def _hom(self, xi, nu):
        """Homogeneous values (or derivatives ``nu``) at ``xi`` (..., 2): ``self._spline(xi, nu=nu)``."""
        if self._fast is None:
            return self._spline(xi, nu=nu)
        flat = np.ascontiguousarray(xi.reshape(-1, 2), dtype=float)
        return _call_fast(self._fast, flat, _NU[nu]).reshape(xi.shape[:-1] + (4,))

    def creases(self):
        """Interior knots of multiplicity >= degree (the surface is only C0 there), mapped to [0, 1]."""
        out = []
        for knots, deg, (a, b) in ((self.knots_u, self.degree_u, self.domain_u),
                                   (self.knots_v, self.degree_v, self.domain_v)):
            c0 = _c0_knots(knots, deg)
            c0 = c0[(c0 > a) & (c0 < b)]
            out.append((c0 - a) / (b - a))
        return out[0], out[1]

    def _xi(self, u, v):
        """Knot-domain coordinates (..., 2) of broadcastable u, v."""
        (a, b), (c, d) = self.domain_u, self.domain_v
        xi = np.empty(np.broadcast_shapes(np.shape(u), np.shape(v)) + (2,))
        xi[..., 0] = a + u * (b - a)
        xi[..., 1] = c + v * (d - c)
        return xi

    def _evaluate(self, u, v):
        h = self._hom(self._xi(u, v), (0, 0))
        return h[..., :3] / h[..., 3:4]

    def derivatives(self, u, v):
        xi = self._xi(self._wrap(u), np.asarray(v, dtype=float))
        h = self._hom(xi, (0, 0))
        hu = self._hom(xi, (1, 0))
        hv = self._hom(xi, (0, 1))
        w = h[..., 3:4]
        s = h[..., :3] / w
        su = (hu[..., :3] - s * hu[..., 3:4]) / w * (self.domain_u[1] - self.domain_u[0])
        sv = (hv[..., :3] - s * hv[..., 3:4]) / w * (self.domain_v[1] - self.domain_v[0])
        return s, su, sv


def check_knots(knots, count: int, degree: int, key: str, end_knots_hint: str = "") -> np.ndarray:
    """Validate a full knot vector (count + degree + 1 values); returns it as float array."""
    expected = count + degree + 1
    k = as_numbers(knots, key, f"a list of {expected} numbers")
    if len(k) != expected:
        raise DesignError(key, f"expected {expected} values (count {count} + degree {degree} + 1), "
                               f"got {len(k)}{end_knots_hint}")
    if not np.all(np.isfinite(k)):
        raise DesignError(key, "knots must be finite numbers (no NaN or infinity)")
    if np.any(np.diff(k) < 0):
        i = int(np.flatnonzero(np.diff(k) < 0)[0])
        raise DesignError(key, f"knots must be non-decreasing; value {i + 1} ({k[i + 1]:g}) is smaller "
                               f"than value {i} ({k[i]:g})")
    a, b = k[degree], k[-degree - 1]
    if not b > a:
        raise DesignError(key, f"the knot domain [knots[{degree}], knots[{len(k) - degree - 1}]] is empty "
                               f"({a:g} .. {b:g}); it must have positive length")
    vals, mult = np.unique(k, return_counts=True)
    for val, m in zip(vals, mult):
        limit = degree if a < val < b else degree + 1
        if m > limit:
            raise DesignError(key, f"knot {val:g} is repeated {m} times; at most {limit} allowed "
                                   f"{'inside the domain' if limit == degree else 'at the ends'} "
                                   f"for degree {degree}")
    return k


def from_arrays(degree_u, degree_v, points, weights, knots_u, knots_v, key_prefix="form",
                end_knots_hint=""):
    """Validated :class:`NurbsSurface` from arrays (inline design or a .3dm file)."""
    p = as_degree(degree_u, f"{key_prefix}.degree_u")
    q = as_degree(degree_v, f"{key_prefix}.degree_v")
    pts = np.asarray(points, dtype=float)
    w = np.asarray(weights, dtype=float)
    nu, nv = pts.shape[:2]
    pk = f"{key_prefix}.points"
    if nu < p + 1 or nv < q + 1:
        raise DesignError(pk, f"a degree {p} x {q} surface needs at least {p + 1} x {q + 1} control points, "
                              f"got {nu} x {nv}")
    if not np.all(np.isfinite(pts)) or not np.all(np.isfinite(w)):
        raise DesignError(pk, "coordinates and weights must be finite numbers (no NaN or infinity)")
    if np.any(w <= 0):
        raise DesignError(pk, "weights (4th value of a point) must be > 0")
    ku = check_knots(knots_u, nu, p, f"{key_prefix}.knots_u", end_knots_hint)
    kv = check_knots(knots_v, nv, q, f"{key_prefix}.knots_v", end_knots_hint)
    return NurbsSurface(p, q, pts, w, ku, kv)


def parse_grid(raw, key: str):
    """points[i][j] = [x, y, z] or [x, y, z, w] -> (points (nu, nv, 3), weights (nu, nv))."""
    msg = "expected a grid of points: points[i][j] = [x, y, z] or [x, y, z, w], i along u"
    if isinstance(raw, (str, bytes)):
        raise DesignError(key, msg)
    try:
        rows = [list(r) for r in raw]
    except TypeError:
        raise DesignError(key, msg) from None
    if not rows or any(len(r) != len(rows[0]) for r in rows) or not rows[0]:
        raise DesignError(key, msg + "; every row must have the same number of points (at least 1)")
    dims = set()
    vals = []
    for i, r in enumerate(rows):
        out = []
        for j, p in enumerate(r):
            try:
                q = [float(c) for c in p]
            except (TypeError, ValueError):
                raise DesignError(key, f"point [{i}][{j}] must be [x, y, z] or [x, y, z, w], got {p!r}") from None
            if len(q) not in (3, 4):
                raise DesignError(key, f"point [{i}][{j}] must be [x, y, z] (3D) or [x, y, z, w], "
                                       f"got {len(q)} values")
            dims.add(len(q))
            out.append(q + [1.0] if len(q) == 3 else q)
        vals.append(out)
    arr = np.asarray(vals, dtype=float)
    if not np.all(np.isfinite(arr)):
        raise DesignError(key, "coordinates and weights must be finite numbers (no NaN or infinity)")
    return arr[..., :3], arr[..., 3]


def from_params(params: dict):
    pts, w = parse_grid(require(params, "points"), "form.points")
    surf = from_arrays(require(params, "degree_u"), require(params, "degree_v"), pts, w,
                       require(params, "knots_u"), require(params, "knots_v"))
    return surf, "form.points", "nurbs"


__all__ = ["NurbsSurface", "from_arrays", "from_params", "check_knots", "parse_grid"]
