"""Tabs, notches and insertion directions (thesis figure 3.9, made assemblable).

A *joint* is an interface between two grid neighbours: "right" joints lie on
u = const between (r, c) and (r, c + 1), "top" joints on v = const between
(r, c) and (r + 1, c). The first unit (the *owner*) carries the tab; the
second (the *receiver*) the notch. Both are computed from the joint alone, so
owner and receiver agree exactly.

Joint coordinates: ``a`` runs along the edge, ``b`` across the interface
(into the receiver), ``t`` through the thickness. The tab spans the middle
``span`` of the edge (by arc length) and the middle ``depth`` of the
thickness, protrudes ``protrusion x thickness`` into the receiver and is rooted
into the owner by an overcut. The notch is the tab grown by the tolerance on
every side (each vertex moved in 3D to lie ``tol`` from the plane of every tab
face through it, so the grown faces stay parallel to the tab's on curved
surfaces), then swept along the straight path the tab travels relative to the
receiver during assembly:

- receiver placed after the owner: it arrives along its insertion direction
  ``d``, so the notch is ``grown tab + s d`` for s >= 0;
- receiver placed before the owner (the closing unit of a ring): the tab
  arrives along the owner's ``d``, so the notch is ``grown tab - s d``.

With a joint gap g (a mortar joint) every unit's shared sides are set back by
g / 2 (:meth:`Model.cell_lattice`), the tab is the design's shrunk by g / 2 on
every face but the root (rooted the overcut past the set-back side), and the
joint's clearance is ``tolerance + g``: the notch is the design's tab grown by
``tolerance + g / 2``, and the gap runs round the tab as it does between the faces.

The sweep is the union of the convex hulls of consecutive sections and their
translates; sections are dense enough that the hull adds less than 2 % of the
tolerance.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import cached_property

import numpy as np

from ..errors import DesignError
from ..surfaces.base import row_norms, split_rows
from ..typology import unit_id
from .block import A_MAX, A_MIN, B_MIN, cross

MAX_SECTIONS = 24


def cell_sizes(model):
    """(smallest cell length along u, smallest height along v) in mm, over all cells and both faces."""
    g = model.grid
    lengths, heights = [], []
    for c0, c1, inner, outer in model.column_blocks():     # lattice lines col_index[c0..c1]
        ci = np.asarray(g.col_index[c0:c1]) - g.col_index[c0]
        for pts in (inner, outer):
            du = np.linalg.norm(np.diff(pts, axis=0), axis=-1)  # (block-1, nv)
            dv = np.linalg.norm(np.diff(pts, axis=1), axis=-1)  # (block, nv-1)
            cu = np.add.reduceat(du, ci, axis=0)                # (columns of the block, nv)
            cv = np.add.reduceat(dv, g.row_index[:-1], axis=1)  # (block, rows)
            lengths.append(cu.min())
            heights.append(cv.min())
    return float(min(lengths)), float(min(heights))


def connector_sizes(model):
    """(protrusion, root) in mm for the whole model; cached.

    The protrusion is ``connectors.protrusion x thickness`` unless the
    smallest cell cannot hold it: the notch a tab leaves must keep
    ``min_wall`` to the notch under the unit and to the roots of the unit's own
    tabs, so the protrusion is reduced to what the smallest cell allows (and
    the build says so). Below a tenth of the thickness the design is refused.
    """
    cached = model.__dict__.get("_connector_sizes")
    if cached is not None:
        return cached
    d = model.design
    T = model.thickness
    gap = joint_gap(model)
    tol = d.connectors.tolerance + 0.5 * gap     # the notch's reach beyond the design tab
    wall = d.min_wall
    span = d.connectors.span
    L, H = cell_sizes(model)
    side = 0.5 * (1.0 - span)
    root = max(0.1 * T, 5.0 * d.unit.chord_tolerance)
    root = min(root, max(0.5 * (side * min(L, H) - tol - wall), 0.25 * T * 0.1))
    wanted = d.connectors.protrusion * T
    limits = {"wanted": wanted}
    if model.grid.columns > 1 and model.grid.rows > 1:
        limits["groove beside the notch below"] = side * L - 2 * tol - wall
    limits["across the unit"] = min(L, H) - tol - root - wall - 0.5 * gap
    p = min(limits.values())
    floor = 0.1 * T + gap       # the tab must still enter the receiver 0.1 x thickness past the gap
    if p < floor:
        with_gap = f", joint gap {gap:.3g} mm" if gap else ""
        raise DesignError(
            "printer.joint_gap" if gap and p >= 0.1 * T else "grid",
            f"the smallest unit ({L:.1f} x {H:.1f} mm) leaves tabs only {max(p, 0):.2f} mm long "
            f"(at least {floor:.2f} mm = 0.1 x thickness{' + joint gap' if gap else ''} needed, with "
            f"tolerance {d.connectors.tolerance:.3f} mm{with_gap} and min wall {wall:.2f} mm); use fewer "
            f"rows/columns or a thinner unit{' or a smaller joint_gap' if gap else ''}",
        )
    model.__dict__["_connector_sizes"] = (p, root)
    if p < wanted - 1e-9:
        model.__dict__.setdefault("_notes", []).append(
            f"tab protrusion reduced from {wanted:.2f} mm to {p:.2f} mm to fit the smallest unit "
            f"({L:.1f} x {H:.1f} mm)")
    return p, root


def joint_gap(model) -> float:
    """Gap between neighbouring units' interface faces (mm); each unit's side is set back
    by half of it (:meth:`Model.cell_lattice`). Around a tab the gap is kept too: the tab
    is the design's shrunk by half the gap, the notch the design's tab grown by the
    tolerance and half the gap, so the tab's clearance is ``tolerance + joint_gap``."""
    return float(getattr(model, "joint_gap", 0.0) or 0.0)


