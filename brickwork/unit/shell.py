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


class Shell:
    """The solid coordinate map of a design surface offset to a thickness."""

    def __init__(self, surface, sign: float, thickness: float):
        self.surface = surface
        self.sign = float(sign)
        self.thickness = float(thickness)

    def points(self, u, v, t) -> np.ndarray:
        """X(u, v, t) for broadcastable arrays -> (..., 3)."""
        u, v, t = np.broadcast_arrays(np.asarray(u, float), np.asarray(v, float), np.asarray(t, float))
        s, _, _, n = self.surface.frame(u, v)
        return s + (self.sign * t)[..., None] * n

    def gradient_norms(self, u, v, t):
        """(|grad u|, |grad v|) at X(u, v, t): parameter change per millimetre across u / v faces."""
        u, v, t = np.broadcast_arrays(np.asarray(u, float), np.asarray(v, float), np.asarray(t, float))
        # one surface evaluation for the point and its four neighbours (per-call
        # overhead dominates for the small arrays a unit needs)
        uu = np.stack([u, u + _H, u - _H, u, u])
        vv = np.stack([v, v, v, v + _H, v - _H])
        _, dsu, dsv, n = self.surface.frame(uu, vv)
        su, sv = dsu[0], dsv[0]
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


def kinked(normals: np.ndarray, axis: int, cos_limit: float) -> bool:
    """True where one step between unit normals along ``axis`` turns past the limit and far
    more than its neighbours do: a fold (a polyline corner), not the steady turning of a
    smooth curve."""
    n = np.moveaxis(normals, axis, -2)
    turn = np.arccos(np.clip(np.einsum("...ij,...ij->...i", n[..., 1:, :], n[..., :-1, :]), -1, 1))
    typical = np.median(turn, axis=-1, keepdims=True)
    return bool(((turn > np.arccos(cos_limit)) & (turn > 5.0 * typical + 1e-12)).any())
