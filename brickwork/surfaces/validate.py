"""Shared input parsing and geometric validation of design surfaces.

``make_surface`` calls :func:`finalize` on every surface a kind module built:
it applies the design's reorientation, detects a wrap in u (``closed_u``) and
checks the surface on a dense sample grid (finite, no degenerate area, no fold).
:func:`max_offset_thickness` tells later stages how thick a unit may be before
its offset side self-intersects locally.
"""

from __future__ import annotations

import math
from numbers import Integral, Real

import numpy as np

from ..errors import DesignError
from .base import Reoriented, Surface

SAMPLES = 64            # dense validation grid (SAMPLES x SAMPLES)
CLOSED_TOL = 1e-6       # x bounding-box diagonal
AREA_TOL = 1e-9         # |Su x Sv| < AREA_TOL x diag^2 is degenerate


# -- parameter parsing -------------------------------------------------------

def require(params: dict, name: str):
    """The value of ``params[name]``; DesignError ``form.<name>`` when missing."""
    if name not in params or params[name] is None:
        raise DesignError(f"form.{name}", "is required for this form kind")
    return params[name]


def as_points(value, key: str, min_points: int = 2) -> np.ndarray:
    """A list of 3D points -> (n, 3) float array; DesignError naming ``key``."""
    if isinstance(value, (str, bytes)):
        raise DesignError(key, f"expected a list of [x, y, z] points, got {value!r}")
    try:
        rows = list(value)
    except TypeError:
        raise DesignError(key, f"expected a list of [x, y, z] points, got {value!r}") from None
    pts = []
    for i, p in enumerate(rows):
        try:
            q = [float(c) for c in p]
        except (TypeError, ValueError):
            raise DesignError(key, f"point {i} must be three numbers [x, y, z], got {p!r}") from None
        if len(q) != 3:
            raise DesignError(key, f"point {i} must be three numbers [x, y, z] (3D), got {len(q)} values")
        pts.append(q)
    if len(pts) < min_points:
        raise DesignError(key, f"needs at least {min_points} points, got {len(pts)}")
    arr = np.asarray(pts, dtype=float).reshape(-1, 3)
    if not np.all(np.isfinite(arr)):
        raise DesignError(key, "coordinates must be finite numbers (no NaN or infinity)")
    return arr


def as_numbers(value, key: str, what: str) -> np.ndarray:
    """A list of numbers -> float array; DesignError saying ``expected <what>`` otherwise."""
    if isinstance(value, (str, bytes)):
        raise DesignError(key, f"expected {what}, got {value!r}")
    try:
        return np.asarray([float(c) for c in value], dtype=float)
    except (TypeError, ValueError):
        raise DesignError(key, f"expected {what}, got {value!r}") from None


def as_point(value, key: str) -> np.ndarray:
    """One 3D point -> (3,) float array."""
    q = as_numbers(value, key, "a point [x, y, z] of three numbers")
    if q.shape != (3,):
        raise DesignError(key, f"expected a point [x, y, z] of three numbers, got {len(q)} values")
    if not np.all(np.isfinite(q)):
        raise DesignError(key, "coordinates must be finite numbers (no NaN or infinity)")
    return q


def as_positive(value, key: str) -> float:
    """A finite length > 0 (mm)."""
    if isinstance(value, bool) or not isinstance(value, Real):
        raise DesignError(key, f"expected a positive length, got {value!r}")
    x = float(value)
    if not math.isfinite(x) or x <= 0:
        raise DesignError(key, f"expected a positive finite length, got {value!r}")
    return x


def as_degree(value, key: str, allowed=None) -> int:
    """An integer degree >= 1 (optionally restricted to ``allowed``)."""
    ok = not isinstance(value, bool) and (
        isinstance(value, Integral) or (isinstance(value, Real) and float(value).is_integer())
    )
    if not ok or int(value) < 1:
        raise DesignError(key, f"expected an integer degree >= 1, got {value!r}")
    d = int(value)
    if allowed is not None and d not in allowed:
        raise DesignError(key, f"expected one of {sorted(allowed)}, got {d}")
    return d


# -- finalize: reorientation, closed_u, geometric checks ---------------------

