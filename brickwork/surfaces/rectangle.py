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
        u = self._wrap(u)
        v = np.asarray(v, dtype=float)
        u, v = np.broadcast_arrays(u, v)
        s = self._evaluate(u, v)
        return s, np.broadcast_to(self._su, s.shape).copy(), np.broadcast_to(self._sv, s.shape).copy()
