"""The Surface contract every form kind implements.

A surface maps the unit square (u, v) in [0, 1]^2 to points in millimetres.
Orientation convention: u runs along the columns (left to right), v along the
rows (bottom to top). The normal is ``Su x Sv`` normalised; units are offset
along it (or against it when the design says ``flip``).

Subclasses implement :meth:`_evaluate` (vectorised) and may override
:meth:`derivatives` with analytic derivatives; the default uses central
finite differences, which is accurate to about 1e-9 relative.
"""

from __future__ import annotations

import numpy as np

_H = 1e-6


def cross(a, b):
    """np.cross over the last axis, without its axis shuffling (much faster on small arrays);
    each component written in place (a stack of the three copied them again: 3.7x slower
    on 20,000 vectors)."""
    a = np.asarray(a)
    b = np.asarray(b)
    shape = a.shape if a.shape == b.shape else np.broadcast_shapes(a.shape, b.shape)
    out = np.empty(shape, dtype=np.result_type(a, b))
    np.subtract(a[..., 1] * b[..., 2], a[..., 2] * b[..., 1], out=out[..., 0])
    np.subtract(a[..., 2] * b[..., 0], a[..., 0] * b[..., 2], out=out[..., 1])
    np.subtract(a[..., 0] * b[..., 1], a[..., 1] * b[..., 0], out=out[..., 2])
    return out


def row_norms(n: np.ndarray) -> np.ndarray:
    """Lengths of (..., 3) vectors: ``np.linalg.norm(n, axis=-1)`` bit for bit (the same
    squares summed in the same order), without its slow reduction over rows of three."""
    x, y, z = n[..., 0], n[..., 1], n[..., 2]
    return np.sqrt(x * x + y * y + z * z)


def split_rows(x: np.ndarray, sizes) -> list:
    """``x`` cut into consecutive pieces of ``sizes`` rows, as views (``np.split`` at the
    running sums, without its set-up, which costs more than the cut on a unit's arrays)."""
    out, at = [], 0
    for k in sizes:
        out.append(x[at:at + k])
        at += k
    return out


class Surface:
    """Abstract, immutable parametric surface on [0, 1]^2 (millimetres).

    Attributes
    ----------
    closed_u : bool
        True when S(0, v) == S(1, v) for every v: the grid wraps in u.
    may_fold : bool
        False when the normal is known to be continuous (smooth kinds).
    kind : str
        The design's form kind that made it.
    """

    closed_u: bool = False
    kind: str = "surface"
    # False when the surface is known to have continuous normals everywhere (no
    # polyline corners, no knots of full multiplicity): folds need not be looked for
    may_fold: bool = True

    # -- to implement -------------------------------------------------------
    def _evaluate(self, u: np.ndarray, v: np.ndarray) -> np.ndarray:
        """Points for broadcast-compatible float arrays u, v -> (..., 3)."""
        raise NotImplementedError

    # -- public API ---------------------------------------------------------
    def _wrap(self, u):
        u = np.asarray(u, dtype=float)
        return np.mod(u, 1.0) if self.closed_u else u

    def evaluate(self, u, v) -> np.ndarray:
        """S(u, v): (..., 3) float64 points for broadcastable u, v."""
        u = self._wrap(u)
        v = np.asarray(v, dtype=float)
        u, v = np.broadcast_arrays(u, v)
        return self._evaluate(u, v)

    def derivatives(self, u, v):
        """(S, Su, Sv), each (..., 3), for broadcastable u, v."""
        u = np.asarray(u, dtype=float)
        v = np.asarray(v, dtype=float)
        u, v = np.broadcast_arrays(u, v)
        s = self.evaluate(u, v)
        su = (self.evaluate(u + _H, v) - self.evaluate(u - _H, v)) / (2 * _H)
        sv = (self.evaluate(u, v + _H) - self.evaluate(u, v - _H)) / (2 * _H)
        return s, su, sv

    def frame(self, u, v):
        """(S, Su, Sv, N) with N the unit normal Su x Sv / |Su x Sv|."""
        s, su, sv = self.derivatives(u, v)
        n = cross(su, sv)
        length = np.sqrt(np.einsum("...i,...i->...", n, n))[..., None]
        n = n / np.where(length > 0, length, 1.0)
        return s, su, sv, n

    def normal(self, u, v) -> np.ndarray:
        """Unit normal (..., 3)."""
        return self.frame(u, v)[3]

    def creases(self):
        """(u values, v values) of the isocurves along which the surface folds (its normal
        jumps: polyline corners, knots of full multiplicity), inside (0, 1); none here."""
        return np.empty(0), np.empty(0)


class Reoriented(Surface):
    """A surface with its parameters swapped and/or reversed (swap_uv, reverse_u, reverse_v)."""

    def __init__(self, inner: Surface, swap_uv=False, reverse_u=False, reverse_v=False, closed_u=None):
        self.inner = inner
        self.swap_uv = bool(swap_uv)
        self.reverse_u = bool(reverse_u)
        self.reverse_v = bool(reverse_v)
        self.kind = inner.kind
        self.may_fold = inner.may_fold
        self.closed_u = inner.closed_u if closed_u is None else closed_u

    def _map(self, u, v):
        if self.reverse_u:
            u = 1.0 - u
        if self.reverse_v:
            v = 1.0 - v
        if self.swap_uv:
            u, v = v, u
        return u, v

    def creases(self):
        cu, cv = self.inner.creases()
        if self.swap_uv:
            cu, cv = cv, cu
        if self.reverse_u:
            cu = np.sort(1.0 - cu)
        if self.reverse_v:
            cv = np.sort(1.0 - cv)
        return cu, cv

    def _evaluate(self, u, v):
        a, b = self._map(u, v)
        return self.inner.evaluate(a, b)
