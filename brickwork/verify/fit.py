"""Fit per joint: the measured clearance on each side of every tab, from the written files.

A tab has five sides that face its notch (joint coordinates of
``brickwork.unit.connectors``: ``a`` along the edge, ``b`` across the
interface into the receiving unit, ``t`` through the thickness):

``a-`` / ``a+``  the two ends along the edge (towards the start / end of the edge's parameter),
``b+``           the tab's end (its tip, deepest in the receiver),
``t-`` / ``t+``  the two thickness faces (towards the design surface / towards its offset).

Method. The tab part is the owner unit A intersected with the receiver B's
nominal cell (as in :func:`brickwork.verify.joints.check_tab_clearance`). Each of
its triangles is assigned to a side by its normal n in the local frame of the
nominal interface lattice (interpolated along the interface at the point nearest
to the triangle, so it follows curved edges): ``e_t`` through the thickness,
``e_a`` along the edge, ``b`` across the edge in the surface (perpendicular to
``e_a``) and ``e_b`` along the lattice's isocurve across the edge (the tab's
root-to-end direction, which is not perpendicular to the edge on a skewed grid):

- a t side when n is closer to +-e_t than to the surface (|n . e_t| >= 1/sqrt 2);
- otherwise an end a- / a+ when |n . e_a| > min(|n . b|, |n . e_b|), by the sign of
  n . e_a; else b+ (the tip) or the cut (n . b < 0, facing back across the
  interface, no side).

The tip contains the edge direction (n . e_a = 0). An end contains the thickness
and either the isocurve across the edge (a tab that slides in along the edge:
n . e_b = 0) or the insertion path (a planar joint, whose path makes at most
45.6 degrees with the normal to the edge: |n . e_a| >= 0.714 > |n . b|), so the
rule holds for every skew of the grid and every insertion angle. (Comparing with
b alone read the ends of a tab on a cell skewed 41 degrees as its tip.) For a side with outward
normal n, the clearance is the least distance between the side's triangles and
the triangles of B facing it (outward normal of B within 60 degrees of -n) that
lie within 3 x the expected clearance of the tab: exact point-to-triangle
distances, in float64, from every vertex of the side to those triangles of B and
from every vertex of those triangles to the side's triangles, and exact
segment-to-segment distances between their edges. Two triangles that do not
intersect are closest at a vertex of one against the other or between two
edges, so this is the exact least distance between the side and the walls
facing it (the same figure as manifold3d's ``min_gap`` over all sides). The
files are float32, so figures are good to about 1e-7 of the model's size. A pair
whose boxes lie farther apart than a bound on the least distance (or than the search
reach) cannot give it and is not evaluated; all tabs' pairs are evaluated together.

A side that the insertion path opens (the notch is the grown tab swept along the
direction w in which the tab travels relative to the receiver; a side whose
outward normal has w . n > ENTRY_COS) is an *entry* side: it may be looser than
the tolerance (a slanted or open channel) but never tighter. Every other side
must lie within 0.97 - 1.03 x the expected clearance (tolerance + joint gap).
"""

from __future__ import annotations

import numpy as np

SIDES = ("a-", "a+", "b+", "t-", "t+")
FACING_COS = 0.5          # receiver triangles within 60 degrees of facing a side
ENTRY_COS = 1e-3          # w . n above this: the insertion path opens that side
SEARCH_FACTOR = 3.0       # x the expected clearance
LOW, HIGH = 0.97, 1.03
_CHUNK = 2_000_000        # point-triangle pairs evaluated at once
_FLAT = 200_000           # pairs of a flat evaluation (:func:`_block_minima`) at once


def _unit(v: np.ndarray) -> np.ndarray:
    n = np.linalg.norm(v, axis=-1, keepdims=True)
    return v / np.where(n > 0, n, 1.0)


