"""Non-standard wall: a bilinear patch on four corners, or a Coons patch on four edges.

``corners`` = [bottom-left, bottom-right, top-right, top-left]:
    S = (1-u)(1-v) P0 + u(1-v) P1 + u v P2 + (1-u) v P3.
``edges`` = [bottom (left to right), right (bottom to top), top (right to left),
left (top to bottom)], a closed loop of point lists; each edge is interpolated
(degree 3, or 1 with ``degree = 1`` or two points) and re-parameterised by arc
length, then the bilinearly blended Coons patch S = Lc + Ld - B fills the loop.
"""

from __future__ import annotations

import numpy as np

from ..errors import DesignError
from .base import Surface
from .curves import ArcLengthCurve
from .validate import as_degree, as_points, bbox_diagonal


def _prep(u, v, wrap):
    u = wrap(u)
    v = np.asarray(v, dtype=float)
    u, v = np.broadcast_arrays(u, v)
    return u[..., None], v[..., None]


class BilinearSurface(Surface):
    kind = "quad"
    may_fold = False   # affine / bilinear: smooth

    def __init__(self, corners):
        self.corners = np.asarray(corners, dtype=float).reshape(4, 3)

    def _evaluate(self, u, v):
        p0, p1, p2, p3 = self.corners
        u = u[..., None]
        v = v[..., None]
        return (1 - u) * (1 - v) * p0 + u * (1 - v) * p1 + u * v * p2 + (1 - u) * v * p3

    def derivatives(self, u, v):
        uu, vv = _prep(u, v, self._wrap)
        p0, p1, p2, p3 = self.corners
        s = (1 - uu) * (1 - vv) * p0 + uu * (1 - vv) * p1 + uu * vv * p2 + (1 - uu) * vv * p3
        su = (1 - vv) * (p1 - p0) + vv * (p2 - p3)
        sv = (1 - uu) * (p3 - p0) + uu * (p2 - p1)
        return s, su, sv


class CoonsSurface(Surface):
    kind = "quad"

    def __init__(self, bottom: ArcLengthCurve, right: ArcLengthCurve, top: ArcLengthCurve,
                 left: ArcLengthCurve):
        # edge curves as given: top runs right to left, left runs top to bottom
        self.bottom, self.right, self.top, self.left = bottom, right, top, left
        self.p00 = bottom(0.0)
        self.p10 = bottom(1.0)
        self.p11 = top(0.0)
        self.p01 = top(1.0)

    def _evaluate(self, u, v):
        uu = u[..., None]
        vv = v[..., None]
        c0 = self.bottom(u)
        c1 = self.top(1.0 - u)
        d0 = self.left(1.0 - v)
        d1 = self.right(v)
        lc = (1 - vv) * c0 + vv * c1
        ld = (1 - uu) * d0 + uu * d1
        b = (self.p00 * (1 - uu) * (1 - vv) + self.p10 * uu * (1 - vv)
             + self.p01 * (1 - uu) * vv + self.p11 * uu * vv)
        return lc + ld - b

    def derivatives(self, u, v):
        u = self._wrap(u)
        v = np.asarray(v, dtype=float)
        u, v = np.broadcast_arrays(u, v)
        s = self._evaluate(u, v)
        uu = u[..., None]
        vv = v[..., None]
        c0, c1 = self.bottom(u), self.top(1.0 - u)
        d0, d1 = self.left(1.0 - v), self.right(v)
        dc0 = self.bottom.derivative(u)
        dc1 = -self.top.derivative(1.0 - u)
        dd0 = -self.left.derivative(1.0 - v)
        dd1 = self.right.derivative(v)
        su = ((1 - vv) * dc0 + vv * dc1 - d0 + d1
              - ((self.p10 - self.p00) * (1 - vv) + (self.p11 - self.p01) * vv))
        sv = (c1 - c0 + (1 - uu) * dd0 + uu * dd1
              - ((self.p01 - self.p00) * (1 - uu) + (self.p11 - self.p10) * uu))
        return s, su, sv


_EDGE_NAMES = ("bottom", "right", "top", "left")


def from_params(params: dict):
    """(surface, key, message kind) for a quad form."""
    has_c = params.get("corners") is not None
    has_e = params.get("edges") is not None
    if has_c and has_e:
        raise DesignError("form.corners", "give either corners or edges for a quad, not both")
    if has_c:
        pts = as_points(params["corners"], "form.corners", min_points=1)
        if len(pts) != 4:
            raise DesignError("form.corners", "expected exactly 4 points (bottom-left, bottom-right, "
                                              f"top-right, top-left), got {len(pts)}")
        return BilinearSurface(pts), "form.corners", "quad-corners"
    if not has_e:
        raise DesignError("form.corners", "a quad needs corners (4 points) or edges (4 point lists)")
    raw = params["edges"]
    try:
        edges = list(raw)
    except TypeError:
        raise DesignError("form.edges", "expected 4 point lists: bottom, right, top, left") from None
    if len(edges) != 4:
        raise DesignError("form.edges", "expected 4 point lists in order bottom (left to right), "
                                        "right (bottom to top), top (right to left), left (top to bottom), "
                                        f"got {len(edges)}")
    degree = as_degree(params.get("degree", 3), "form.degree")
    arrs = [as_points(e, "form.edges", min_points=2) for e in edges]
    size = bbox_diagonal(np.concatenate(arrs))
    tol = 1e-6 * size
    for i in range(4):
        end, start = arrs[i][-1], arrs[(i + 1) % 4][0]
        if not size > 0 or np.linalg.norm(end - start) > tol:
            raise DesignError("form.edges", f"the {_EDGE_NAMES[i]} edge must end where the "
                                            f"{_EDGE_NAMES[(i + 1) % 4]} edge starts (closed loop bottom, "
                                            f"right, top, left); they are "
                                            f"{float(np.linalg.norm(end - start)):.6g} mm apart")
    curves = []
    for i, a in enumerate(arrs):
        curves.append(ArcLengthCurve(a, degree if len(a) > 2 else 1, "form.edges"))
    return CoonsSurface(*curves), "form.edges", "quad-edges"
