"""Standard wall: a vertical rectangle standing on a horizontal base line.

S(u, v) = origin + u * length * dir + v * height * (0, 0, 1), with ``dir`` the
plan direction of the base line (its z component ignored, then normalised).
"""

from __future__ import annotations

import numpy as np

from ..errors import DesignError
from .base import Surface
from .validate import as_point, as_positive, require


class RectangleSurface(Surface):
    kind = "rectangle"
    may_fold = False   # affine / bilinear: smooth

    def __init__(self, length: float, height: float, origin=(0.0, 0.0, 0.0), direction=(1.0, 0.0, 0.0)):
        self.length = float(length)
        self.height = float(height)
        self.origin = np.asarray(origin, dtype=float)
        d = np.array(direction, dtype=float)
        d[2] = 0.0
        self.direction = d / np.linalg.norm(d)
        self._su = self.length * self.direction
        self._sv = np.array([0.0, 0.0, self.height])
        # the unit normal, the same at every point: the generic frame's at one point
        self._n = Surface.frame(self, np.zeros(1), np.zeros(1))[3][0]

    @classmethod
    def from_params(cls, params: dict) -> "RectangleSurface":
        length = as_positive(require(params, "length"), "form.length")
        height = as_positive(require(params, "height"), "form.height")
        origin = as_point(params.get("origin", (0.0, 0.0, 0.0)), "form.origin")
        direction = as_point(params.get("direction", (1.0, 0.0, 0.0)), "form.direction")
        plan = float(np.hypot(direction[0], direction[1]))
        if plan <= 1e-9 * max(float(np.linalg.norm(direction)), 1e-300):
            raise DesignError("form.direction", "must be a horizontal plan direction [dx, dy, 0] with "
                                                f"dx, dy not both zero, got {tuple(direction.tolist())}")
        return cls(length, height, origin, direction)

    def _evaluate(self, u, v):
        return self.origin + u[..., None] * self._su + v[..., None] * self._sv

    def derivatives(self, u, v):
        # (the sum in _evaluate broadcasts u against v itself)
        s = self._evaluate(self._wrap(u), np.asarray(v, dtype=float))
        return s, self._constant(self._su, s.shape), self._constant(self._sv, s.shape)

    def frame(self, u, v):
        """:meth:`Surface.frame` with the constant derivatives and normal filled in, not
        computed at every point (the same values: the wall's joints and cells ask for a few
        dozen points at a time, where numpy's per-call set-up is the cost)."""
        s, su, sv = self.derivatives(u, v)
        return s, su, sv, self._constant(self._n, s.shape)

    @staticmethod
    def _constant(x, shape):
        out = np.empty(shape)
        out[...] = x
        return out