def closest_points(p: np.ndarray, a: np.ndarray, b: np.ndarray, c: np.ndarray) -> np.ndarray:
    """Closest points on triangles (a, b, c) to points p, all broadcastable (..., 3).

    Ericson, *Real-Time Collision Detection*, 5.1.5, vectorised: the Voronoi region
    of p decides between a vertex, an edge and the interior.
    """
    ab, ac = b - a, c - a
    ap, bp, cp = p - a, p - b, p - c
    d1, d2 = np.einsum("...i,...i->...", ab, ap), np.einsum("...i,...i->...", ac, ap)
    d3, d4 = np.einsum("...i,...i->...", ab, bp), np.einsum("...i,...i->...", ac, bp)
    d5, d6 = np.einsum("...i,...i->...", ab, cp), np.einsum("...i,...i->...", ac, cp)
    va, vb, vc = d3 * d6 - d5 * d4, d5 * d2 - d1 * d6, d1 * d4 - d3 * d2

    def div(x, y):
        return x / np.where(y != 0, y, 1.0)

    denom = va + vb + vc
    v_in, w_in = div(vb, denom), div(vc, denom)                 # interior
    v_ab = div(d1, d1 - d3)                                      # edge ab
    w_ac = div(d2, d2 - d6)                                      # edge ac
    w_bc = div(d4 - d3, (d4 - d3) + (d5 - d6))                   # edge bc
    zero, one = np.zeros_like(d1), np.ones_like(d1)
    conds = [
        (d1 <= 0) & (d2 <= 0),                                   # vertex a
        (d3 >= 0) & (d4 <= d3),                                  # vertex b
        (vc <= 0) & (d1 >= 0) & (d3 <= 0),                       # edge ab
        (d6 >= 0) & (d5 <= d6),                                  # vertex c
        (vb <= 0) & (d2 >= 0) & (d6 <= 0),                       # edge ac
        (va <= 0) & ((d4 - d3) >= 0) & ((d5 - d6) >= 0),         # edge bc
    ]
    # barycentric weights of b and c in each region (a gets the rest)
    wb = np.select(conds, [zero, one, v_ab, zero, zero, 1.0 - w_bc], v_in)
    wc = np.select(conds, [zero, zero, zero, one, w_ac, w_bc], w_in)
    return a + wb[..., None] * ab + wc[..., None] * ac