def tab_root(model) -> float:
    """Overcut of tabs into the owner and of notch mouths into the owner's side (mm)."""
    return connector_sizes(model)[1]


def protrusion(model) -> float:
    """Length of a tab beyond its interface (mm)."""
    return connector_sizes(model)[0]


def _along(x: np.ndarray, runs=None) -> np.ndarray:
    """``np.gradient(x, axis=0)`` (central differences inside, one-sided at the ends; the
    same values bit for bit) without its generic set-up, which costs more than the
    arithmetic on a tab's few sections. With ``runs`` (:func:`_runs`): of each run of rows
    (the runs one after another, two rows at least) on its own."""
    if runs is None:
        out = np.empty(x.shape)
        out[1:-1] = (x[2:] - x[:-2]) / 2.0
        out[0] = x[1] - x[0]
        out[-1] = x[-1] - x[-2]
        return out
    nxt, prv, div = runs
    return (x.take(nxt, axis=0) - x.take(prv, axis=0)) / div.reshape((-1,) + (1,) * (x.ndim - 1))


def _runs(first: np.ndarray, last: np.ndarray):
    """For :func:`_along` over runs of rows first[i] .. last[i]: each row's next and
    previous row and the step between them, (x[k + 1] - x[k - 1]) / 2 inside a run and
    (x[k + 1] - x[k]) / 1 at its ends (one take of each, rather than three assignments
    by index; dividing by one is exact)."""
    n = int(last[-1]) + 1
    nxt = np.arange(1, n + 1)
    nxt[last] = last
    prv = np.arange(-1, n - 1)
    prv[first] = first
    div = np.full(n, 2.0)
    div[first] = 1.0
    div[last] = 1.0
    return nxt, prv, div


def _spaced(lo, hi, n: int) -> np.ndarray:
    """``np.linspace(lo, hi, n)`` (n >= 2; the same arithmetic, bit for bit) without its
    generic set-up, which costs more than the few sections of a tab; for arrays lo and
    hi, (..., n): each row as ``np.linspace(lo[i], hi[i], n)``."""
    lo = np.asarray(lo, dtype=float)[..., None]
    hi = np.asarray(hi, dtype=float)[..., None]
    step = (hi - lo) / (n - 1)
    if (step == 0).any():           # (linspace's own path for steps that underflow)
        return np.array([np.linspace(a, b, n) for a, b in zip(lo.ravel(), hi.ravel())]).reshape(lo.shape[:-1] + (n,))
    out = np.arange(n, dtype=float) * step
    out += lo
    out[..., -1] = hi[..., 0]
    return out


def _unit(v):
    n = math.sqrt(v.dot(v))         # np.linalg.norm(v), without its generic set-up
    return v / n if n > 0 else v


def _triangle_normals(a, b, c):
    """Unit normals of the triangles with corners a, b, c (each (m, 3))."""
    n = cross(b - a, c - a)
    return n / row_norms(n)[:, None]


def placed_before(model, a, b) -> bool:
    return model.order(*a) < model.order(*b)


def insertion_direction(model, row: int, col: int) -> np.ndarray:
    """Straight direction along which unit (row, col) moves into place.

    Starts from the chord from the unit's top edge to its bottom edge ("down
    the wall") and tilts it the least so that it never moves into a unit
    already placed: for every face shared with a placed neighbour, the
    direction must not point out of that face's triangles against the
    neighbour (d . n >= 0 for the face's outward normals n).
    """
    return insertion_directions(model, [(row, col)])[0]


def insertion_directions(model, cells) -> list:
    """:func:`insertion_direction` of several units; cached per model. The lattices of the
    units not cached yet are evaluated together (:meth:`Model.cell_lattices`) and the
    normals of their faces toward placed neighbours computed in one go; each unit's
    direction is then tilted on its own (the same values as unit by unit)."""
    cache = model.__dict__.setdefault("_insertion", {})
    todo = [c for c in dict.fromkeys(cells) if c not in cache]
    if todo:
        lats = model.cell_lattices(todo)
        corners = []            # (the three corners of every constraint triangle, per unit)
        for row, col in todo:
            v, f, tags = model.cell_body(row, col)
            me = (row, col)
            faces = []          # the triangles of the faces toward placed neighbours
            for side, tag in (("left", A_MIN), ("right", A_MAX), ("below", B_MIN)):
                nb = model.neighbour(row, col, side)
                if nb is not None and nb != me and placed_before(model, nb, me):
                    faces.append(f[tags == tag])
            f = np.concatenate(faces) if faces else np.empty((0, 3), dtype=f.dtype)
            corners.append(v.take(f.T, axis=0))                        # (3, m, 3)
        normals = split_rows(_triangle_normals(*np.concatenate(corners, axis=1)), [c.shape[1] for c in corners])
        for (row, col), lat, nrm in zip(todo, lats, normals):
            # (a unit's normals in an array of their own, as alone: a matrix product's
            # rounding may depend on where its rows start)
            cache[row, col] = _tilted(model, row, col, lat, nrm.copy())
    return [cache[c] for c in cells]