class Oriented(Reoriented):
    """:class:`Reoriented` with analytic chain-rule derivatives of the inner surface."""

    def derivatives(self, u, v):
        u = self._wrap(u)
        v = np.asarray(v, dtype=float)
        u, v = np.broadcast_arrays(u, v)
        a, b = self._map(u, v)
        s, sa, sb = self.inner.derivatives(a, b)
        if self.swap_uv:            # inner a = v', b = u'
            su, sv = sb, sa
        else:
            su, sv = sa, sb
        if self.reverse_u:
            su = -su
        if self.reverse_v:
            sv = -sv
        return s, su, sv


def _grid(n: int = SAMPLES):
    t = np.linspace(0.0, 1.0, n)
    return np.meshgrid(t, t, indexing="ij")   # [i, j] = (u_i, v_j)


def bbox_diagonal(points: np.ndarray) -> float:
    p = points.reshape(-1, 3)
    return float(np.linalg.norm(p.max(axis=0) - p.min(axis=0)))


def _messages(kind: str, key: str):
    """(degenerate message, fold message) templates for a form kind; {u} {v} filled in."""
    if kind == "quad-corners":
        m = ("corners must be given in order bottom-left, bottom-right, top-right, top-left "
             "without crossing")
        return (f"the quad collapses near u={{u}}, v={{v}} (zero area); {m}",
                f"the quad folds over itself near u={{u}}, v={{v}}; {m}")
    if kind == "quad-edges":
        m = ("edges must be given in order bottom (left to right), right (bottom to top), "
             "top (right to left), left (top to bottom), forming a simple loop that does not cross itself")
        return (f"the patch collapses near u={{u}}, v={{v}} (zero area or an edge shrunk to a point); {m}",
                f"the patch folds over itself near u={{u}}, v={{v}}; {m}")
    if kind == "two-curves":
        m = "they must not touch or cross"
        return (f"bottom and top curves touch or cross near u={{u}}; {m}",
                f"bottom and top curves cross near u={{u}}; {m}")
    m = ("control points must span a surface with non-zero area everywhere (no poles, "
         "collapsed edges or folds)")
    return (f"the surface is degenerate near u={{u}}, v={{v}} (zero area or a pole); {m}",
            f"the surface folds over itself near u={{u}}, v={{v}}; {m}")


def check_geometry(surface: Surface, key: str, kind: str, n: int = SAMPLES) -> float:
    """Finite, non-degenerate, unfolded on an n x n grid. Returns the bbox diagonal."""
    uu, vv = _grid(n)
    s, su, sv = surface.derivatives(uu, vv)
    if not (np.all(np.isfinite(s)) and np.all(np.isfinite(su)) and np.all(np.isfinite(sv))):
        raise DesignError(key, "the surface evaluates to non-finite coordinates; "
                               "all values must be finite numbers")
    diag = bbox_diagonal(s)
    degen_msg, fold_msg = _messages(kind, key)
    if not diag > 0:
        raise DesignError(key, "the surface has zero size (all its points coincide); "
                          + degen_msg.split("; ", 1)[1])
    cr = np.cross(su, sv)
    area = np.linalg.norm(cr, axis=-1)
    bad = area < AREA_TOL * diag * diag
    if np.any(bad):
        i, j = np.argwhere(bad)[0]
        raise DesignError(key, degen_msg.format(u=f"{uu[i, j]:.2f}", v=f"{vv[i, j]:.2f}"))
    nrm = cr / area[..., None]
    du = np.einsum("ijk,ijk->ij", nrm[1:, :], nrm[:-1, :])
    dv = np.einsum("ijk,ijk->ij", nrm[:, 1:], nrm[:, :-1])
    for d, sl in ((du, (slice(1, None), slice(None))), (dv, (slice(None), slice(1, None)))):
        if np.any(d < 0):
            i, j = np.argwhere(d < 0)[0]
            uf = uu[sl][i, j]
            vf = vv[sl][i, j]
            raise DesignError(key, fold_msg.format(u=f"{uf:.2f}", v=f"{vf:.2f}"))
    return diag


def detect_closed(surface: Surface, diag: float, n: int = SAMPLES) -> tuple[bool, bool]:
    """(closed_u, closed_v): S(0,v) == S(1,v) for all sampled v (and likewise in v)."""
    t = np.linspace(0.0, 1.0, n)
    tol = CLOSED_TOL * diag
    a = surface.evaluate(np.zeros_like(t), t)
    b = surface.evaluate(np.ones_like(t), t)
    cu = bool(np.all(np.linalg.norm(a - b, axis=-1) <= tol))
    a = surface.evaluate(t, np.zeros_like(t))
    b = surface.evaluate(t, np.ones_like(t))
    cv = bool(np.all(np.linalg.norm(a - b, axis=-1) <= tol))
    return cu, cv