def min_distance(points: np.ndarray, tris: np.ndarray) -> float:
    """Least distance from any of ``points`` (n, 3) to any triangle of ``tris`` (m, 3, 3);
    inf when either is empty."""
    if len(points) == 0 or len(tris) == 0:
        return float("inf")
    best = float("inf")
    step = max(1, _CHUNK // len(tris))
    a, b, c = tris[None, :, 0], tris[None, :, 1], tris[None, :, 2]
    for i in range(0, len(points), step):
        p = points[i:i + step, None, :]
        q = closest_points(p, a, b, c)
        best = min(best, float(np.sqrt(np.einsum("...i,...i->...", q - p, q - p).min())))
    return best


def segment_distances(p1, q1, p2, q2) -> np.ndarray:
    """Least distances between segments p1-q1 and p2-q2 (broadcastable (..., 3)).

    Ericson, *Real-Time Collision Detection*, 5.1.9, vectorised (degenerate
    segments are points)."""
    d1, d2, r = q1 - p1, q2 - p2, p1 - p2
    a = np.einsum("...i,...i->...", d1, d1)
    e = np.einsum("...i,...i->...", d2, d2)
    f = np.einsum("...i,...i->...", d2, r)
    c = np.einsum("...i,...i->...", d1, r)
    b = np.einsum("...i,...i->...", d1, d2)
    a, e, f, c, b = np.broadcast_arrays(a, e, f, c, b)
    safe_a = np.where(a > 0, a, 1.0)
    safe_e = np.where(e > 0, e, 1.0)
    den = a * e - b * b
    s = np.where(den > 0, np.clip((b * f - c * e) / np.where(den > 0, den, 1.0), 0.0, 1.0), 0.0)
    tnom = b * s + f
    s = np.where(tnom < 0, np.clip(-c / safe_a, 0.0, 1.0), np.where(tnom > e, np.clip((b - c) / safe_a, 0.0, 1.0), s))
    t = np.clip(tnom / safe_e, 0.0, 1.0)
    # degenerate segments (points): e = 0 -> t = 0, s from the point; a = 0 -> s = 0
    s = np.where(e > 0, s, np.clip(-c / safe_a, 0.0, 1.0))
    t = np.where(e > 0, t, 0.0)
    s = np.where(a > 0, s, 0.0)
    t = np.where(a > 0, t, np.where(e > 0, np.clip(f / safe_e, 0.0, 1.0), 0.0))
    gap = (p1 + d1 * s[..., None]) - (p2 + d2 * t[..., None])
    return np.sqrt(np.einsum("...i,...i->...", gap, gap))


def min_edge_distance(e1: np.ndarray, e2: np.ndarray) -> float:
    """Least distance between any edge of ``e1`` (n, 2, 3) and any of ``e2`` (m, 2, 3); inf if empty."""
    if len(e1) == 0 or len(e2) == 0:
        return float("inf")
    best = float("inf")
    step = max(1, _CHUNK // len(e2))
    for i in range(0, len(e1), step):
        d = segment_distances(e1[i:i + step, None, 0], e1[i:i + step, None, 1], e2[None, :, 0], e2[None, :, 1])
        best = min(best, float(d.min()))
    return best


def interface_frames(lattice: np.ndarray, side: str):
    """Local joint frames along the interface of a receiving cell.

    ``lattice`` is the receiver's (m+1, n+1, 2, 3) cell lattice (u, v, t); the
    interface is its u = 0 column for a "right" joint and its v = 0 row for a
    "top" joint. Returns ``(points, a, b, t, across)``, each (k, 3): mid-thickness
    points along the interface and unit axes along the edge (a), into the
    receiver perpendicular to the edge (b = t x a), towards the offset face (t),
    and into the receiver along the lattice's isocurve across the edge (across;
    equal to b on an orthogonal grid, tilted towards a or -a on a skewed one).
    """
    if side == "right":
        rows = [lattice[i] for i in range(min(3, lattice.shape[0]))]
    else:
        rows = [lattice[:, i] for i in range(min(3, lattice.shape[1]))]
    face, inner = rows[0], rows[1]
    mid = 0.5 * (face[:, 0] + face[:, 1])
    t = _unit(face[:, 1] - face[:, 0])
    a = np.gradient(mid, axis=0)
    a = _unit(a - np.einsum("ij,ij->i", a, t)[:, None] * t)
    b = np.cross(t, a)
    mids = [0.5 * (r[:, 0] + r[:, 1]) for r in rows]
    into = mids[1] - mids[0]
    b *= np.where(np.einsum("ij,ij->i", b, into) < 0, -1.0, 1.0)[:, None]
    # the isocurve's tangent at the interface: one-sided second-order difference when the
    # lattice has a third line (uneven steps allowed), else the chord to the next line
    if len(mids) == 3:
        h1 = np.linalg.norm(mids[1] - mids[0], axis=1, keepdims=True)
        h2 = np.linalg.norm(mids[2] - mids[1], axis=1, keepdims=True)
        with np.errstate(invalid="ignore", divide="ignore"):
            tangent = ((mids[1] - mids[0]) * (h1 + h2) / h1 - (mids[2] - mids[0]) * h1 / (h1 + h2)) / h2
        tangent = np.where(np.isfinite(tangent), tangent, into)
    else:
        tangent = into
    across = _unit(tangent - np.einsum("ij,ij->i", tangent, t)[:, None] * t)
    return mid, a, b, t, across


def _frames_at(points: np.ndarray, frames):
    """The frame axes (a, b, t, across), each (n, 3), at the interface point nearest to each of
    ``points`` (n, 3): the nearest point on the interface polyline, axes interpolated linearly
    along its segment and normalised."""
    pts, axes = frames[0], frames[1:]
    if len(pts) == 1:
        return tuple(np.broadcast_to(x[0], points.shape) for x in axes)
    p0, d = pts[:-1], np.diff(pts, axis=0)                                   # (k-1, 3)
    dd = np.einsum("ij,ij->i", d, d)
    s = np.einsum("nkj,kj->nk", points[:, None, :] - p0[None], d) / np.where(dd > 0, dd, 1.0)
    s = np.clip(s, 0.0, 1.0)                                                 # (n, k-1)
    foot = p0[None] + s[..., None] * d[None]
    seg = np.argmin(((points[:, None, :] - foot) ** 2).sum(-1), axis=1)
    w = s[np.arange(len(points)), seg][:, None]
    return tuple(_unit((1.0 - w) * x[seg] + w * x[seg + 1]) for x in axes)


def classify_sides(normals: np.ndarray, a, b, t, across) -> np.ndarray:
    """Side index (into SIDES) of each unit normal (n, 3) given the frame axes at it (each (n, 3)),
    -1 for the cut (facing back across the interface); see the module docstring."""
    ct = np.einsum("ij,ij->i", normals, t)
    ca = np.einsum("ij,ij->i", normals, a)
    cb = np.einsum("ij,ij->i", normals, b)
    cx = np.einsum("ij,ij->i", normals, across)
    thick = np.abs(ct) >= np.sqrt(0.5)
    end = ~thick & (np.abs(ca) > np.minimum(np.abs(cb), np.abs(cx)))
    return np.where(thick, np.where(ct > 0, 4, 3),
                    np.where(end, np.where(ca > 0, 1, 0), np.where(cb > 0, 2, -1)))


def side_clearances(tab_V, tab_F, rec_V, rec_F, frames, sweep, search):
    """Clearance (mm) on each side of one tab, and which sides the insertion path opens.

    Parameters
    ----------
    tab_V, tab_F : (n, 3) float, (m, 3) int
        The tab part (owner unit within the receiver's cell), mm.
    rec_V, rec_F : the receiving unit's mesh, mm.
    frames : (points, a, b, t, across) from :func:`interface_frames`.
    sweep : (3,) unit vector w, the direction the tab travels relative to the receiver, or None.
    search : float, mm; farther walls are not looked for (the side reads as open).

    Returns ``{side: (clearance mm or None when no wall within search, entry bool)}`` for
    the sides that have triangles.

    Per side, only the pairs that can give its figure are measured (:func:`_side_pairs`);
    :func:`check_fit` measures the pairs of all its tabs in one flat evaluation.
    """
    sides = _side_pairs(tab_V, tab_F, rec_V, rec_F, frames, sweep, search)
    return _side_result(sides, _pair_minima([s[2] for s in sides], search), search)


def _side_pairs(tab_V, tab_F, rec_V, rec_F, frames, sweep, search) -> list:
    """The sides of one tab that have triangles: ``[(side, entry, pairs)]``, ``pairs`` the
    blocks of :func:`_pair_minima` whose least distance is the side's clearance.

    A side's clearance is the least distance over its vertices against the walls' triangles,
    the walls' vertices against its triangles, and its edges against the walls' edges, where
    the walls are the receiver's triangles facing the side. A wall whose box, grown by
    ``search``, misses the side's box lies beyond ``search`` of it (it would read as open
    anyway) and takes no part.
    """
    tab_F = np.asarray(tab_F, dtype=np.int64)
    tri = tab_V[tab_F]
    n = np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0])
    area2 = np.linalg.norm(n, axis=1)
    keep = area2 > 0
    tab_F, tri, n = tab_F[keep], tri[keep], n[keep] / area2[keep, None]
    if len(tri) == 0:
        return []
    label = classify_sides(n, *_frames_at(tri.mean(axis=1), frames))

    rec_F = np.asarray(rec_F, dtype=np.int64)
    rtri = rec_V[rec_F]
    rlo, rhi = _tri_box(rtri)
    near = np.all(rhi >= tab_V.min(0) - search, axis=1) & np.all(rlo <= tab_V.max(0) + search, axis=1)
    rec_F, rtri, rlo, rhi = rec_F[near], rtri[near], rlo[near], rhi[near]
    rn = _unit(np.cross(rtri[:, 1] - rtri[:, 0], rtri[:, 2] - rtri[:, 0]))

    # side membership (5 columns) of the tab's triangles, and the receiver's triangles facing each side
    mine = np.stack([label == s for s in range(len(SIDES))], axis=1)               # (m, 5)
    normals = np.stack([_unit(n[mine[:, s]].sum(0)) if mine[:, s].any() else np.zeros(3)
                        for s in range(len(SIDES))])                                 # (5, 3)
    facing = (rn @ normals.T) < -FACING_COS                                           # (r, 5)
    tlo, thi = _tri_box(tri)
    grow = search * (1.0 + 1e-9)            # a wall pruned here lies beyond search, rounding included
    te, te_of = _edges(tab_F, len(tab_V))
    re, re_of = _edges(rec_F, len(rec_V))
    out = []
    for s in range(len(SIDES)):
        on = mine[:, s]
        if not on.any():
            continue
        lo, hi = tlo[on].min(0) - grow, thi[on].max(0) + grow
        walls = facing[:, s] & np.all(rhi >= lo, axis=1) & np.all(rlo <= hi, axis=1)
        pairs = (("vt", tab_V[_used(tab_F[on], len(tab_V))], rtri[walls]),           # tab vertices, wall triangles
                 ("vt", rec_V[_used(rec_F[walls], len(rec_V))], tri[on]),            # wall vertices, tab triangles
                 ("ee", tab_V[te[_used(te_of[on], len(te))]], rec_V[re[_used(re_of[walls], len(re))]]))   # edges
        entry = bool(sweep is not None and float(np.dot(sweep, normals[s])) > ENTRY_COS)
        out.append((SIDES[s], entry, pairs))
    return out


