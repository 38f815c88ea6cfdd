"""Assembly check: every unit can slide into place along its recorded insertion direction.

Units are placed in manifest ``order`` (bottom row first, left to right). Unit X
arrives along the straight line recorded as its ``insertion_direction`` d, so on
its way in it occupies ``X - s d`` for s > 0 (s = 0 is its final position). The
check samples s and requires that no such copy penetrates any unit already
placed (smaller ``order``) among X's grid neighbours: the eight surrounding
cells, columns wrapping around on closed walls.

Samples: s grows geometrically (factor 1.6) from 0.02 x the connector tolerance
(just off the final position, where the tab is deepest in its notch and the
faces shared with placed neighbours slide against each other) up to X's bounding
box diagonal, plus evenly spaced samples up to twice the tab protrusion (the
stretch where tabs travel inside their notches).

A sample penetrates when the intersection volume exceeds 1e-9 x the smaller of
the two unit volumes (the tolerance of the overlap check). All lengths in mm.

The path as a whole is tested exactly, so nothing can pass between two samples: the
region X sweeps from the first sample to the last is X there and the prisms of its faces
that face the way it goes (:func:`swept_volume_in`), and its intersection with Y must stay
below the same limit. The samples run only for a pair that fails it: they say where on
the path and how deep (the figures), or that the collision lies between them. A prism
proved clear of Y without a boolean (:func:`prisms_clear`: a separating plane against each
of Y's triangles, and a corner outside Y) adds nothing and is not intersected.
"""

from __future__ import annotations

import math

import numpy as np

from brickwork.verify.joints import cells_around
from brickwork.verify.solids import LoadedUnit, float32_step, units_reach

PENETRATION_REL_TOL = 1e-9
S_START = 0.02        # x the connector tolerance
S_FACTOR = 1.6        # geometric growth of s
LINEAR_SAMPLES = 8    # evenly spaced samples in (0, LINEAR_REACH x protrusion]
LINEAR_REACH = 2.0
# Translated bounding boxes that overlap by less than this (mm) cannot hold a
# penetration worth reporting; the boolean is skipped for them.
BOX_SLACK = 1e-6


def insertion_samples(tolerance_mm: float, diagonal_mm: float, protrusion_mm: float | None) -> np.ndarray:
    """Sorted distances s (mm) at which a unit is tested on its way in.

    Geometric from ``0.02 x tolerance`` by a factor 1.6 up to ``diagonal_mm``
    (which is always included), plus ``LINEAR_SAMPLES`` evenly spaced samples in
    (0, 2 x protrusion] when the protrusion is known.
    """
    s0 = S_START * tolerance_mm if tolerance_mm > 0 else 1e-3
    top = max(diagonal_mm, s0)
    n = int(math.floor(math.log(top / s0) / math.log(S_FACTOR))) + 1
    s = [s0 * S_FACTOR ** k for k in range(n)]
    s.append(top)
    if protrusion_mm and protrusion_mm > 0:
        reach = min(LINEAR_REACH * protrusion_mm, top)
        s.extend(np.linspace(0.0, reach, LINEAR_SAMPLES + 1)[1:])
    s = np.unique(np.round(np.asarray(s, dtype=np.float64), 12))
    return s[s > 0]


def surrounding(cells: dict[tuple[int, int], str], row: int, col: int, rows: int, columns: int,
                closed_u: bool) -> list[str]:
    """Ids in the 8 cells around (row, col), columns wrapping when ``closed_u``; each once."""
    return cells_around(cells, row, col, rows, columns, closed_u)


