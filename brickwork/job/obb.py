"""The minimum-volume oriented box of a point set, as trimesh computes it, without trimesh.

:func:`oriented_bounds` returns the same ``(to_origin (4, 4), extents (3,))`` as
``trimesh.bounds.oriented_bounds(points)`` of trimesh 5.2.4 (the version pinned in
pyproject.toml), bit for bit: it is that function and the parts of
``trimesh.convex.convex_hull`` and ``trimesh.Trimesh`` it relies on, ported
operation for operation (the same numpy calls on the same arrays, in the same
order), minus the ``Trimesh`` object around the hull (its caches, hashing and
checks cost more than the box itself) and minus importing trimesh. The print
orientation of every unit goes through it, so this is most of the "orientation"
stage of the plates.

The port covers the common case only: a full-dimensional hull whose faces all
have an area, no two hull vertices within trimesh's merge distance, and a
watertight, consistently wound, outward hull after the centroid test. In that case
``Trimesh(..., process=True)`` and ``fix_normals`` change nothing, which is what
makes the port exact. Whenever one of these does not hold (or qhull fails), the
call goes to trimesh itself, so the result is trimesh's in every case.
``tests/job/test_obb.py`` compares the two on units and on awkward point sets.

trimesh is MIT-licensed (Copyright (c) 2023 Michael Dawson-Haggerty).
"""

from __future__ import annotations

import numpy as np

_TOL_ZERO = float(np.finfo(np.float64).resolution * 100)   # trimesh.util.TOL_ZERO
_TOL_MERGE = 1e-8                                          # trimesh.util.TOL_MERGE
_MERGE_DIGITS = 8                                          # decimal_to_digits(tol.merge = 1e-8)
_QHULL_OPTIONS = "QbB Pp Qt"                               # str(trimesh.convex.QHULL_DEFAULT)


class _Fallback(Exception):
    """The fast path cannot vouch for trimesh's result: ask trimesh."""


def oriented_bounds(points) -> tuple[np.ndarray, np.ndarray]:
    """``trimesh.bounds.oriented_bounds(points)`` for (n, 3) points (ordered extents, 4 x 4 transform)."""
    points = np.asarray(points, dtype=np.float64)
    try:
        vertices, faces, normals = _hull(points)
        return _oriented_bounds(vertices, faces, normals)
    except Exception:  # _Fallback, or qhull failing: trimesh recovers (or raises) as it always did
        pass
    import trimesh

    return trimesh.bounds.oriented_bounds(points)


def oriented_bounds_2D(points, qhull_options: str = "QbB"):
    """``trimesh.bounds.oriented_bounds_2D``: the smallest rectangle around (n, 2) points."""
    from scipy.spatial import ConvexHull

    convex = ConvexHull(points, qhull_options=qhull_options)
    hull_edges = convex.points[convex.simplices]
    hull_points = convex.points[convex.vertices]
    edge_vectors = hull_edges[:, 1] - hull_edges[:, 0]
    edge_norm = np.sqrt(np.dot(edge_vectors**2, [1, 1]))
    edge_nonzero = edge_norm > 1e-10
    edge_vectors = edge_vectors[edge_nonzero] / edge_norm[edge_nonzero].reshape((-1, 1))
    perp_vectors = np.fliplr(edge_vectors) * [-1.0, 1.0]
    x = np.dot(edge_vectors, hull_points.T)
    y = np.dot(perp_vectors, hull_points.T)
    bounds = np.column_stack((x.min(axis=1), y.min(axis=1), x.max(axis=1), y.max(axis=1)))
    extents = np.diff(bounds.reshape((-1, 2, 2)), axis=1).reshape((-1, 2))
    area = np.prod(extents, axis=1)
    area_min = area.argmin()
    rectangle = extents[area_min]
    offset = -bounds[area_min][:2] - (rectangle * 0.5)
    theta = np.arctan2(*edge_vectors[area_min][::-1])
    transform = _planar_matrix(offset, theta)
    if rectangle[1] > rectangle[0]:
        transform = np.dot(_FLIP, transform)
        rectangle = rectangle[::-1]
    return transform, rectangle


# -- trimesh.convex.convex_hull(points, repair=True), and the checks that Trimesh would change nothing