def _used(idx, n):
    """The distinct values of the indices ``idx`` (< n), sorted (np.unique without its sort)."""
    mask = np.zeros(n, dtype=bool)
    mask[idx.ravel()] = True
    return np.flatnonzero(mask)


def _tri_box(T):
    """Corners (lo, hi), each (m, 3), of the boxes of triangles T (m, 3, 3)."""
    return (np.minimum(np.minimum(T[:, 0], T[:, 1]), T[:, 2]),
            np.maximum(np.maximum(T[:, 0], T[:, 1]), T[:, 2]))


def _side_result(sides, minima, search) -> dict:
    """``{side: (clearance or None, entry)}`` from :func:`_side_pairs` and the least distance of
    each side's pairs."""
    return {name: (d if d <= search else None, entry) for (name, entry, _), d in zip(sides, minima)}


def _edges(F, n_vertices):
    """Edges of F, each once, as sorted vertex pairs (k, 2), and each triangle's three edges (m, 3)
    as indices into them."""
    e = np.sort(np.stack([F[:, [0, 1]], F[:, [1, 2]], F[:, [2, 0]]], axis=1).reshape(-1, 2), axis=1)
    n = np.int64(max(n_vertices, 1))
    key, inv = np.unique(e[:, 0] * n + e[:, 1], return_inverse=True)
    return np.stack([key // n, key % n], axis=1), inv.reshape(-1, 3)


def _point_triangle(points, tris):
    """Distances (n,) from points (n, 3) to triangles (n, 3, 3), pair by pair."""
    q = closest_points(points, tris[:, 0], tris[:, 1], tris[:, 2])
    return np.sqrt(np.einsum("...i,...i->...", q - points, q - points))


def _segment_segment(e1, e2):
    """Distances (n,) between segments e1 (n, 2, 3) and e2 (n, 2, 3), pair by pair."""
    return segment_distances(e1[:, 0], e1[:, 1], e2[:, 0], e2[:, 1])


_PAIR_KINDS = {"vt": _point_triangle, "ee": _segment_segment}


def _pair_minima(groups, search: float = float("inf")) -> list[float]:
    """Per group of blocks ``[(kind, A (k, ...), B (m, ...)), ...]``: the least distance over every
    (row of A, row of B) pair of its blocks ("vt": points A to triangles B, "ee": segments A to
    segments B); inf when it has none, and any value above ``search`` when the least is.

    All groups' pairs are evaluated flat, ``_FLAT`` at a time, in two passes. The first bounds
    each group's least distance from above (a pair's distance is at most that between their
    first vertices); the second measures exactly only the pairs whose boxes come that close
    (or within ``search``): the others are farther than the least, by more than rounding,
    so the least is the one over all pairs.
    """
    kinds = []
    for kind, dist in _PAIR_KINDS.items():
        blocks = [(g, a, b) for g, group in enumerate(groups) for k, a, b in group if k == kind and len(a) and len(b)]
        if not blocks:
            continue
        A = np.concatenate([a for _, a, _ in blocks])
        B = np.concatenate([b for _, _, b in blocks])
        ka = np.array([len(a) for _, a, _ in blocks])
        mb = np.array([len(b) for _, _, b in blocks])
        size = ka * mb
        kinds.append((dist, A, B, np.array([g for g, _, _ in blocks]), np.cumsum(ka) - ka, np.cumsum(mb) - mb,
                      mb, np.cumsum(size) - size, int(size.sum())))

    def chunks(owner, a0, b0, mb, p0, total):
        for c0 in range(0, total, _FLAT):
            pair = np.arange(c0, min(c0 + _FLAT, total))
            blk = np.searchsorted(p0, pair, side="right") - 1
            local = pair - p0[blk]
            yield owner[blk], a0[blk] + local // mb[blk], b0[blk] + local % mb[blk]

    def box(X):
        """Per row: its box's corners and its first point, each as (3, n) coordinates."""
        X = X.reshape(len(X), -1, 3)
        return tuple(np.ascontiguousarray(c.T) for c in (X.min(1), X.max(1), X[:, 0]))

    def lower(into, g, values):
        """``into[g] = min(into[g], values)`` for g non-decreasing (the pairs come group by group)."""
        if len(g):
            run = np.flatnonzero(np.diff(g, prepend=-1))
            into[g[run]] = np.minimum(into[g[run]], np.minimum.reduceat(values, run))

    def norm(d):
        return np.sqrt(d[0] * d[0] + d[1] * d[1] + d[2] * d[2])

    bound = np.full(len(groups), np.inf)
    boxes, index = [], []
    for dist, A, B, *where in kinds:
        (alo, ahi, a_first), (blo, bhi, b_first) = box(A), box(B)
        boxes.append((alo, ahi, blo, bhi))
        kept = [] if where[-1] <= 4 * _FLAT else None      # a few chunks: their pairs serve both passes
        for g, i, j in chunks(*where):
            lower(bound, g, norm(a_first[:, i] - b_first[:, j]))
            if kept is not None:
                kept.append((g, i, j))
        index.append(kept)
    # the margin covers the rounding of the distances (relative, and absolute: 1e-12 of the
    # coordinates, for a bound of about 0)
    scale = max((max(float(np.abs(A).max()), float(np.abs(B).max())) for _, A, B, *_ in kinds), default=0.0)
    reach = np.minimum(bound, search) * (1.0 + 1e-6) + 1e-12 * scale
    out = np.full(len(groups), np.inf)
    for (dist, A, B, *where), (alo, ahi, blo, bhi), kept in zip(kinds, boxes, index):
        for g, i, j in (kept if kept is not None else chunks(*where)):
            gap = np.maximum(np.maximum(blo[:, j] - ahi[:, i], alo[:, i] - bhi[:, j]), 0.0)
            keep = np.flatnonzero(norm(gap) <= reach[g])
            if len(keep):
                lower(out, g[keep], dist(A[i[keep]], B[j[keep]]))
    return out.tolist()


def sweep_direction(a_info: dict, b_info: dict):
    """Direction (unit 3-vector) in which A's tab travels relative to B's notch, from the manifest:
    B's insertion direction when B is placed after A, minus A's when B came first; None when unknown."""
    try:
        oa, ob = float(a_info["order"]), float(b_info["order"])
        if ob > oa:
            d = np.asarray(b_info["insertion_direction"], dtype=np.float64).reshape(3)
        else:
            d = -np.asarray(a_info["insertion_direction"], dtype=np.float64).reshape(3)
    except (KeyError, TypeError, ValueError):
        return None
    norm = float(np.linalg.norm(d))
    return d / norm if np.isfinite(norm) and norm > 0 else None


def check_fit(units, parts: dict, frames_of, expected_mm: float, progress: bool = False):
    """Per-side clearance of every tab the tab check found, and the verdict.

    Parameters
    ----------
    units : {id: LoadedUnit}
    parts : {"A->B": (A id, B id, joint side "right"/"top", tab part Manifold)}
        As collected by ``check_tab_clearance(..., parts=...)``.
    frames_of : callable (B row, B column, joint side) -> frames, or None on failure.
    expected_mm : tolerance + joint gap (mm).

    Returns ``(figures, failures)``. Figures: joints_measured, sides_measured,
    entry_sides, expected_clearance, min_side_clearance / max_side_clearance
    (over the sides that must fit, mm) and their ratios to the expected clearance,
    failing_joints, and ``joints``: {"A->B": {"clearance": {side: mm or None},
    "entry": [sides], "ok": bool}}.
    """
    return _fit_figures(_measure(units, parts, frames_of, expected_mm, progress), expected_mm)


def check_fit_each(units, parts: dict, frames_of, expected_mm: float) -> list:
    """``[(joint name, figures, failures)]``, in name order: for each joint of ``parts`` what
    ``check_fit(units, {name: parts[name]}, ...)`` returns, all joints measured at once
    (:mod:`brickwork.verify.tasks` joins them with ``merge_fit``)."""
    return [(m[0], *_fit_figures([m], expected_mm)) for m in _measure(units, parts, frames_of, expected_mm)]


def _measure(units, parts: dict, frames_of, expected_mm: float, progress: bool = False) -> list:
    """``[(name, joint side, B id, {side: (clearance, entry)} or None without frames)]`` in name
    order: every tab's sides and the pairs that measure them, then all pairs at once."""
    from tqdm import tqdm

    search = SEARCH_FACTOR * expected_mm
    joints = []
    for name, (a_id, b_id, side, part) in tqdm(sorted(parts.items()), desc="measuring fit", unit="joint",
                                               disable=not progress):
        a, b = units[a_id], units[b_id]
        frames = frames_of(b.row, b.column, side)
        if frames is None:
            joints.append((name, side, b_id, None))
            continue
        mesh = part.to_mesh64()
        tv = np.asarray(mesh.vert_properties[:, :3], dtype=np.float64)
        tf = np.asarray(mesh.tri_verts, dtype=np.int64)
        joints.append((name, side, b_id, _side_pairs(tv, tf, b.V, b.F, frames, sweep_direction(a.info, b.info),
                                                     search)))
    minima = iter(_pair_minima([p for *_, found in joints if found is not None for _, _, p in found], search))
    return [(name, side, b_id, None if found is None else _side_result(found, [next(minima) for _ in found], search))
            for name, side, b_id, found in joints]


def _fit_figures(measured: list, expected_mm: float):
    """check_fit's ``(figures, failures)`` of joints measured by :func:`_measure`."""
    search = SEARCH_FACTOR * expected_mm
    lo_ok, hi_ok = LOW * expected_mm, HIGH * expected_mm
    failures: list[str] = []
    failing: list[str] = []
    table: dict = {}
    lo = hi = None
    sides = entries = 0
    for name, side, b_id, got in measured:
        if got is None:
            failures.append(f"fit: {name}: not measured, no nominal interface for {b_id}")
            failing.append(name)
            continue
        ok = True
        problems = []
        for s in SIDES:
            if s not in got:
                ok = False
                problems.append(f"{s} has no face")
                continue
            c, entry = got[s]
            sides += 1
            entries += entry
            if entry:
                if c is not None and c < lo_ok:
                    ok = False
                    problems.append(f"{s} (entry side) {c:.4g} mm too tight")
                continue
            if c is None:
                ok = False
                problems.append(f"{s} has no notch wall within {search:.3g} mm")
                continue
            lo = c if lo is None else min(lo, c)
            hi = c if hi is None else max(hi, c)
            if not lo_ok <= c <= hi_ok:
                ok = False
                problems.append(f"{s} {c:.4g} mm too {'tight' if c < lo_ok else 'loose'}")
        table[name] = {"side": side, "ok": ok,
                       "clearance": {s: got[s][0] for s in SIDES if s in got},
                       "entry": [s for s in SIDES if s in got and got[s][1]]}
        if not ok:
            failing.append(name)
            failures.append(f"fit: {name}: " + "; ".join(problems) +
                            f" (expected {expected_mm:.4g} mm, accepted {lo_ok:.4g}..{hi_ok:.4g} mm)")
    figures = {
        "method": "exact least distance (vertex-triangle and edge-edge) between each tab side and the notch "
                  "walls facing it",
        "joints_measured": len(table),
        "sides_measured": sides,
        "entry_sides": entries,
        "expected_clearance": expected_mm,
        "min_side_clearance": lo,
        "max_side_clearance": hi,
        "min_side_ratio": None if lo is None else lo / expected_mm,
        "max_side_ratio": None if hi is None else hi / expected_mm,
        "failing_joints": failing,
        "joints": table,
    }
    return figures, failures


__all__ = ["SIDES", "check_fit", "check_fit_each", "classify_sides", "closest_points", "interface_frames", "min_distance", "min_edge_distance",
           "segment_distances", "side_clearances", "sweep_direction"]