def swept_volume_in(xm, w, ym, floor: float = 0.0) -> float:
    """An upper bound (mm^3) of the volume of Y that X enters while it moves from where it is
    by the vector ``w``, and exact when X's path is clear (0 then, or float noise).

    The region a solid sweeps under a translation by w is the solid itself and the prisms
    (triangle, triangle + w) of its faces whose outward normal has n . w > 0 (faces parallel
    to w sweep no volume). Each prism is tested against Y on its own (Y is the trimmed part
    near X: a few dozen triangles, so ~0.02 ms each); their sum bounds the volume of the union.
    An intersection thinner on average than ``floor`` mm (2 x volume / area) is contact, not
    penetration: faces that X shares with Y coincide only up to the files' float32 rounding,
    and a face nearly parallel to the path sweeps such hair crossings over its whole length.

    A prism that lies clear of Y (:func:`prisms_clear`: apart from each of Y's triangles and
    outside it) enters none of it, so its boolean (which would be empty) is not run; the
    others are tested and summed in their order, as if all were.
    """
    from manifold3d import Manifold

    mesh = xm.to_mesh()
    V = np.asarray(mesh.vert_properties, dtype=np.float64)[:, :3]
    F = np.asarray(mesh.tri_verts, dtype=np.int64)
    def entered(inter) -> float:
        v = max(inter.volume(), 0.0)
        return v if v > 0.0 and _mean_depth(inter, v) > floor else 0.0

    total = entered(xm ^ ym)
    if not len(F):
        return total
    T = V[F]
    n = _cross((T[:, 1] - T[:, 0]).T, (T[:, 2] - T[:, 0]).T).T      # np.cross's formula, so its bits
    wl = float(np.linalg.norm(w))
    lead = n @ w > 1e-9 * np.linalg.norm(n, axis=1) * wl
    if not lead.any():
        return total
    box = ym.bounding_box()
    ylo, yhi = np.array(box[:3], dtype=np.float64), np.array(box[3:], dtype=np.float64)
    T = T[lead]
    P = np.concatenate([T, T + w], axis=1)                    # (k, 6, 3): each prism's corners
    plo, phi = P.min(1), P.max(1)
    idx = np.flatnonzero(~(np.any(phi < ylo, axis=1) | np.any(plo > yhi, axis=1)))
    if not len(idx):
        return total
    for k in idx[~prisms_clear(P[idx], w, ym, (plo[idx], phi[idx]))]:
        total += entered(Manifold.hull_points(P[k]) ^ ym)
    return total


CLEAR_EPS = 1e-9      # x the largest |coordinate|: a gap that no rounding of a boolean closes
_SAT_CHUNK = 20_000   # prism-triangle pairs tested at once


