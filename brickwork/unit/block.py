"""Closed triangle meshes of structured blocks.

A *block* is a lattice of points ``X[a, b, c]`` (shape (A, B, C, 3), each of
A, B, C >= 2) - the image of a box in some curvilinear coordinates. Its
boundary is six structured faces; every quad (k, l) of a face is split along
the diagonal from (k, l) to (k + 1, l + 1) of that face's own two axes, in
increasing order of the axes. Two blocks that meet on a face with the same
points and the same axis order therefore share exactly the same triangles,
which is what keeps neighbouring units free of gaps and overlaps.
"""

from __future__ import annotations

from functools import lru_cache

import numpy as np

from ..surfaces.base import cross

# face tags, in the order faces are emitted
A_MIN, A_MAX, B_MIN, B_MAX, C_MIN, C_MAX = range(6)


def _grid_tris(idx: np.ndarray, flip: bool) -> np.ndarray:
    """Triangles of a structured face given its (K, L) vertex indices."""
    p00 = idx[:-1, :-1].ravel()
    p10 = idx[1:, :-1].ravel()
    p11 = idx[1:, 1:].ravel()
    p01 = idx[:-1, 1:].ravel()
    if not flip:
        t = np.stack([np.stack([p00, p10, p11], 1), np.stack([p00, p11, p01], 1)], 1)
    else:
        t = np.stack([np.stack([p00, p11, p10], 1), np.stack([p00, p01, p11], 1)], 1)
    return t.reshape(-1, 3)


def _triple(a: np.ndarray, b: np.ndarray, c: np.ndarray) -> np.ndarray:
    """``a . (b x c)`` of (m, 3) rows: ``np.einsum("ij,ij->i", a, cross(b, c))`` bit for bit
    (up to the sign of a zero: that einsum adds the three products as (x + z) + y), in plain
    arithmetic on the components, which skips their set-up on the small arrays of a unit."""
    a0, a1, a2 = a[:, 0], a[:, 1], a[:, 2]
    b0, b1, b2 = b[:, 0], b[:, 1], b[:, 2]
    c0, c1, c2 = c[:, 0], c[:, 1], c[:, 2]
    return (a0 * (b1 * c2 - b2 * c1) + a2 * (b0 * c1 - b1 * c0)) + a1 * (b2 * c0 - b0 * c2)


def signed_volume(vertices: np.ndarray, faces: np.ndarray) -> float:
    """Volume enclosed by a closed, consistently oriented mesh (positive if outward)."""
    t = vertices.take(faces, axis=0)        # (m, 3, 3) corners in one gather
    # (+ 0.0: a volume of exact zeros is 0.0, never -0.0)
    return float(_triple(t[:, 0], t[:, 1], t[:, 2]).sum() / 6.0) + 0.0


@lru_cache(maxsize=512)
def _topology(A: int, B: int, C: int):
    """Triangles, face tags and used lattice points of an A x B x C block (shape only: cached)."""
    index = np.arange(A * B * C).reshape(A, B, C)
    # Orientation: for a right-handed lattice (det[Xa, Xb, Xc] > 0) the face
    # a = max, spanned by (b, c), has outward normal Xb x Xc: not flipped.
    faces, tags = [], []
    spec = [
        (A_MIN, index[0, :, :], True), (A_MAX, index[-1, :, :], False),
        (B_MIN, index[:, 0, :], False), (B_MAX, index[:, -1, :], True),
        (C_MIN, index[:, :, 0], True), (C_MAX, index[:, :, -1], False),
    ]
    for tag, idx, flip in spec:
        t = _grid_tris(idx, flip)
        faces.append(t)
        tags.append(np.full(len(t), tag, dtype=np.int8))
    f = np.concatenate(faces)
    tg = np.concatenate(tags)
    used = None
    if min(A, B, C) > 2:  # otherwise every lattice point lies on a face
        used = np.unique(f)
        remap = np.full(A * B * C, -1, dtype=np.int64)
        remap[used] = np.arange(len(used))
        f = remap[f]
    for a in (f, tg) + (() if used is None else (used,)):
        a.flags.writeable = False
    return f, tg, used


@lru_cache(maxsize=512)
def _quads(A: int, B: int, C: int):
    """Every quad of the block's faces: (m/2, 4) corners, in the cyclic order of the
    triangles of :func:`_topology`, whose diagonal is corner 0 - corner 2, and its two
    splittings, (m/2, 2, 3) triangles each: along that diagonal and along 1 - 3."""
    f = _topology(A, B, C)[0]
    t1, t2 = f[0::2], f[1::2]
    k = np.arange(len(t1))[:, None]
    # rotate each triangle so that the corner it does not share with its partner comes first
    r1 = t1[k, (np.argmin((t1[:, :, None] == t2[:, None, :]).any(2), axis=1)[:, None] + [0, 1, 2]) % 3]
    r2 = t2[k, (np.argmin((t2[:, :, None] == t1[:, None, :]).any(2), axis=1)[:, None] + [0, 1, 2]) % 3]
    # r1 = (o1, sa, sb), r2 = (o2, sb, sa): the quad is sa o2 sb o1
    q = np.stack([r1[:, 1], r2[:, 0], r1[:, 2], r1[:, 0]], axis=1)
    split02 = np.stack([q[:, [0, 1, 2]], q[:, [0, 2, 3]]], axis=1)
    split13 = np.stack([q[:, [1, 2, 3]], q[:, [1, 3, 0]]], axis=1)
    for a in (q, split02, split13):
        a.flags.writeable = False
    return q, split02, split13


def _fold(v: np.ndarray, quads, sign: float, outward: bool) -> np.ndarray:
    """Triangles splitting every quad of ``quads`` (:func:`_quads`: corners in cyclic
    order, outward when ``sign`` > 0) along the diagonal that folds it out of (or into)
    the block.

    A quad whose fourth corner lies above the plane of its first three folds
    inward along the diagonal 0-2, so the other diagonal (1-3) folds it
    outward. Planar quads keep the diagonal 0-2.
    """
    q, split02, split13 = quads
    c = v.take(q, axis=0)                   # (k, 4, 3) corners in one gather
    q0 = c[:, 0]
    h = _triple(c[:, 3] - q0, c[:, 1] - q0, c[:, 2] - q0)
    swap = (h > 0) if outward == (sign > 0) else (h < 0)
    return np.where(swap[:, None, None], split13, split02).reshape(-1, 3)


def block_mesh(x: np.ndarray, fold: str | None = None):
    """Boundary mesh of a structured block.

    Parameters
    ----------
    x : (A, B, C, 3) float
        Lattice points.
    fold : None, "out" or "in"
        None: the fixed diagonals above (shared faces match between blocks).
        "out" / "in": every quad split along the diagonal that folds it out
        of / into the block, so the faceted block contains / lies inside the
        bilinear patches through its points (for clearances on twisted faces).

    Returns
    -------
    vertices : (n, 3) float64
        Only the boundary points, in a deterministic order.
    faces : (m, 3) int64
        Outward-oriented triangles.
    tags : (m,) int8
        Which face of the block each triangle belongs to (A_MIN ... C_MAX).
    """
    A, B, C, _ = x.shape
    f, tg, used = _topology(A, B, C)
    flat = x.reshape(-1, 3)
    v = np.ascontiguousarray(flat if used is None else flat.take(used, axis=0), dtype=np.float64)
    inside_out = signed_volume(v, f) < 0
    if fold is not None:
        f = _fold(v, _quads(A, B, C), -1.0 if inside_out else 1.0, fold == "out")
    if inside_out:
        f = f[:, ::-1]
    return v, np.ascontiguousarray(f), tg