def _hull(points):
    from scipy.spatial import ConvexHull

    if points.ndim != 2 or points.shape[1] != 3:
        raise _Fallback
    hull = ConvexHull(points, qhull_options=_QHULL_OPTIONS)
    vid = np.sort(hull.vertices)
    mask = np.zeros(len(hull.points), dtype=np.int64)
    mask[vid] = np.arange(len(vid))
    faces = mask[hull.simplices].copy()
    vertices = hull.points[vid].copy()

    tri = vertices[faces]
    vectors = tri[:, 1:, :] - tri[:, :2, :]
    crosses = np.cross(vectors[:, 0], vectors[:, 1])
    norm = np.sqrt(np.dot(crosses * crosses, [1.0] * crosses.shape[1]))
    valid = norm > _TOL_ZERO
    if not valid.all():           # trimesh drops the zero-area faces (and then merges vertices)
        raise _Fallback
    norm[valid] **= -1
    normals = (crosses * norm.reshape((-1, 1)))[valid]
    faces = faces[valid]
    crosses = crosses[valid]
    triangles_area = np.sqrt((crosses**2).sum(axis=1)) / 2.0
    triangles_center = vertices[faces].mean(axis=1)
    try:
        centroid = np.average(triangles_center, weights=triangles_area, axis=0)
    except ZeroDivisionError:
        raise _Fallback from None
    test_vector = triangles_center - centroid
    backwards = np.dot(normals * test_vector, [1.0] * normals.shape[1]) < 0.0
    faces[backwards] = np.fliplr(faces[backwards])
    normals[backwards] *= -1.0

    # Trimesh(process=True): nothing to merge at tol.merge
    stacked = (vertices * (10**_MERGE_DIGITS)).round().astype(np.int64)
    rows = stacked[np.lexsort((stacked[:, 2], stacked[:, 1], stacked[:, 0]))]
    if np.any(np.all(rows[1:] == rows[:-1], axis=1)):
        raise _Fallback
    # fix_normals(multibody=False): watertight and consistently wound, so no fix_winding ...
    edges = faces[:, [0, 1, 1, 2, 2, 0]].reshape((-1, 2))
    order = np.lexsort((edges[:, 1], edges[:, 0]))
    directed = edges[order]
    if np.any(np.all(directed[1:] == directed[:-1], axis=1)):
        raise _Fallback                           # an edge used twice in one direction
    key = np.sort(edges, axis=1)
    srt = key[np.lexsort((key[:, 1], key[:, 0]))]
    if len(srt) % 2 or not (np.all(srt[0::2] == srt[1::2]) and
                            (len(srt) < 4 or np.all(np.any(srt[2::2] != srt[1:-1:2], axis=1)))):
        raise _Fallback                           # not every edge shared by exactly two faces
    # ... and outward (positive volume), so no invert
    # (6 x the volume: each face's cross product, turned outward, dotted with a point of its plane)
    sign = np.where(backwards, -1.0, 1.0)
    volume6 = float(np.sum(np.einsum("ij,ij->i", crosses, tri[:, 0]) * sign))
    scale = float(np.ptp(vertices, axis=0).max())
    if not volume6 > 1e-9 * scale**3:
        raise _Fallback
    # the face_normals setter keeps the hull's normals when its first faces agree with them
    check, first = _normals_check(vertices[faces[:20]]), normals[:20]
    if not np.all(np.abs(check - first) <= 1e-8 + 1e-5 * np.abs(first)):     # np.allclose, NaN fails
        raise _Fallback
    return vertices, faces, normals


def _normals_check(tri):
    vectors = tri[:, 1:, :] - tri[:, :2, :]
    crosses = np.cross(vectors[:, 0], vectors[:, 1])
    norm = np.sqrt(np.dot(crosses * crosses, [1.0] * crosses.shape[1]))
    valid = norm > _TOL_ZERO
    norm[valid] **= -1
    out = np.zeros((len(valid), 3))
    out[valid] = (crosses * norm.reshape((-1, 1)))[valid]
    return out


def _face_adjacency(faces):
    """``Trimesh.face_adjacency`` and ``face_adjacency_edges`` (trimesh.graph.face_adjacency)."""
    edges = faces[:, [0, 1, 1, 2, 2, 0]].reshape((-1, 2))
    edges_face = np.tile(np.arange(len(faces)), (3, 1)).T.reshape(-1)
    edges = np.sort(edges, axis=1)
    edge_groups = _group_rows_2(edges)
    adjacency = edges_face[edge_groups]
    nondegenerate = adjacency[:, 0] != adjacency[:, 1]
    adjacency = adjacency[nondegenerate]
    adjacency.sort(axis=1)
    adjacency_edges = edges[edge_groups[:, 0][nondegenerate]]
    return adjacency, adjacency_edges