def prisms_clear(P: np.ndarray, w: np.ndarray, ym, boxes=None) -> np.ndarray:
    """Which of the prisms ``P`` (k, 6, 3: a triangle's corners, then the same moved by ``w``)
    certainly do not meet the solid ``ym``: (k,) bool.

    A prism is clear when a plane separates it from each of ym's triangles with a gap of
    more than ``CLEAR_EPS`` x the largest coordinate (the triangles' boxes, or the separating
    axis test of two convex sets: the faces' normals of both and the cross products of their
    edges), so that it meets no face of ym, and one of its corners is outside ym (winding
    number about 0: :func:`winding_numbers`), so that it is not inside it either. Any
    direction that shows a gap proves it, so rounding in the axes costs nothing; the gap
    is measured on the corners themselves. A prism not proved clear is left to the boolean.
    ``boxes``: the prisms' boxes (lo, hi), each (k, 3), when known.
    """
    mesh = ym.to_mesh64()
    YV = np.asarray(mesh.vert_properties, dtype=np.float64)[:, :3]
    YT = YV[np.asarray(mesh.tri_verts, dtype=np.int64)]
    clear = np.ones(len(P), dtype=bool)
    if not len(YT):
        return clear
    eps = CLEAR_EPS * max(float(np.abs(P).max()), float(np.abs(YV).max()))
    plo, phi = (P.min(1), P.max(1)) if boxes is None else boxes
    tlo = np.minimum(np.minimum(YT[:, 0], YT[:, 1]), YT[:, 2])
    thi = np.maximum(np.maximum(YT[:, 0], YT[:, 1]), YT[:, 2])
    meets = np.ones((len(P), len(YT)), dtype=bool)
    for d in range(3):
        meets &= (plo[:, None, d] <= thi[None, :, d] + eps) & (phi[:, None, d] + eps >= tlo[None, :, d])
    i, j = np.nonzero(meets)
    for c in range(0, len(i), _SAT_CHUNK):
        ic, jc = i[c:c + _SAT_CHUNK], j[c:c + _SAT_CHUNK]
        clear[ic[~_separated(P[ic], YT[jc], w, eps)]] = False
    # clear of every face, so wholly outside ym or wholly inside: outside when a corner lies
    # outside ym's box, else by the winding number of a corner
    ylo, yhi = tlo.min(0), thi.max(0)
    out = np.any((P < ylo - eps) | (P > yhi + eps), axis=(1, 2))
    k = np.flatnonzero(clear & ~out)
    step = max(1, _SAT_CHUNK // len(YT))
    for c in range(0, len(k), step):
        clear[k[c:c + step]] = np.abs(winding_numbers(P[k[c:c + step], 0], YT)) < 0.25
    return clear


def _cross(u, v):
    """Cross products of vectors stored along axis 0 (3, ...)."""
    return np.stack([u[1] * v[2] - u[2] * v[1], u[2] * v[0] - u[0] * v[2], u[0] * v[1] - u[1] * v[0]])


# the 17 axes of the separating axis test of a prism and a triangle, as cross products of the
# edge vectors [prism edges ab, bc, ca, the path w, triangle edges pq, qr, rp]: the prism's cap
# and three sides, the triangle's plane, and every prism edge against every triangle edge
_AXIS_U = np.array([0, 0, 1, 2, 4, 0, 0, 0, 1, 1, 1, 2, 2, 2, 3, 3, 3])
_AXIS_V = np.array([2, 3, 3, 3, 6, 4, 5, 6, 4, 5, 6, 4, 5, 6, 4, 5, 6])


def _separated(P: np.ndarray, T: np.ndarray, w: np.ndarray, eps: float) -> np.ndarray:
    """Pair by pair, whether prism ``P[c]`` (6, 3) and triangle ``T[c]`` (3, 3) are more than
    ``eps`` apart along one of the 17 axes of the separating axis test (the 5 faces' normals
    first, which part nine pairs in ten; the 12 edge axes for the rest)."""
    n = len(P)
    Q = np.ascontiguousarray(np.concatenate([P, T], axis=1).transpose(2, 1, 0))    # (3, 9, n) corners
    ww = np.broadcast_to(np.asarray(w, dtype=np.float64).T.reshape(3, 1, -1), (3, 1, n))
    E = np.concatenate([Q[:, [1, 2, 0]] - Q[:, [0, 1, 2]], ww, Q[:, [7, 8, 6]] - Q[:, [6, 7, 8]]], axis=1)  # (3, 7, n)

    def apart(axes, Q, E):
        A = _cross(E[:, _AXIS_U[axes]], E[:, _AXIS_V[axes]])                       # (3, k, m)
        proj = A[0][None] * Q[0][:, None] + A[1][None] * Q[1][:, None] + A[2][None] * Q[2][:, None]   # (9, k, m)
        gap = np.maximum(proj[6:].min(0) - proj[:6].max(0), proj[:6].min(0) - proj[6:].max(0))   # (k, m)
        return np.any(gap > eps * np.sqrt(A[0] * A[0] + A[1] * A[1] + A[2] * A[2]), axis=0)

    out = apart(slice(0, 5), Q, E)
    rest = np.flatnonzero(~out)
    if len(rest):
        out[rest] = apart(slice(5, 17), Q[:, :, rest], E[:, :, rest])
    return out


def winding_numbers(points: np.ndarray, tris: np.ndarray) -> np.ndarray:
    """Winding numbers (n,) of the closed outward mesh ``tris`` (m, 3, 3) about ``points`` (n, 3):
    the solid angles of its triangles seen from each point over 4 pi (Van Oosterom and
    Strackee): about 1 inside, 0 outside."""
    R = np.ascontiguousarray(tris.transpose(1, 2, 0))[:, :, None, :] - points.T[None, :, :, None]  # (3, 3, n, m)
    a, b, c = R
    la, lb, lc = (np.sqrt(x[0] * x[0] + x[1] * x[1] + x[2] * x[2]) for x in (a, b, c))
    bc = _cross(b, c)
    num = a[0] * bc[0] + a[1] * bc[1] + a[2] * bc[2]

    def dot(x, y):
        return x[0] * y[0] + x[1] * y[1] + x[2] * y[2]

    den = la * lb * lc + dot(a, b) * lc + dot(a, c) * lb + dot(b, c) * la
    return np.arctan2(num, den).sum(1) / (2.0 * np.pi)


def _trim(m, box, region, margin):
    """``m`` cut to ``region`` grown by ``margin`` (mm): (manifold or None when nothing is left,
    its bounding box (lo, hi))."""
    from manifold3d import Manifold

    lo = np.maximum(box[0], region[0] - margin)
    hi = np.minimum(box[1], region[1] + margin)
    if np.any(hi - lo <= BOX_SLACK):
        return None, (lo, hi)
    if np.all(lo <= box[0]) and np.all(hi >= box[1]):
        return m, box
    cut = m ^ Manifold.cube((hi - lo).tolist()).translate(lo.tolist())
    if cut.is_empty():
        return None, (lo, hi)
    b = cut.bounding_box()
    return cut, (np.asarray(b[:3], dtype=np.float64), np.asarray(b[3:], dtype=np.float64))


def _mean_depth(inter, vol: float) -> float:
    """Mean thickness (mm) of an intersection: 2 x volume / area (exact for a thin slab)."""
    area = inter.surface_area() if vol > 0 else 0.0
    return 2.0 * vol / area if area > 0 else 0.0


def _direction(info: dict):
    """The unit's insertion direction as a unit vector, or (None, reason)."""
    d = info.get("insertion_direction")
    try:
        d = np.asarray(d, dtype=np.float64).reshape(3)
    except (TypeError, ValueError):
        return None, f"insertion_direction {d!r} is not a 3-vector"
    n = float(np.linalg.norm(d))
    if not np.isfinite(n) or n < 1e-12:
        return None, f"insertion_direction {d.tolist()} is not a direction"
    return d / n, None


def _order(info: dict, fallback: int):
    o = info.get("order", fallback)
    if isinstance(o, bool) or not isinstance(o, (int, float)):
        return None
    return o


def placement_sequence(units: dict[str, LoadedUnit]) -> list[LoadedUnit]:
    """The units in the order :func:`check_assembly` visits them: by manifest order (units
    without a numeric one last), then by id."""
    orders = {uid: _order(u.info, i) for i, (uid, u) in enumerate(units.items())}
    return sorted(units.values(), key=lambda u: (orders[u.id] is None, orders[u.id] or 0, u.id))


def check_assembly(
    units: dict[str, LoadedUnit],
    manifest: dict,
    progress: bool = False,
    only=None,
):
    """Slide each unit in along its insertion direction; it must not enter a placed neighbour.

    Parameters
    ----------
    units : {id: LoadedUnit}
        As loaded (mm) and checked by :func:`brickwork.verify.solids.check_solids`
        (which sets ``.manifold`` on valid solids).
    manifest : dict
        The manifest: ``grid`` (rows, columns, closed_u), ``design.connectors.tolerance``
        (mm), ``connectors.protrusion_mm`` (optional) and each unit's ``order`` and
        ``insertion_direction``.

    only : set of ids, optional
        Check only these units (all units still count as placed neighbours):
        :mod:`brickwork.verify.tasks` gives each worker process a contiguous run of
        :func:`placement_sequence` and joins the figures in that order.

    Lengths: the units are in mm (converted from ``length_unit`` when loaded), and the
    tolerance and protrusion the manifest records are mm whatever ``length_unit`` is.

    Returns ``(figures, failures)``; figures: units_checked, units_insertable,
    pairs_checked, samples_per_unit [min, max], worst_intersection_ratio (of the
    smaller unit's volume), worst_intersection_depth (mm, mean thickness of that
    intersection: 2 x volume / surface area), worst_intersection (description or None),
    failing ["X hits Y at s=..mm", ...].
    """
    from manifold3d import Error
    from tqdm import tqdm

    failures: list[str] = []
    failing: list[str] = []
    grid = manifest.get("grid", {})
    rows, columns = int(grid.get("rows", 0)), int(grid.get("columns", 0))
    closed_u = bool(grid.get("closed_u", False))
    tol = float(manifest["design"]["connectors"]["tolerance"])
    conn = manifest.get("connectors") or {}
    protrusion = conn.get("protrusion_mm") if isinstance(conn, dict) else None
    protrusion = float(protrusion) if isinstance(protrusion, (int, float)) else None

    cells = {(u.row, u.column): u.id for u in units.values()}
    orders = {uid: _order(u.info, i) for i, (uid, u) in enumerate(units.items())}
    sequence = placement_sequence(units)

    boxes = {}
    for u in units.values():
        if u.V is not None and len(u.V):
            boxes[u.id] = (u.V.min(0), u.V.max(0))
    # contact, not penetration: shared faces coincide up to the float32 rounding of the files
    # (in their own length unit); an intersection thinner than 16 of its steps is contact
    from brickwork.lengths import factor

    f = factor(manifest.get("length_unit", "mm")) if isinstance(manifest.get("length_unit"), str) else 1.0
    floor = 16.0 * float32_step(units_reach(units), f)

    checked = insertable = pairs_checked = swept_pairs = 0
    swept_worst = 0.0
    worst = 0.0
    worst_depth = 0.0
    worst_desc = None
    n_samples: list[int] = []
    for x in tqdm(sequence, desc="checking assembly", unit="unit", disable=not progress):
        if only is not None and x.id not in only:
            continue
        ox = orders[x.id]
        if ox is None:
            failures.append(f"assembly: {x.id}: manifest order {x.info.get('order')!r} is not a number")
            failing.append(f"{x.id} has no order")
            continue
        if x.manifold is None:
            failures.append(f"assembly: {x.id}: not checked, it is not a valid solid")
            failing.append(f"{x.id} not checked")
            continue
        d, why = _direction(x.info)
        if d is None:
            failures.append(f"assembly: {x.id}: {why}")
            failing.append(f"{x.id} has no insertion direction")
            continue
        placed = [units[b] for b in surrounding(cells, x.row, x.column, rows, columns, closed_u)
                  if orders[b] is not None and orders[b] < ox]
        checked += 1
        ok = True
        usable = []
        for y in placed:
            if y.manifold is None:
                failures.append(f"assembly: {x.id}: not checked against {y.id}, it is not a valid solid")
                failing.append(f"{x.id} not checked against {y.id}")
                ok = False
            else:
                usable.append(y)
        xlo, xhi = boxes[x.id]
        margin = max(tol, 1e-3)
        samples = insertion_samples(tol, float(np.linalg.norm(xhi - xlo)), protrusion)
        n_samples.append(len(samples))
        far = -samples[-1] * d
        x_sweep = (np.minimum(xlo, xlo + far), np.maximum(xhi, xhi + far))
        for y in usable:
            pairs_checked += 1
            ylo, yhi = boxes[y.id]
            limit = PENETRATION_REL_TOL * max(min(x.volume, y.volume), 1e-300)
            first = None     # (s, volume) of the first penetrating sample
            pair_worst = (0.0, None, 0.0, 0.0)   # (ratio, s, volume, mean depth)
            # Only the parts of X and Y that can meet on the way in take part: Y within
            # the box X sweeps through, X within the box Y sweeps through relative to X
            # (plus a margin). The intersections are unchanged, the booleans smaller.
            y_sweep = (np.minimum(ylo, ylo - far), np.maximum(yhi, yhi - far))
            xm, (xlo_t, xhi_t) = _trim(x.manifold, (xlo, xhi), y_sweep, margin)
            ym, (ylo_t, yhi_t) = _trim(y.manifold, (ylo, yhi), x_sweep, margin)
            if xm is None or ym is None:
                continue
            # The whole path at once, exactly: the region X sweeps from s = s0 to the far end
            # is X(s0) and the prisms of its faces that face the way it goes out; it must not
            # enter Y (an upper bound of the volume it would, :func:`swept_volume_in`). Only a
            # pair that fails it is sampled, for where and how deep.
            swept_pairs += 1
            sv = swept_volume_in(xm.translate((-samples[0] * d).tolist()), -(samples[-1] - samples[0]) * d, ym,
                                 floor)
            swept_worst = max(swept_worst, sv / max(min(x.volume, y.volume), 1e-300))
            for s in (samples if sv > limit else ()):
                shift = -s * d
                lo = np.maximum(xlo_t + shift, ylo_t)
                hi = np.minimum(xhi_t + shift, yhi_t)
                if np.any(hi - lo <= BOX_SLACK):
                    continue
                inter = xm.translate(shift.tolist()) ^ ym
                if inter.status() != Error.NoError:
                    failures.append(
                        f"assembly: {x.id} vs {y.id} at s={s:.4g} mm: intersection failed "
                        f"({inter.status().name})")
                    first = first or (s, float("nan"))
                    continue
                vol = max(inter.volume(), 0.0)
                ratio = vol / max(min(x.volume, y.volume), 1e-300)
                if ratio > pair_worst[0]:
                    pair_worst = (ratio, s, vol, _mean_depth(inter, vol))
                if vol > limit and first is None:
                    first = (s, vol)
            if sv > limit and first is None:
                first = (float("nan"), sv)
            if pair_worst[0] > worst:
                worst = pair_worst[0]
                worst_depth = pair_worst[3]
                worst_desc = (f"{x.id} into {y.id} at s={pair_worst[1]:.4g} mm "
                              f"({pair_worst[2]:.3g} mm^3, mean depth {pair_worst[3]:.2g} mm)")
            if first is not None and math.isnan(first[0]):       # only the swept test saw it
                ok = False
                failing.append(f"{x.id} hits {y.id} between samples")
                failures.append(
                    f"assembly: {x.id} enters {y.id} on its way in along its insertion direction "
                    f"{np.round(d, 4).tolist()} between the sampled positions: the region it sweeps "
                    f"from s={samples[0]:.4g} to {samples[-1]:.4g} mm holds up to {first[1]:.3g} mm^3 of "
                    f"{y.id} (limit {PENETRATION_REL_TOL:g} of the smaller unit)")
            elif first is not None:
                ok = False
                s, vol = first
                failing.append(f"{x.id} hits {y.id} at s={s:.4g}mm")
                failures.append(
                    f"assembly: {x.id} hits {y.id} at s={s:.4g} mm along its insertion direction "
                    f"{np.round(d, 4).tolist()}: intersection {vol:.3g} mm^3 "
                    f"(worst {pair_worst[2]:.3g} mm^3 = {pair_worst[0]:.2e} of the smaller unit, "
                    f"mean depth {pair_worst[3]:.2g} mm, at s={pair_worst[1]:.4g} mm; "
                    f"limit {PENETRATION_REL_TOL:g} of the smaller unit)"
                )
        if ok:
            insertable += 1
    figures = {
        "units_checked": checked,
        "units_insertable": insertable,
        "pairs_checked": pairs_checked,
        "samples_per_unit": [min(n_samples), max(n_samples)] if n_samples else None,
        "worst_intersection_ratio": worst,
        "worst_intersection_depth": worst_depth,
        "worst_intersection": worst_desc,
        "swept_pairs": swept_pairs,
        "worst_swept_ratio": swept_worst,
        "failing": failing,
    }
    return figures, failures


__all__ = ["check_assembly", "insertion_samples", "placement_sequence", "surrounding", "swept_volume_in"]