def _tilted(model, row, col, lat, nrm):
    """The insertion direction of unit (row, col) from its lattice ``lat`` and the outward
    normals ``nrm`` of its faces' triangles toward placed neighbours (see
    :func:`insertion_direction`)."""
    # (sums over the count: np.mean's arithmetic without its set-up)
    bottom, top = lat[:, 0].reshape(-1, 3), lat[:, -1].reshape(-1, 3)
    bottom, top = bottom.sum(0) / len(bottom), top.sum(0) / len(top)
    d = _unit(bottom - top)
    if len(nrm):
        # a margin of 1e-5 rad: the faces part faster than float32 rounding of the
        # written files (~1e-7) can tilt them back into each other
        margin = 1e-5
        for _ in range(200):
            dots = nrm @ d
            k = int(dots.argmin())
            if dots[k] >= 0.5 * margin:
                break
            d = _unit(d + (margin - dots[k]) * nrm[k])
        else:       # (no break: the direction may still point into a placed unit)
            if (nrm @ d).min() < 0.0:
                raise DesignError(
                    "grid",
                    f"unit {unit_id(row, col)} cannot be slid into place along a straight line: its faces "
                    f"toward the units already placed bend against each other (conflict {-(nrm @ d).min():.3g}); "
                    "use more columns or rows so that the faces are flatter",
                )
    return d


@dataclass(frozen=True)
class Joint:
    """Tab and notch of one joint, in millimetres."""

    side: str                 # "right" or "top" (side of the owner)
    owner: tuple[int, int]
    receiver: tuple[int, int]
    tab: np.ndarray           # (A, B, 2, 3) lattice of the tab block
    sweep: np.ndarray         # unit vector: direction of the notch sweep
    sweep_length: float
    tolerance: float          # mm
    planes: np.ndarray | None = None   # (A, 3) unit normals of section planes that contain the
                                       # sweep, or None (sections at constant edge parameter)

    @cached_property
    def notch(self) -> np.ndarray:
        """(A, B, 2, 3) lattice of the grown tab (before sweeping); computed when first asked
        (planar joints sweep it; lengthwise ones offset the hulls of the tab instead)."""
        return _grown(self.tab, self.tolerance, self.planes)


def _grown(tab, tol, planes=None):
    """The tab lattice grown by ``tol`` mm on every face but the root.

    Each vertex is moved in 3D so that it lies ``tol`` from the plane of every
    tab face through it (the a faces only at the first and last section; the
    root stays on the root face). The tab's faces are straight from root to
    end across the interface and nearly planar between sections, so the grown
    faces are parallel to the tab's and the gap is ``tol`` everywhere, also
    where the surface curves across the edge (offsetting in parameters would
    not keep the root-to-end chords parallel). With ``planes`` (the section
    planes of a planar joint, see :func:`joint`), vertices of the inner
    sections move within their section's plane, so the grown sections stay planar.

    A tab has a few dozen vertices: numpy's per-call cost, not the arithmetic, is the
    price, so every edge vector and cross product the growth needs (the faces' mean
    normals and, on a planar joint, the normals of the triangles around each vertex) is
    taken from the tab's coordinates in one go, by index (:func:`_grown_index`).
    """
    ix = _GROWN_INDEX.get(len(tab))
    if ix is None:
        ix = _GROWN_INDEX[len(tab)] = _grown_index(len(tab))
    # with a trailing NaN for the corners of quads that do not exist
    xyz = np.concatenate((tab.ravel(), _NAN))
    e = xyz.take(ix.plus)
    e -= xyz.take(ix.minus)
    e /= ix.div                                   # central differences along the edge (exact / 1 elsewhere)
    e, ref = e[:-ix.refs].reshape(4, -1), e[-ix.refs:].reshape(tab.shape[:3] + (3, 3))
    c = e[0] * e[3]                               # cross(x, y) of every edge pair, see _grown_index
    c -= e[1] * e[2]
    # the mean normals of the three kinds of face at every vertex, oriented outward
    # (minus at the first section and at t0): one 3 x 3 system per vertex, row 0 the a face
    # (at the end sections; inside, the direction the vertex may not move along), row 1 the
    # end face, row 2 the t face
    n = c[:ix.refs].reshape(ref.shape)
    n = n / row_norms(n)[..., None]
    side = np.sign(np.einsum("...i,...i->...", n, ref))
    side *= ix.outward
    M = n * side[..., None]
    if planes is None:
        ea = ref[1:-1, :, :, 0]
        M[1:-1, ..., 0, :] = ea / row_norms(ea)[..., None]
    else:
        M[1:-1, ..., 0, :] = planes[1:-1, None, None, :]
    # inner sections: no a face to clear; the root stays on the root face
    rhs = ix.rhs * tol
    # On twisted faces the triangles around a vertex tilt away from the mean
    # plane used above (by 10 degrees and more on strongly twisted walls), and
    # a corner vertex's offset, which runs partly along the face, then comes
    # closer than tol to some of them. Raise each face's offset until the
    # vertex clears the plane of every triangle the tab's faces can have at
    # that corner (either diagonal of each quad) by tol.
    # (Planar joints only: lengthwise sweeps offset the hulls of the tab's
    # slabs instead, see notch_pieces.)
    delta = np.linalg.solve(M, rhs)[..., 0]
    if planes is not None:
        # the unit normals of the triangles the end face (row 1 of M; none at the root) and
        # the t faces (row 2) can have at each vertex, oriented like the vertex's row of M:
        # (6, 2, A, 2, 2, 3), see _grown_index
        tri = c[ix.refs:].reshape((6, 2) + tab.shape[:3] + (3,))
        with np.errstate(invalid="ignore", divide="ignore"):
            tri /= np.sqrt(np.einsum("...i,...i->...", tri, tri))[..., None]
        tri *= np.sign(np.einsum("...i,...i->...", tri, M[..., 1:, :].transpose(3, 0, 1, 2, 4)))[..., None]
        for _ in range(3):
            # how far each vertex falls short of tol from its faces' triangles (0 where it
            # clears them all; fmin skips the NaN of quads that do not exist)
            short = np.fmax(tol - np.fmin.reduce(np.einsum("...i,...i->...", tri, delta), axis=0), 0.0)
            end, t = short.reshape(2, -1).max(axis=1) > 1e-6 * tol
            if end and t:
                rhs[..., 1:, 0] += short.transpose(1, 2, 3, 0)
            elif end or t:
                rhs[..., 1 if end else 2, 0] += short[0 if end else 1]
            else:
                break
            delta = np.linalg.solve(M, rhs)[..., 0]
    return tab + delta


