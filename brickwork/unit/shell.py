"""Shell coordinates: X(u, v, t) = S(u, v) + sign * t * N(u, v).

Every solid of a unit (body, tab, notch, pocket, label) is a box in these
coordinates, so it follows the curvature of the surface in every direction.
Metric lengths are turned into parameter steps with the gradient norms of u
and v at the point in question: a face offset by ``d * |grad u|`` in u lies
``d`` millimetres away (to first order), even on a skewed parameterisation.
"""

from __future__ import annotations

import numpy as np

_H = 1e-6
_SIDE = 1e-7      # parameter step to either side of a crease for its faces' normals


class Shell:
    """The solid coordinate map of a design surface offset to a thickness."""

    def __init__(self, surface, sign: float, thickness: float):
        self.surface = surface
        self.sign = float(sign)
        self.thickness = float(thickness)
        cu, cv = surface.creases() if hasattr(surface, "creases") else (np.empty(0), np.empty(0))
        self.creases = (np.asarray(cu, float), np.asarray(cv, float))
        # the surface folds along a crease line in u or v (polyline corners, C0 knots)
        self.folded = bool(self.creases[0].size or self.creases[1].size)

    def points(self, u, v, t) -> np.ndarray:
        """X(u, v, t) for broadcastable arrays -> (..., 3)."""
        # the surface at (u, v) only: levels of t over the same points (a lattice's front
        # and back, a pocket's floor, back and top) are broadcast in the offset term, so
        # the surface is not evaluated again for every level
        u, v = np.broadcast_arrays(np.asarray(u, float), np.asarray(v, float))
        s, _, _, n = self.surface.frame(u, v)
        return self._offset(s, u, v, n, t)

    def _offset(self, s, u, v, n, t):
        """X(u, v, t) from the surface's points ``s`` and normals ``n`` at (u, v)."""
        return s + (self.sign * np.asarray(t, float))[..., None] * self.mitred(u, v, n)

    def mitred(self, u, v, n) -> np.ndarray:
        """The offset direction: the unit normal ``n`` of the surface at (u, v), except on a
        crease line (a polyline corner, a C0 knot; exactly at the parameter the lattice puts
        there), where one side's normal would offset the corner along that side only, so
        the facets of the other side and their offsets would cross within a thickness of
        a concave fold. There the direction is the mitre m with m . n_i = 1 for the normals
        n_i of the faces meeting at the point: X(u, v, t) then lies t from every one of them."""
        cu, cv = self.creases
        if not (cu.size or cv.size):
            return n
        u, v = np.broadcast_arrays(np.asarray(u, float), np.asarray(v, float))
        on_u = np.isin(u, cu) if cu.size else np.zeros(u.shape, bool)
        on_v = np.isin(v, cv) if cv.size else np.zeros(v.shape, bool)
        hit = on_u | on_v
        if not hit.any():
            return n
        n = np.array(n, dtype=float, copy=True)
        uh, vh = u[hit], v[hit]
        du = np.where(on_u[hit], _SIDE, 0.0)
        dv = np.where(on_v[hit], _SIDE, 0.0)
        sides = [self.surface.normal(uh + a * du, vh + b * dv) for a in (-1.0, 1.0) for b in (-1.0, 1.0)]
        N = np.stack(sides, axis=-2)                                   # (k, 4, 3)
        # least-norm m with N m = 1 (two distinct normals: m = (n1 + n2) / (1 + n1 . n2))
        G = np.einsum("kij,klj->kil", N, N)                            # (k, 4, 4)
        w = np.linalg.pinv(G, rcond=1e-9) @ np.ones((len(uh), 4, 1))
        m = np.einsum("kij,kio->kj", N, w)
        n[hit] = m
        return n

    def gradient_norms(self, u, v, t):
        """(|grad u|, |grad v|) at X(u, v, t): parameter change per millimetre across u / v faces."""
        # the surface at (u, v) only: t (often a few levels over the same points) is
        # broadcast afterwards, in the offset terms of _norms
        _, dsu, dsv, n = self.surface.frame(*_stencil(np.asarray(u, float), np.asarray(v, float)))
        return self._norms(dsu[0], dsv[0], n, t)

    def points_and_gradient_norms(self, u, v, t, gu, gv, gt):
        """(points(u, v, t), gradient_norms(gu, gv, gt)) from one evaluation of the surface.
        On the small arrays of one unit a call of the surface costs far more than its
        points; the surface is evaluated point by point, so each point comes out of the
        joined call as it does alone."""
        u, v = np.broadcast_arrays(np.asarray(u, float), np.asarray(v, float))
        su, sv = np.broadcast_arrays(*_stencil(np.asarray(gu, float), np.asarray(gv, float)))
        k = u.size
        s, dsu, dsv, n = self.surface.frame(np.concatenate([u.ravel(), su.ravel()]),
                                            np.concatenate([v.ravel(), sv.ravel()]))
        at, around = u.shape + (3,), su.shape + (3,)
        x = self._offset(s[:k].reshape(at), u, v, n[:k].reshape(at), t)
        return x, self._norms(dsu[k:].reshape(around)[0], dsv[k:].reshape(around)[0], n[k:].reshape(around), gt)

    def _norms(self, su, sv, n, t):
        """gradient_norms from the surface's derivatives su, sv at the points and its
        normals n at the points of their :func:`_stencil`."""
        t = np.asarray(t, float)
        nu = (n[1] - n[2]) / (2 * _H)
        nv = (n[3] - n[4]) / (2 * _H)
        st = (self.sign * t)[..., None]
        xu = su + st * nu
        xv = sv + st * nv
        guu = np.einsum("...i,...i->...", xu, xu)
        gvv = np.einsum("...i,...i->...", xv, xv)
        guv = np.einsum("...i,...i->...", xu, xv)
        det = guu * gvv - guv * guv
        det = np.where(det > 0, det, np.nan)
        return np.sqrt(gvv / det), np.sqrt(guu / det)


