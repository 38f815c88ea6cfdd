"""Interpolating curves re-parameterised by arc length (used by quad edges and two-curves).

A curve through points P_0..P_{n-1} is interpolated with a chord-length
parameterised spline of degree ``min(degree, n - 1)`` (scipy
``make_interp_spline``; periodic when the first and last point coincide and
degree >= 2). It is then re-parameterised by arc length u in [0, 1]: a dense
table of cumulative length (Gauss-Legendre per sub-interval) inverted with a
C1 monotone interpolant (scipy ``PchipInterpolator``; a periodic cubic spline
for closed curves) so that equal steps in u are equal lengths along the curve.
Degree 1 (polylines) is already arc-length parameterised by its chord lengths.
"""

from __future__ import annotations

import numpy as np
from scipy.interpolate import CubicSpline, PchipInterpolator, make_interp_spline

from ..errors import DesignError

_GL_X, _GL_W = np.polynomial.legendre.leggauss(8)
_TABLE = 4096          # approximate number of inverse-table intervals


class ArcLengthCurve:
    """C(u), u in [0, 1], by arc length. ``points`` (n, 3) already validated as finite 3D."""

    def __init__(self, points: np.ndarray, degree: int, key: str):
        pts = np.asarray(points, dtype=float)
        n = len(pts)
        if n < 2:
            raise DesignError(key, f"a curve needs at least 2 points, got {n}")
        chords = np.linalg.norm(np.diff(pts, axis=0), axis=1)
        total = float(chords.sum())
        if not total > 0:
            raise DesignError(key, "all points of the curve coincide; a curve needs distinct points")
        small = np.flatnonzero(chords <= 1e-9 * total)
        if small.size:
            i = int(small[0])
            raise DesignError(key, f"points {i} and {i + 1} coincide; consecutive points must be distinct")
        self.degree = k = int(min(degree, n - 1))
        t = np.concatenate([[0.0], np.cumsum(chords)]) / total
        t[-1] = 1.0
        closed = n >= 4 and k >= 2 and np.linalg.norm(pts[0] - pts[-1]) <= 1e-9 * total
        self.periodic = False
        if closed:
            pts = pts.copy()
            pts[-1] = pts[0]
            try:
                self._spline = make_interp_spline(t, pts, k=k, bc_type="periodic")
                self.periodic = True
            except ValueError:
                self._spline = make_interp_spline(t, pts, k=k)
        else:
            self._spline = make_interp_spline(t, pts, k=k)
        self._dspline = self._spline.derivative()
        self.points = pts
        # parameters of the corners of a polyline (inside (0, 1)); none for smooth curves
        self.breaks = np.empty(0)
        if k == 1 and n > 2:       # corners that turn (a point on a straight stretch is none)
            e = np.diff(pts, axis=0)
            e /= np.linalg.norm(e, axis=1, keepdims=True)
            turn = np.linalg.norm(np.cross(e[:-1], e[1:]), axis=1) + np.maximum(-np.einsum("ij,ij->i", e[:-1], e[1:]), 0)
            self.breaks = t[1:-1][turn > 1e-9].copy()
        if k == 1:
            self._inv = None
            self.length = total
            return
        # dense cumulative-length table, refined within every data interval
        m = max(8, int(np.ceil(_TABLE / (n - 1))))
        nodes = np.concatenate(
            [np.linspace(t[i], t[i + 1], m, endpoint=False) for i in range(n - 1)] + [[1.0]]
        )
        a, b = nodes[:-1], nodes[1:]
        half = 0.5 * (b - a)
        x = (0.5 * (a + b))[:, None] + half[:, None] * _GL_X[None, :]
        speed = np.linalg.norm(self._dspline(x), axis=-1)
        seg = half * (speed @ _GL_W)
        cum = np.concatenate([[0.0], np.cumsum(seg)])
        self.length = float(cum[-1])
        if not self.length > 0 or np.any(seg <= 0):
            raise DesignError(key, "the interpolated curve has a cusp (zero speed); "
                                   "give points that describe a smooth curve")
        s = cum / cum[-1]
        s[-1] = 1.0
        if self.periodic:
            g = CubicSpline(s, nodes - s, bc_type="periodic")
            self._inv = lambda uq: uq + g(uq)
            self._dinv = lambda uq: 1.0 + g(uq, 1)
        else:
            p = PchipInterpolator(s, nodes)
            dp = p.derivative()
            self._inv = p
            self._dinv = dp
        # One spline in the arc-length parameter itself, fitted through a dense
        # sampling of C(t(u)): a single evaluation per call instead of the inverse
        # map plus the curve (per-call overhead dominates the small arrays a unit
        # needs). The fit deviates from the composed map by far less than 1e-6 of
        # the curve's size.
        dense = int(min(65537, max(4097, 256 * (n - 1) + 1)))
        ud = np.linspace(0.0, 1.0, dense)
        cd = self._spline(self._inv(ud))
        if self.periodic:
            cd[-1] = cd[0]
        self._fast = make_interp_spline(ud, cd, k=3, bc_type="periodic" if self.periodic else None)
        self._dfast = self._fast.derivative()

    def _param(self, u):
        u = np.asarray(u, dtype=float)
        if self.periodic:
            u = np.mod(u, 1.0)
        return u

    def __call__(self, u) -> np.ndarray:
        """Points (..., 3)."""
        u = self._param(u)
        if self._inv is None:
            return self._spline(u)
        return self._fast(u)

    def derivative(self, u) -> np.ndarray:
        """dC/du (..., 3); |dC/du| is the curve length (up to the table accuracy)."""
        u = self._param(u)
        if self._inv is None:
            return self._dspline(u)
        return self._dfast(u)