_NAN = np.array([np.nan])


@dataclass(frozen=True)
class _GrownIndex:
    """Where :func:`_grown` takes its edge vectors from, for a tab of A sections."""

    plus: np.ndarray       # indices into the tab's coordinates (and a NaN after them)
    minus: np.ndarray      # of each edge vector's ends: plus - minus
    div: np.ndarray        # 2 for central differences along the edge, 1 elsewhere
    refs: int              # the count of the last block (the faces' reference vectors)
    outward: np.ndarray    # (A, 2, 2, 3) +-1: a face's normal at the first section and t0 points in
    rhs: np.ndarray        # (A, 2, 2, 3, 1): 1 where a vertex must clear the face by tol, else 0


_GROWN_INDEX: dict = {}


def _grown_index(A: int) -> _GrownIndex:
    """The index arrays of :func:`_grown` for a tab (A, 2, 2, 3).

    The edge vectors come in four blocks, x rolled by one and by two components, y rolled
    by one and by two, so that ``e[0] * e[3] - e[1] * e[2]`` is ``cross(x, y)`` component
    by component as :func:`cross` computes it; then one block of the faces' reference
    vectors. Each of the four blocks holds the pairs (x, y) of the three kinds of face at
    every vertex (a, b, t), (A, 2, 2, 3) (the a faces: along b, along t; the end face:
    along a, along t; the t faces: along a, along b), then the triangles the end face and
    the vertex's t face can have at each vertex, (6, 2, A, 2, 2): for the quads before
    and after the vertex along the edge, the triangles of (edge 1, edge 2), (edge 1,
    diagonal) and (diagonal, edge 2) from the vertex (a tab's faces are one quad wide,
    so each vertex has one quad across). Where a quad does not exist, and for the end face
    at the root, the edges end at the NaN after the tab's coordinates. The reference
    block holds the vectors along a, b and t at every vertex, (A, 2, 2, 3)."""
    a, b, t = np.meshgrid(np.arange(A), np.arange(2), np.arange(2), indexing="ij")
    nan = 4 * A                                 # (the point after the tab's: the NaN)

    def at(a, b, t):                            # point index (the NaN off the tab)
        return np.where((a >= 0) & (a < A), (a * 2 + b) * 2 + t, nan)

    vertex = at(a, b, t)
    ones = np.ones(a.shape)
    # along a (np.gradient: central differences inside, one-sided at the ends), along b
    # (root -> end), along t (t0 -> t1): (plus, minus, divisor)
    along = [(at(np.minimum(a + 1, A - 1), b, t), at(np.maximum(a - 1, 0), b, t),
              np.where((a > 0) & (a < A - 1), 2.0, 1.0)),
             (at(a, 1, t), at(a, 0, t), ones),
             (at(a, b, 1), at(a, b, 0), ones)]
    faces = [(along[1], along[2]), (along[0], along[2]), (along[0], along[1])]   # (x, y): a, end, t faces
    tri = np.empty((2, 6, 2) + a.shape, dtype=np.intp)    # [x, y], triangle, [end, t face], (a, b, t)
    for i, sp in enumerate((-1, 1)):
        for g, (e1, e2, dg) in enumerate([(at(a + sp, 1, t), at(a, 1, 1 - t), at(a + sp, 1, 1 - t)),
                                          (at(a + sp, b, t), at(a, 1 - b, t), at(a + sp, 1 - b, t))]):
            tri[0, 3 * i:3 * i + 3, g] = e1, e1, dg
            tri[1, 3 * i:3 * i + 3, g] = e2, dg, e2
    tri[:, :, 0, :, 0] = nan                    # no end face at the root

    def coords(point, roll=0):                  # point indices -> their coordinates' (rolled)
        return np.minimum(point[..., None] * 3 + (np.arange(3) + roll) % 3, 3 * nan).ravel()

    def kinds(ends, k):                         # (A, 2, 2, 3): item k of each kind's vector
        return np.stack([v[k] for v in ends], -1)

    blocks = []
    for i in (0, 1):                            # x, y
        ends = [pair[i] for pair in faces]
        for roll in (1, 2):
            blocks.append((np.concatenate([coords(kinds(ends, 0), roll), coords(tri[i], roll)]),
                           np.concatenate([coords(kinds(ends, 1), roll),
                                           coords(np.broadcast_to(vertex, tri[i].shape), roll)]),
                           np.concatenate([np.repeat(kinds(ends, 2), 3), np.ones(3 * tri[i].size)])))
    blocks.append((coords(kinds(along, 0)), coords(kinds(along, 1)), np.repeat(kinds(along, 2), 3)))
    plus, minus, div = (np.concatenate(x) for x in zip(*blocks))
    outward = np.ones((A, 2, 2, 3))
    outward[0, ..., 0] = -1.0                   # the a face at the first section
    outward[:, :, 0, 2] = -1.0                  # the t face at t0
    rhs = np.ones((A, 2, 2, 3, 1))
    rhs[1:-1, ..., 0, 0] = 0.0                  # inner sections: no a face to clear
    rhs[:, 0, :, 1, 0] = 0.0                    # the root stays on the root face
    return _GrownIndex(plus, minus, div, 36 * A, outward, rhs)


