"""Complex-curved wall: the ruled surface between a bottom and a top curve.

Both curves are interpolated through their points (degree ``min(degree, n-1)``,
default 3; 1 = polylines) and re-parameterised by arc length, so that equal
steps in u divide both curves into equal lengths (the thesis divides both
curves equally and connects the N-th points). S(u, v) = (1 - v) B(u) + v T(u).
"""

from __future__ import annotations

import numpy as np

from ..errors import DesignError
from .base import Surface
from .curves import ArcLengthCurve
from .validate import as_degree, as_points, bbox_diagonal, require


class TwoCurvesSurface(Surface):
    kind = "two-curves"

    def __init__(self, bottom: ArcLengthCurve, top: ArcLengthCurve):
        self.bottom = bottom
        self.top = top
        # interpolating splines of degree >= 2 have continuous tangents; polylines fold
        self.may_fold = min(bottom.degree, top.degree) < 2
        self._both = None
        if bottom._inv is not None and top._inv is not None and bottom.periodic == top.periodic:
            # both curves in one 6-coordinate spline: one call gives B and T
            from scipy.interpolate import make_interp_spline

            ud = np.linspace(0.0, 1.0, max(bottom._fast.t.size, top._fast.t.size))
            both = np.concatenate([bottom(ud), top(ud)], axis=1)
            if bottom.periodic:
                both[-1] = both[0]
            self._both = make_interp_spline(ud, both, k=3, bc_type="periodic" if bottom.periodic else None)
            self._dboth = self._both.derivative()

    def creases(self):
        """The corners of polyline curves: S is linear in u between them, so each corner of
        either curve folds the surface along u = its arc-length parameter."""
        cu = [c.breaks for c in (self.bottom, self.top) if c.degree == 1]
        cu = np.unique(np.concatenate(cu)) if cu else np.empty(0)
        if cu.size > 1:     # corners of both curves at the same place are one fold line
            cu = cu[np.concatenate([[True], np.diff(cu) > 1e-6])]
        return cu, np.empty(0)

    def _evaluate(self, u, v):
        vv = v[..., None]
        return (1 - vv) * self.bottom(u) + vv * self.top(u)

    def derivatives(self, u, v):
        u = self._wrap(u)
        v = np.asarray(v, dtype=float)
        u, v = np.broadcast_arrays(u, v)
        vv = v[..., None]
        if self._both is not None:
            uq = np.mod(u, 1.0) if self.bottom.periodic else u
            bt, dbt = self._both(uq), self._dboth(uq)
            b, t, db, dt = bt[..., :3], bt[..., 3:], dbt[..., :3], dbt[..., 3:]
        else:
            b, t = self.bottom(u), self.top(u)
            db, dt = self.bottom.derivative(u), self.top.derivative(u)
        s = (1 - vv) * b + vv * t
        su = (1 - vv) * db + vv * dt
        return s, su, t - b


def from_params(params: dict):
    degree = as_degree(params.get("degree", 3), "form.degree")
    bottom = as_points(require(params, "bottom"), "form.bottom", min_points=2)
    top = as_points(require(params, "top"), "form.top", min_points=2)
    surf = TwoCurvesSurface(ArcLengthCurve(bottom, degree, "form.bottom"),
                            ArcLengthCurve(top, degree, "form.top"))
    check_gap(surf)
    return surf, "form.top", "two-curves"


def check_gap(surf: TwoCurvesSurface, n: int = 4097, tol: float = 1e-6) -> None:
    """The curves must not touch or cross: min |T(u) - B(u)| >= tol x size.

    A dense sample finds the candidate minima, each refined with a bounded
    scalar minimisation so that a touch between samples is not missed.
    """
    from scipy.optimize import minimize_scalar   # (0.3-0.5 s to import: only two-curves designs pay it)

    u = np.linspace(0.0, 1.0, n)
    b, t = surf.bottom(u), surf.top(u)
    size = bbox_diagonal(np.concatenate([b, t]))
    d = np.linalg.norm(t - b, axis=1)
    inner = np.flatnonzero((d[1:-1] <= d[:-2]) & (d[1:-1] <= d[2:])) + 1
    cand = np.concatenate([[int(np.argmin(d))], inner[np.argsort(d[inner])[:8]]])
    best_u, best_d = float(u[cand[0]]), float(d[cand[0]])
    gap = lambda x: float(np.linalg.norm(surf.top(x) - surf.bottom(x)))  # noqa: E731
    for i in np.unique(cand):
        lo, hi = u[max(i - 1, 0)], u[min(i + 1, n - 1)]
        r = minimize_scalar(gap, bounds=(lo, hi), method="bounded", options={"xatol": 1e-12})
        if r.fun < best_d:
            best_u, best_d = float(r.x), float(r.fun)
    if not size > 0 or best_d <= tol * size:
        raise DesignError("form.top", f"bottom and top curves touch or cross near u={best_u:.2f}; "
                                      "they must not touch or cross")