# the stencil's steps (u, v): each point and its neighbours at u +- h, v +- h; -0.0 where a
# parameter stays (x + -0.0 is x for every x, signed zeros included; x + -h is x - h)
_STEPS = np.array([[-0.0, _H, -_H, -0.0, -0.0], [-0.0, -0.0, -0.0, _H, -_H]])


def _stencil(u, v):
    """(5, ...) parameters of the points (u, v) and of their neighbours at u +- h, v +- h,
    whose normals give the derivatives of the normal in Shell._norms: one surface
    evaluation for all five (per-call overhead dominates for the small arrays a unit needs)."""
    steps = _STEPS.reshape((2, 5) + (1,) * max(np.ndim(u), np.ndim(v)))
    return u + steps[0], v + steps[1]


def strips(creases: np.ndarray, a: np.ndarray):
    """(lo, hi) of the interval between creases that holds each parameter ``a`` (arrays like
    ``a``), or (None, None) when there is no crease in that direction."""
    if not len(creases):
        return None, None
    edges = np.concatenate([[-np.inf], creases, [np.inf]])
    k = np.searchsorted(creases, a)
    return edges[k], edges[k + 1]


_SHEET_H = 1e-7    # parameter step that continues a strip's sheet beyond its crease


def sheet(shell: "Shell", u, v, t, bounds):
    """X(u, v, t) for 1-D arrays, continued as a plane beyond the crease lines that bound each
    sample's strip (``bounds`` = (:func:`strips` in u, in v)): the back face of a folded
    surface is every strip's offset sheet, each extended to the mitre where it meets the next
    (:meth:`Shell.mitred`), so a sample there is measured against its own strip's sheet
    rather than against the other strip's."""
    (ulo, uhi), (vlo, vhi) = bounds
    if ulo is None and vlo is None:
        return shell.points(u, v, t)
    eps = 1e-9
    uc = u if ulo is None else np.clip(u, ulo + eps, uhi - eps)
    vc = v if vlo is None else np.clip(v, vlo + eps, vhi - eps)
    x = shell.points(uc, vc, t)
    if ulo is not None:
        du = np.sign(0.5 * (ulo + uhi) - uc) * _SHEET_H          # a step that stays inside the strip
        du = np.where(np.isfinite(du) & (du != 0), du, _SHEET_H)
        x = x + ((u - uc) / du)[:, None] * (shell.points(uc + du, vc, t) - shell.points(uc, vc, t))
    if vlo is not None:
        dv = np.sign(0.5 * (vlo + vhi) - vc) * _SHEET_H
        dv = np.where(np.isfinite(dv) & (dv != 0), dv, _SHEET_H)
        x = x + ((v - vc) / dv)[:, None] * (shell.points(uc, vc + dv, t) - shell.points(uc, vc, t))
    return x


def project_on_sheets(shell: "Shell", closed_u: bool, p, u, v, t, bounds, steps: int = 4):
    """Distances (n,) from points p (n, 3) to :func:`sheet` X(., ., t), Gauss-Newton from
    (u, v) with finite-difference derivatives (``steps`` steps)."""
    def clamp(u, v):
        return (np.mod(u, 1.0) if closed_u else np.clip(u, 0.0, 1.0)), np.clip(v, 0.0, 1.0)

    h = _SHEET_H
    tt = np.full_like(u, t)
    for _ in range(steps):
        x = sheet(shell, u, v, tt, bounds)
        xu = (sheet(shell, u + h, v, tt, bounds) - sheet(shell, u - h, v, tt, bounds)) / (2 * h)
        xv = (sheet(shell, u, v + h, tt, bounds) - sheet(shell, u, v - h, tt, bounds)) / (2 * h)
        r = p - x
        a, b, c = (xu * xu).sum(-1), (xu * xv).sum(-1), (xv * xv).sum(-1)
        ru, rv = (xu * r).sum(-1), (xv * r).sum(-1)
        det = a * c - b * b
        det = np.where(np.abs(det) > 0, det, 1.0)
        u, v = clamp(u + (c * ru - b * rv) / det, v + (a * rv - b * ru) / det)
    x = sheet(shell, u, v, tt, bounds)
    return np.linalg.norm(p - x, axis=-1)


def kinked(normals: np.ndarray, axis: int, cos_limit: float) -> bool:
    """True where one step between unit normals along ``axis`` turns past the limit and far
    more than its neighbours do: a fold (a polyline corner), not the steady turning of a
    smooth curve."""
    n = np.moveaxis(normals, axis, -2)
    turn = np.arccos(np.clip(np.einsum("...ij,...ij->...i", n[..., 1:, :], n[..., :-1, :]), -1, 1))
    typical = np.median(turn, axis=-1, keepdims=True)
    return bool(((turn > np.arccos(cos_limit)) & (turn > 5.0 * typical + 1e-12)).any())