def joint(model, side: str, row: int, col: int) -> Joint:
    """The joint on ``side`` ("right" or "top") of unit (row, col); cached per model."""
    return joints(model, [(side, row, col)])[0]


def joints(model, keys) -> list:
    """The joints ``keys`` = [(side, row, col), ...], computed together; cached per model.

    Each joint's construction (:func:`_joint_steps`) asks for its surface evaluations, and
    for the arithmetic on them (the edge's span and sag, the tab's twist, its section
    planes), one at a time; the requests of all the joints under way are done in one
    call per kind (the per-call cost of numpy and scipy, not the arithmetic, is most of a
    joint's time on a tab's few dozen points). Every evaluation is per point (per quad,
    per section), so a joint is the same bit for bit whichever joints it is computed with.
    """
    cache = model.__dict__.setdefault("_joints", {})
    gens, pending = {}, {}
    for key in keys:
        if key not in cache and key not in gens:
            gens[key] = _joint_steps(model, *key)
            pending[key] = next(gens[key])
    while pending:
        for kind in _EVALUATIONS:
            ask = [(k, req) for k, req in pending.items() if req[0] == kind]
            if not ask:
                continue
            for k, result in zip([k for k, _ in ask], _evaluate(model, kind, [req[1:] for _, req in ask])):
                try:
                    pending[k] = gens[k].send(result)
                except StopIteration as done:
                    cache[k] = done.value
                    del pending[k]
    return [cache[k] for k in keys]


_EVALUATIONS = ("edge", "sweep", "sections", "twist", "planes")


def _evaluate(model, kind: str, requests: list) -> list:
    """One evaluation of ``kind`` for several requests, one result per request: "edge" ->
    :func:`_edges`; "sweep" -> the insertion direction of a unit (:func:`insertion_directions`);
    "sections" -> the lattice of a tab, :func:`_sections`; "twist" -> the tab's departure
    from planar, :func:`_twists`; "planes" -> :func:`_planar`."""
    if kind == "edge":
        return _edges(model, requests)
    if kind == "sweep":
        return insertion_directions(model, [cell for cell, in requests])
    if kind == "sections":
        return _sections(model, requests)
    if kind == "twist":
        return _twists([tab for tab, in requests])
    return _planar(requests)


def _depths(model):
    """(h, t0, t1): half the joint gap, and the tab's thickness faces (mm from the design surface)."""
    T = model.thickness
    h = 0.5 * joint_gap(model)
    depth = model.design.connectors.depth
    return h, 0.5 * (1.0 - depth) * T + h, 0.5 * (1.0 + depth) * T - h


_SAMPLES = 65       # samples along an edge, for its arc length and sag


def _edges(model, requests: list) -> list:
    """For the edges of several joints, each (across, a_lo, a_hi, swap) the edge at ``across``
    from a = a_lo to a_hi, with (u, v) = (across, a) if ``swap`` else (a, across), sampled at
    _SAMPLES points ``a_s`` (``np.linspace(a_lo, a_hi, _SAMPLES)``): (a0, a1, tangent, sag)
    per edge.

    [a0, a1] is the middle ``span`` of the edge by arc length at mid-thickness, less
    the half gap at either end; ``tangent`` (_SAMPLES - 1, 3) the unit chords of the
    mid-thickness samples; ``sag`` the largest second difference of the t0 and t1 edges
    of the tab over [a0, a1], scaled from the whole edge's parameter to the span's (the
    chord sag of na sections is sag / (8 na^2)). One surface evaluation serves the arc
    length and the sag of all the edges, and the arithmetic on them is done together
    (the same per point as edge by edge).
    """
    across, lo, hi, swap = (np.array(x) for x in zip(*requests))
    a_s = _spaced(lo, hi, _SAMPLES)
    across = across[:, None]
    swap = swap[:, None]
    cols = (np.where(swap, across, a_s).ravel(), np.where(swap, a_s, across).ravel())
    s, _, _, n = model.surface.frame(*cols)
    s = s.reshape(len(requests), _SAMPLES, 3)
    n = n.reshape(s.shape)
    sign = model.sign
    h, t0, t1 = _depths(model)
    span = model.design.connectors.span
    f0, f1 = 0.5 * (1 - span), 0.5 * (1 + span)
    mid = s + (sign * 0.5 * model.thickness) * n
    step = mid[:, 1:] - mid[:, :-1]
    seg = row_norms(step)
    cum = np.empty(s.shape[:2])
    cum[:, 0] = 0.0
    np.cumsum(seg, axis=1, out=cum[:, 1:])
    tangent = step / seg[..., None]
    # the t0 and t1 edges' second differences at samples 1 .. _SAMPLES - 2
    pts = s[:, None] + (sign * np.array([t0, t1]))[:, None, None] * n[:, None]
    bend = row_norms(pts[:, :, 2:] - 2 * pts[:, :, 1:-1] + pts[:, :, :-2])
    length = cum[:, -1]
    ends = np.stack([f0 * length + h, f1 * length - h], axis=1)
    bounds = np.array([np.interp(e, c, a) for e, c, a in zip(ends, cum, a_s)])    # (edges, 2): a0, a1
    # the largest bend over the samples in [a0, a1] and one either side (the second
    # differences at samples k0 .. k1, between 1 and _SAMPLES - 2), all the edges at once
    inside = (a_s >= bounds[:, :1]) & (a_s <= bounds[:, 1:])
    some = inside.any(axis=1)
    k0 = np.where(some, np.maximum(inside.argmax(axis=1) - 1, 1), 1)
    k1 = np.where(some, np.minimum(_SAMPLES - inside[:, ::-1].argmax(axis=1), _SAMPLES - 2), _SAMPLES - 2)
    k = np.arange(1, _SAMPLES - 1)
    window = (k >= k0[:, None]) & (k <= k1[:, None])
    peak = np.where(window[:, None, :], bend, -np.inf).max(axis=(1, 2))
    out = []
    for (_, a_lo, a_hi, _), (a0, a1), tg, top in zip(requests, bounds, tangent, peak):
        scale = ((a1 - a0) / (a_hi - a_lo)) ** 2
        out.append((a0, a1, tg, top * (_SAMPLES - 1) ** 2 * scale))
    return out