def finalize(surface: Surface, form, key: str, kind: str, source_unit=None) -> Surface:
    """Reorient, detect closed_u, validate; return the surface ``make_surface`` hands out.

    ``key`` names the design key blamed for geometric problems; ``kind`` picks
    the message wording ("quad-corners", "quad-edges", "two-curves", "nurbs", ...).
    """
    surface.closed_u = False
    if form.swap_uv or form.reverse_u or form.reverse_v:
        surface = Oriented(surface, form.swap_uv, form.reverse_u, form.reverse_v, closed_u=False)
    diag = check_geometry(surface, key, kind)
    cu, cv = detect_closed(surface, diag)
    if cv and cu:
        raise DesignError("form", "surface is closed in both u and v (like a torus); "
                                  "brickwork can wrap the grid in one direction only")
    if cv:
        raise DesignError("form", "surface is closed in v; set swap_uv = true so that it wraps in u")
    surface.closed_u = cu
    surface.source_unit = source_unit
    return surface


# -- offset thickness limit ----------------------------------------------------

def _second_derivatives(surface: Surface, uu, vv, h: float, side: int):
    """One-sided (side=+1 forward, -1 backward) second derivatives from analytic firsts,
    falling back to the other side at the domain boundary."""
    _, su0, sv0 = surface.derivatives(uu, vv)
    if surface.closed_u:
        du = np.full_like(uu, side * h)
    else:
        du = np.where((uu + side * h > 1.0) | (uu + side * h < 0.0), -side * h, side * h)
    dv = np.where((vv + side * h > 1.0) | (vv + side * h < 0.0), -side * h, side * h)
    _, su1, _ = surface.derivatives(uu + du, vv)
    _, su2, sv2 = surface.derivatives(uu, vv + dv)
    suu = (su1 - su0) / du[..., None]
    svv = (sv2 - sv0) / dv[..., None]
    suv = (su2 - su0) / dv[..., None]
    return su0, sv0, suu, suv, svv


def _side_curvature(su, sv, suu, suv, svv, sign):
    n = np.cross(su, sv)
    n = n / np.linalg.norm(n, axis=-1, keepdims=True)
    E = np.einsum("...k,...k", su, su)
    F = np.einsum("...k,...k", su, sv)
    G = np.einsum("...k,...k", sv, sv)
    L = np.einsum("...k,...k", suu, n)
    M = np.einsum("...k,...k", suv, n)
    N = np.einsum("...k,...k", svv, n)
    det = E * G - F * F
    H = (E * N - 2.0 * F * M + G * L) / (2.0 * det)
    K = (L * N - M * M) / det
    return sign * H + np.sqrt(np.maximum(H * H - K, 0.0))


def max_offset_thickness(surface: Surface, sign: float = 1.0, samples: int = SAMPLES) -> float:
    """Largest thickness t for which S + sign*t*N does not self-intersect locally.

    The minimum over an ``samples`` x ``samples`` grid of 1/k, with k the
    largest principal curvature bending toward the offset side (towards
    ``sign * N``, N = Su x Sv normalised). ``inf`` when nothing bends that way
    (flat surfaces, or offsets to the convex side). Second derivatives are
    one-sided finite differences of the analytic first derivatives, taken on
    both sides and the smaller curvature kept, so that a crease (polyline
    kink) does not pollute its neighbours.
    """
    sgn = 1.0 if sign >= 0 else -1.0
    uu, vv = _grid(samples)
    h = 1e-5
    ks = []
    for side in (1, -1):
        su, sv, suu, suv, svv = _second_derivatives(surface, uu, vv, h, side)
        ks.append(_side_curvature(su, sv, suu, suv, svv, sgn))
    k = np.minimum(ks[0], ks[1])
    s = surface.evaluate(uu, vv)
    diag = bbox_diagonal(s)
    if not np.isfinite(diag) or diag <= 0:
        return math.inf
    k = np.where(np.isfinite(k), k, 0.0)
    kmax = float(np.max(k))
    if kmax <= 1e-9 / diag:
        return math.inf
    return 1.0 / kmax