def _hashable_rows(as_int):
    """trimesh.grouping.hashable_rows of an (n, k <= 4) int64 array."""
    precision = int(np.floor(64 / as_int.shape[1]))
    d_min, d_max = as_int.min(), as_int.max()
    threshold = (2 ** (precision - 1)) - 1
    if d_max < threshold and d_min > -threshold:
        hashable = np.zeros(len(as_int), dtype=np.uint64)
        bitbang = (as_int.T + (threshold + 1)).astype(np.uint64)
        for offset, column in enumerate(bitbang):
            np.bitwise_xor(hashable, column << (offset * precision), out=hashable)
        return hashable
    dtype = np.dtype((np.void, as_int.dtype.itemsize * as_int.shape[1]))
    return np.ascontiguousarray(as_int).view(dtype).reshape(-1)


def _group_rows_2(data):
    """trimesh.grouping.group_rows(data, require_count=2) of int64 rows."""
    hashable = _hashable_rows(data)
    order = hashable.argsort()
    hashable = hashable[order]
    dupe = hashable[1:] != hashable[:-1]
    dupe_idx = np.append(0, np.nonzero(dupe)[0] + 1)
    start_ok = np.diff(np.concatenate((dupe_idx, [len(hashable)]))) == 2
    groups = np.tile(dupe_idx[start_ok].reshape((-1, 1)), 2) + np.arange(2)
    return order[groups]


# -- trimesh.bounds.oriented_bounds (points, angle_digits=1, ordered=True, normal=None)


def _oriented_bounds(vertices, faces, hull_normals):
    hull_adjacency, hull_edge = _face_adjacency(faces)
    hull_adj = hull_adjacency.T

    spherical_coords = _vector_to_spherical(_vector_hemisphere(hull_normals))
    spherical_unique = _unique_rows_digits(spherical_coords, 1)
    directions = spherical_coords[spherical_unique]
    normals = _spherical_to_vector(directions)

    # trimesh's loop over the directions, run only on those that can hold the smallest box
    min_2D = None
    min_volume = np.inf
    for d in _contenders(vertices, hull_normals, hull_adj, hull_edge, normals, directions):
        normal, to_2D = normals[d], _spherical_matrix(*directions[d]).T
        side = np.dot(hull_normals, normal) > -1e-10
        if not side.any():
            continue
        edges = hull_edge[np.bitwise_xor(*side[hull_adj])]
        projected = np.dot(to_2D[:3, :3], vertices.T).T[:, :3]
        edge_vert = projected[:, :2][edges]
        edge_vectors = edge_vert[:, 1, :] - edge_vert[:, 0, :]
        edge_norm = np.sqrt(np.dot(edge_vectors**2, [1, 1]))
        edge_nonzero = edge_norm > 1e-10
        edge_vectors = edge_vectors[edge_nonzero] / edge_norm[edge_nonzero].reshape((-1, 1))
        perp_vectors = np.fliplr(edge_vectors) * [-1.0, 1.0]
        x = np.dot(edge_vectors, edge_vert[:, 0, :2].T)
        y = np.dot(perp_vectors, edge_vert[:, 0, :2].T)
        area = ((x.max(axis=1) - x.min(axis=1)) * (y.max(axis=1) - y.min(axis=1))).min()
        volume = area * np.ptp(projected[:, 2])
        if volume < min_volume:
            min_volume = volume
            min_2D = to_2D
    if min_2D is None:
        raise _Fallback

    vert_ones = np.column_stack((vertices, np.ones(len(vertices)))).T
    projected = np.dot(min_2D, vert_ones).T[:, :3]
    height = np.ptp(projected[:, 2])
    rotation_2D, box = oriented_bounds_2D(projected[:, :2])
    min_extents = np.append(box, height)
    rotation_2D[:2, 2] = 0.0
    rotation_Z = np.eye(4)
    rotation_Z[:2, 3] = rotation_2D[:2, 2]
    rotation_Z[:2, :2] = rotation_2D[:2, :2]
    to_origin = np.dot(rotation_Z, min_2D)

    transformed = _transform_points(vertices, to_origin)
    box_center = transformed.min(axis=0) + np.ptp(transformed, axis=0) * 0.5
    to_origin[:3, 3] = -box_center

    order = min_extents.argsort()
    flip = np.eye(4)
    flip[:3, :3] = -np.eye(3)[order]
    if not np.isclose(np.linalg.det(flip[:3, :3]), 1.0):
        flip[:3, :3] = np.dot(flip[:3, :3], -np.eye(3))
    to_origin = np.dot(flip, to_origin)
    min_extents = min_extents[order]
    return to_origin, min_extents