def _joint_steps(model, side: str, row: int, col: int):
    """Generator building the joint on ``side`` of unit (row, col): yields its surface
    evaluations and the arithmetic on them as requests (see :func:`joints`), returns the Joint."""
    g = model.grid
    conn = model.design.connectors
    tol = conn.tolerance + joint_gap(model)   # clearance between the (shrunk) tab and its notch
    owner = (row, col)
    receiver = model.neighbour(row, col, "right" if side == "right" else "above")
    if receiver is None:
        raise ValueError("no neighbour on that side")
    if side == "right":
        bk = g.u[col + 1]
        a_lo, a_hi = g.v[row], g.v[row + 1]
    else:
        bk = g.v[row + 1]
        a_lo, a_hi = g.u[col], g.u[col + 1]
    swap = side == "right"      # (u, v) = (bk, a) along a right joint's edge, (a, bk) along a top one's

    # the middle `span` of the edge by arc length, and the sag of the tab's edges over it
    a0, a1, tangent, sag = yield ("edge", bk, a_lo, a_hi, swap)

    # sections along the edge: enough for the chord sag of the t0 and t1 edges.
    # A notch swept across the edge in section planes is exact for the faceted tab
    # whatever the sections, so they need only follow the surface (a quarter of the
    # chord tolerance); the convex pieces of a lengthwise sweep need them dense
    # (a fiftieth of the clearance).
    if placed_before(model, owner, receiver):
        sweep = yield ("sweep", receiver)
    else:
        sweep = -(yield ("sweep", owner))
    across = np.abs(tangent @ sweep).max() <= _PLANAR_MAX_COS
    fine = max(0.02 * tol, 1e-3)
    target = max(fine, 0.25 * model.design.unit.chord_tolerance) if across else fine
    p = protrusion(model)

    def tab_lattice(target):
        na = int(min(max(np.ceil(np.sqrt(sag / (8.0 * max(target, 1e-9)))), 1), MAX_SECTIONS))
        tab = yield ("sections", a0, a1, na, bk, swap)     # (na+1, 2, 2, 3), see _sections
        # twisted faces (a twisted quad wall, even with straight edges): more sections
        # until no quad departs from planar by more than _MAX_TWIST x tol (the twist of
        # a quad shrinks with its length along the edge)
        tw = yield ("twist", tab)
        if tw > _MAX_TWIST * tol and na < MAX_SECTIONS:
            more = int(min(MAX_SECTIONS, np.ceil(na * tw / (_MAX_TWIST * tol))))
            tab = yield ("sections", a0, a1, more, bk, swap)
        return tab

    tab = yield from tab_lattice(target)
    planes, on_planes = yield ("planes", tab, sweep)
    if target > fine and planes is None:      # not planar after all: dense sections
        tab = yield from tab_lattice(fine)
        planes, on_planes = yield ("planes", tab, sweep)
    if planes is not None:
        tab = on_planes
    lat = model.cell_lattice(*receiver)
    ext = lat.reshape(-1, 3)
    diagonal = ext.max(0) - ext.min(0)
    length = 1.5 * math.sqrt(diagonal.dot(diagonal)) + p     # np.linalg.norm, without its set-up
    return Joint(side, owner, receiver, tab, sweep, length, tol, planes)


def _sections(model, requests: list) -> list:
    """For several tabs, each (a0, a1, na, across, swap): the tab's (na + 1, 2, 2, 3)
    lattice, sections x (root, end) x (t0, t1), of the edge at ``across`` ((u, v) =
    (across, a) if ``swap`` else (a, across)), its na + 1 sections spaced evenly from
    a0 to a1 (``np.linspace``).

    Across the edge the lattice has the root (r into the owner past its set-back side)
    and the end (the protrusion past it), each offset along the gradient of the across
    parameter at its section and depth; no lattice line on the interface, where it would
    nearly coincide with the body's facets and leave slivers. The gradient norms of all
    the tabs come from one evaluation at their sections' (u, v) (the depths broadcast
    against them afterwards) and their points from another.
    """
    h, t0, t1 = _depths(model)
    p, r = protrusion(model), tab_root(model)
    tt = np.array([t0, t1])
    sizes = [na + 1 for _, _, na, _, _ in requests]
    a = np.concatenate([_spaced(a0, a1, na + 1) for a0, a1, na, _, _ in requests])
    tab_of = np.repeat(np.arange(len(requests)), sizes)       # the tab of each section
    across = np.array([req[3] for req in requests])[tab_of]
    swap = np.array([req[4] for req in requests])[tab_of]
    gu, gv = model.shell.gradient_norms(np.where(swap, across, a)[:, None], np.where(swap, a, across)[:, None], tt)
    gb = np.where(swap[:, None], gu, gv)                          # (sections, t)
    bl = across[:, None, None] + np.array([-(r + h), p - h])[:, None] * gb[:, None, :]   # (sections, 2, 2)
    a = a[:, None, None]
    swap = swap[:, None, None]
    x = model.shell.points(np.where(swap, bl, a), np.where(swap, a, bl), tt)
    return split_rows(x, sizes)


# a planar sweep needs the insertion path well across the edge: |cos| of the
# angle between the sweep and the edge tangent at most this, at every section
_PLANAR_MAX_COS = 0.7


# x tolerance: the most a tab's quads may depart from planar (the grown faces clear every
# triangle plane a twisted quad can have, which leaves the clearance looser by about a
# tenth of the twist)
_MAX_TWIST = 0.2


def _twists(tabs) -> list:
    """For each tab, the largest departure from planar (mm) of the quads of its end and
    thickness faces; the quads of all the tabs in one computation."""
    # corners 0-3 of each section interval's quads, as (b, t) of the section before (lo)
    # and after (hi): the end face, (1, 0) (1, 0) (1, 1) (1, 1); the t faces, (0, t) (0, t)
    # (1, t) (1, t); flattened b * 2 + t
    lo = np.concatenate([tab[:-1].reshape(-1, 4, 3) for tab in tabs])
    hi = np.concatenate([tab[1:].reshape(-1, 4, 3) for tab in tabs])
    q0, q1, q2, q3 = lo[:, [2, 0, 1]], hi[:, [2, 0, 1]], hi[:, [3, 2, 3]], lo[:, [3, 2, 3]]
    n = cross(q2 - q0, q3 - q1)
    n /= row_norms(n)[..., None]
    off = np.abs(np.einsum("...i,...i->...", q1 - q0, n)).max(axis=1)   # per section interval
    starts = np.cumsum([0] + [len(tab) - 1 for tab in tabs[:-1]])
    return [float(x) for x in np.maximum.reduceat(off, starts)]


def _planar(requests: list) -> list:
    """For several (tab, sweep): (the section planes, the tab moved onto them) of each tab,
    or (None, None) when the sweep has no section planes across that tab; the sections
    of all the tabs in one computation (:func:`_section_planes`, :func:`_onto_planes`)."""
    sizes = np.array([len(tab) for tab, _ in requests])
    last = np.cumsum(sizes) - 1
    first = last - sizes + 1
    tab = np.concatenate([tab for tab, _ in requests])
    sweep = np.repeat(np.array([sweep for _, sweep in requests]), sizes, axis=0)
    centre = tab.sum(axis=(1, 2)) / 4                              # section centres (their mean)
    runs = _runs(first, last)
    # (the tabs a lengthwise sweep has no planes across come out as NaN or worse: unused)
    with np.errstate(invalid="ignore", divide="ignore", over="ignore"):
        planes, edge, cos = _section_planes(tab, centre, sweep, runs)
        moved = _onto_planes(tab, centre, planes, runs)
    least = np.minimum.reduceat(np.abs(cos), first)
    out = []
    for i, (_, sweep) in enumerate(requests):
        s = slice(first[i], last[i] + 1)
        # (edge @ sweep one tab at a time: a matrix product's rounding may depend on its shape)
        if np.abs(edge[s] @ sweep).max() > _PLANAR_MAX_COS or least[i] < 0.5:
            out.append((None, None))
        else:
            out.append((planes[s], moved[s]))
    return out


def _section_planes(tab, centre, sweep, runs):
    """(planes, edge, cos) of the sections of tabs (section i of tab ``tab``, centre
    ``centre[i]``, sweep ``sweep[i]``; the tabs' sections are the ``runs``, :func:`_runs`).

    Section i's plane passes through the centre of the section and contains the
    sweep direction and the section's thickness direction; its normal
    ``planes[i]`` is oriented along the edge (unit tangent ``edge[i]``),
    ``cos[i]`` the cosine between the two. A tab has section planes only when
    the sweep runs well across the edge at every section, ``|edge . sweep| <=
    _PLANAR_MAX_COS``, and no plane is tilted far from across the edge, ``|cos| >=
    0.5`` (a tab sliding in lengthwise has none).
    """
    edge = _along(centre, runs)
    edge /= row_norms(edge)[:, None]
    thick = (tab[:, :, 1] - tab[:, :, 0]).sum(axis=1) / 2           # the mean over root and end
    m = cross(sweep, thick)
    m /= row_norms(m)[:, None]
    cos = np.einsum("ij,ij->i", m, edge)
    m *= np.sign(cos)[:, None]
    return m, edge, cos