_NEAR_TIE = 1e-6         # relative: directions whose box is this close to the smallest are checked exactly
_BLOCK = 1 << 22         # most elements of a (directions, edges, edges) array; past that, the loop alone


def _contenders(vertices, hull_normals, hull_adj, hull_edge, normals, directions) -> list[int]:
    """Indices (ascending) of the directions trimesh's loop must visit to find its box.

    trimesh keeps the first direction of smallest box volume. The volumes of all the
    directions are computed here at once (the same formulas as the loop, batched, so
    they may differ from the loop's in the last bits); only the directions within
    :data:`_NEAR_TIE` of the smallest, and those whose silhouette the batch cannot
    decide as the loop does (a face or an edge within rounding of the loop's
    thresholds), go back to the exact loop. The winner is among them, and it comes
    first among them, so the loop over them picks it as the loop over all would.
    """
    D = len(directions)
    everything = list(range(D))
    if D <= 2:
        return everything
    cmax = float(np.abs(vertices).max())
    # the loop's thresholds, and how far the batch's rounding can move a value from the loop's
    s_band, n_band = 1e-12, 1e-14 * (cmax + 1.0)
    # the rotations to_2D[:3, :3] = spherical_matrix(theta, phi).T[:3, :3], all at once
    theta, phi = directions.T
    st, ct, sp, cp = np.sin(theta), np.cos(theta), np.sin(phi), np.cos(phi)
    R = np.empty((D, 3, 3))
    R[:, 0, 0], R[:, 1, 0], R[:, 2, 0] = cp * ct, -st, sp * ct
    R[:, 0, 1], R[:, 1, 1], R[:, 2, 1] = cp * st, ct, sp * st
    R[:, 0, 2], R[:, 1, 2], R[:, 2, 2] = -sp, 0.0, cp
    S = hull_normals @ np.asarray(normals).T                     # (F, D)
    side = S > -1e-10
    unsure = (np.abs(S + 1e-10) < s_band).any(axis=0)
    live = side.any(axis=0)                                      # the loop skips the others
    sil = (side[hull_adj[0]] ^ side[hull_adj[1]]).T              # (D, A) silhouette edges
    P = np.einsum("dij,nj->dni", R, vertices)                    # (D, N, 3)
    height = P[:, :, 2].max(axis=1) - P[:, :, 2].min(axis=1)
    # each direction's silhouette edges, gathered to the front (padded with its first one,
    # which changes no maximum or minimum)
    count = sil.sum(axis=1)
    K = int(count.max())
    if K == 0 or D * K * K > _BLOCK:
        return everything
    eidx = np.argsort(~sil, axis=1, kind="stable")[:, :K]
    eidx = np.where(np.arange(K) < count[:, None], eidx, eidx[:, :1])
    P2 = P[:, :, :2]
    E0 = np.take_along_axis(P2, hull_edge[eidx, 0][..., None], axis=1)     # (D, K, 2)
    ev = np.take_along_axis(P2, hull_edge[eidx, 1][..., None], axis=1) - E0
    norm = np.sqrt((ev**2).sum(axis=2))
    unsure |= (np.abs(norm - 1e-10) < n_band).any(axis=1)
    rows = norm > 1e-10                                          # the loop's unit edge directions
    unsure |= live & ((count == 0) | ~rows.any(axis=1))          # the loop has no rectangle there
    u = ev / np.where(rows, norm, 1.0)[..., None]
    perp = np.stack([-u[..., 1], u[..., 0]], axis=2)
    E0t = E0.transpose(0, 2, 1)
    x, y = u @ E0t, perp @ E0t                                   # (D, K, K): row edge, column point
    w = x.max(axis=2) - x.min(axis=2)
    h = y.max(axis=2) - y.min(axis=2)
    area = np.where(rows, w * h, np.inf).min(axis=1)
    volume = area * height
    sure = live & ~unsure
    if not np.isfinite(volume[sure]).all() or not sure.any():
        return everything
    extent = float(height[sure].min())
    if not extent > 0.0 or cmax / extent > 1e6:                  # the batch's rounding could matter
        return everything
    smallest = float(volume[sure].min())
    keep = unsure | (live & (volume <= smallest * (1.0 + _NEAR_TIE)))
    return [int(d) for d in np.nonzero(keep)[0]]