def _onto_planes(tab, centre, planes, runs):
    """Move every tab vertex along the edge onto its section's plane (through the
    section's ``centre``; the tabs' sections are the ``runs``, :func:`_runs`).

    The step is along the lattice's edge direction (so the vertex stays on
    the tab's faces to first order), then the vertex is snapped exactly onto
    the plane; the departure from the curved faces is of second order in the
    step, far below the chord tolerance for the small tilts involved.
    """
    along = _along(tab, runs)                                      # (A, 2, 2, 3)
    m = planes[:, None, None, :]
    off = np.einsum("...i,...i->...", tab - centre[:, None, None, :], m)
    step = off / np.einsum("...i,...i->...", along, m)
    moved = tab - step[..., None] * along
    off = np.einsum("...i,...i->...", moved - centre[:, None, None, :], m)
    return moved - off[..., None] * m


def notch_lattice(j: Joint, extra: float = 0.0) -> np.ndarray | None:
    """(A, 3, 2, 3) block lattice of the swept notch of a planar joint.

    In each section plane (which contains the sweep ``d``) the grown tab's
    section is a convex quad R0 E0 E1 R1 (root/end x t0/t1) and its sweep
    along ``d`` is the quad plus the strip it leaves behind: the hexagon
    F0 R0' E0 E1 R1' F1, where R' is the root vertex, or, where the root lies
    inside the strip, the point beside it on the line from the end vertex
    along ``d``, and F = R' + L d is far outside the unit. As a lattice with
    levels (far, R', end) x (t0, t1) its block is the exact sweep of the
    faceted grown tab, one solid with no boolean needed.
    """
    d = j.sweep
    g = j.notch if extra == 0 else _grown(j.tab, j.tolerance * (1.0 + extra), j.planes)
    end, root = g[:, 1], g[:, 0]                                   # (A, 2, 3) over (t0, t1)
    q = cross(j.planes, d)                                      # in-plane, across d
    q *= np.sign(np.einsum("ij,ij->i", q, end[:, 1] - end[:, 0]))[:, None]
    qr, qe = np.einsum("abti,ai->bat", g, q)                       # root and end, (A, 2) each
    outside = np.stack([qr[:, 0] < qe[:, 0], qr[:, 1] > qe[:, 1]], axis=1)   # root extends the strip
    lam = np.einsum("ati,i->at", root - end, d)
    if lam.min() <= 0.0:
        return None       # the sweep does not leave through the root side: no planar notch
    # the levels (far, R', end), filled in place (np.stack's set-up costs more than the copies)
    out = np.empty((len(g), 3) + end.shape[1:])
    out[:, 2] = end
    mid = out[:, 1]
    np.multiply(lam[..., None], d, out=mid)
    mid += end                                                     # beside: end + lam d
    np.copyto(mid, root, where=outside[..., None])
    np.add(mid, j.sweep_length * d, out=out[:, 0])                 # far
    return out


def _offset_hull(clouds, tol: float) -> list:
    """For each point set of ``clouds``: the vertices of its convex hull with every face
    moved ``tol`` outwards.

    All the hulls are taken first, then all the offsets: each qhull run costs several times
    its work when qhull comes in cold, and a joint's pieces are taken one after another."""
    from scipy.spatial import ConvexHull, HalfspaceIntersection

    hulls = [ConvexHull(points) for points in clouds]
    out = []
    for points, hull in zip(clouds, hulls):
        eq = hull.equations.copy()          # n . x + c <= 0 inside, |n| = 1
        eq[:, 3] -= tol
        inside = points[hull.vertices].mean(axis=0)
        out.append(HalfspaceIntersection(eq, inside).intersections)
    return out


def notch_pieces(j: Joint, reach: float = 0.0, extra: float = 0.0):
    """Convex pieces whose union is the notch of a lengthwise sweep.

    Piece i is the convex hull of the tab's sections i and i + 1 and of their
    translates along the sweep (the exact sweep of that slab of the faceted
    tab, which is convex to within the section sag), with every face moved
    out by the tolerance. Offsetting the swept hull's faces, rather than
    sweeping a tab grown at its corners, keeps each channel wall exactly the
    tolerance from the tab's extreme points: a corner grown along two faces
    sits further out than the tolerance across the edge where the tab curves
    or the sweep tilts, and sweeping it along the notch would leave the wall
    too far from the tab everywhere. Grown by the tolerance along the edge as
    well, neighbouring pieces overlap (instead of merely sharing a face);
    ``reach`` (a fraction of a section step, for retries) stretches each
    piece into the next one further, at the cost of a chord that passes that
    fraction of the sag inside the section between them. ``extra`` grows the
    notch by that fraction of the tolerance more (used to step off an exact
    coincidence with the unit's facets).
    """
    from manifold3d import Manifold

    shift = j.sweep * j.sweep_length
    tol = j.tolerance * (1.0 + extra)
    sec = j.tab
    clouds = []
    n = sec.shape[0]
    for i in range(n - 1):
        hi = sec[i + 1]
        if i + 2 < n and reach:
            hi = hi + reach * (sec[i + 2] - sec[i + 1])
        pts = np.concatenate([sec[i].reshape(-1, 3), hi.reshape(-1, 3)])
        clouds.append(np.concatenate([pts, pts + shift]))
    # (the hulls of all the pieces in turn, then their solids: see _offset_hull)
    return [Manifold.hull_points(v) for v in _offset_hull(clouds, tol)]