def _unitize_valid(vectors):
    norm = np.sqrt(np.dot(vectors * vectors, [1.0] * vectors.shape[1]))
    valid = norm > _TOL_ZERO
    norm[valid] **= -1
    unit = vectors * norm.reshape((-1, 1))
    return unit[valid], valid


def _vector_hemisphere(vectors):
    vectors = np.asanyarray(vectors, dtype=np.float64)
    negative = vectors < -_TOL_ZERO
    zero = np.logical_not(np.logical_or(negative, vectors > _TOL_ZERO))
    signs = np.ones(len(vectors), dtype=np.float64)
    signs[negative[:, 2]] = -1.0
    signs[np.logical_and(zero[:, 2], negative[:, 1])] = -1.0
    signs[np.logical_and(np.logical_and(zero[:, 2], zero[:, 1]), negative[:, 0])] = -1.0
    return vectors * signs.reshape((-1, 1))


def _vector_to_spherical(cartesian):
    unit, valid = _unitize_valid(cartesian)
    unit[np.abs(unit) < _TOL_MERGE] = 0.0
    x, y, z = unit.T
    spherical = np.zeros((len(cartesian), 2), dtype=np.float64)
    spherical[valid] = np.column_stack((np.arctan2(y, x), np.arccos(z)))
    return spherical


def _spherical_to_vector(spherical):
    theta, phi = spherical.T
    st, ct = np.sin(theta), np.cos(theta)
    sp, cp = np.sin(phi), np.cos(phi)
    return np.column_stack((ct * sp, st * sp, cp))


def _unique_rows_digits(data, digits):
    """trimesh.grouping.unique_rows(data, digits)[0] of float rows."""
    as_int = np.round((data * 10**digits) - 1e-6).astype(np.int64)
    return np.unique(_hashable_rows(as_int), return_index=True, return_inverse=True)[1]


def _spherical_matrix(theta, phi):
    """trimesh.transformations.spherical_matrix = euler_matrix(0.0, phi, theta, "sxyz")."""
    ai, aj, ak = 0.0, phi, theta
    M = np.eye(4)
    si, sj, sk = np.sin(ai), np.sin(aj), np.sin(ak)
    ci, cj, ck = np.cos(ai), np.cos(aj), np.cos(ak)
    cc, cs = ci * ck, ci * sk
    sc, ss = si * ck, si * sk
    M[0, 0] = cj * ck
    M[0, 1] = sj * sc - cs
    M[0, 2] = sj * cc + ss
    M[1, 0] = cj * sk
    M[1, 1] = sj * ss + cc
    M[1, 2] = sj * cs - sc
    M[2, 0] = -sj
    M[2, 1] = cj * si
    M[2, 2] = cj * ci
    return M


def _planar_matrix(offset, theta):
    offset = np.asanyarray(offset, dtype=np.float64)
    theta = float(theta)
    if not np.isfinite(theta):
        raise ValueError("theta must be finite angle!")
    T = np.eye(3, dtype=np.float64)
    s = np.sin(theta)
    c = np.cos(theta)
    T[0, :2] = [c, s]
    T[1, :2] = [-s, c]
    T[:2, 2] = offset
    return T


_FLIP = _planar_matrix([0.0, 0.0], np.pi / 2)   # trimesh.bounds._flip
_FLIP.flags.writeable = False


def _transform_points(points, matrix):
    points = np.asanyarray(points, dtype=np.float64)
    if len(points) == 0:
        return points.copy()
    matrix = np.asanyarray(matrix, dtype=np.float64)
    count, dim = points.shape
    if np.abs(matrix - np.eye(4)[: dim + 1, : dim + 1]).max() < 1e-8:
        return np.ascontiguousarray(points.copy())
    stack = np.column_stack((points, np.ones(count)))
    return np.dot(matrix, stack.T).T[:, :dim]


__all__ = ["oriented_bounds", "oriented_bounds_2D"]
