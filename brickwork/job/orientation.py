"""Print orientation of one unit, by printer technology (all lengths mm).

* ``powder`` and ``resin``: the unit may turn freely, so it goes into the
  smallest box that holds it (trimesh's minimum-volume oriented box, or the
  axis-aligned / principal-axes box when one is as small), turned onto the bed
  axes in whichever of the 6 axis permutations fits with the most room; among
  those, powder prefers the lowest height (fewer layers, flat layers pack
  well), resin the smallest footprint (more units per plate).
* ``fdm`` and ``concrete`` (extrusion): the unit rests on a face of its convex
  hull. A face is *flat enough* when triangles pointing straight down (within
  ``FLAT_DEGREES``) and lying within ``CONTACT_MM`` of the bed cover at least
  ``MIN_CONTACT_FRACTION`` of the footprint (the smallest rectangle around
  the unit's plan in that position). Of the flat faces whose
  orientation fits the bed and whose contact is at least ``STABLE_CONTACT`` of
  the largest such contact (a stable base: a slab lies on its front or back,
  not on an edge), the one with the least overhang (downward area steeper than
  ``OVERHANG_DEGREES`` from vertical, off the bed) wins; ties go to the larger
  contact, then the lower height. The unit is then turned about the
  vertical to its smallest footprint rectangle.

The result maps the unit's own coordinates ``p`` (mm) to the bed as
``R @ p + offset``, with the box of the turned unit starting at the origin.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

FLAT_DEGREES = 2.0          # a contact triangle's normal is within this of straight down
CONTACT_MM = 0.1            # ... and it lies within this of the bed (under a first layer)
MIN_CONTACT_FRACTION = 0.3  # of the footprint area, for a face to be flat enough to print on
STABLE_CONTACT = 0.5        # of the largest flat contact: smaller bases stand a unit on its edge
OVERHANG_DEGREES = 45.0     # downward faces steeper than this from vertical need support
MAX_REST_CANDIDATES = 16    # largest convex-hull faces tried as resting faces
_SAME = 1e-9                # relative tolerance when comparing box volumes and areas

FREE_TECHNOLOGIES = ("powder", "resin")
RESTING_TECHNOLOGIES = ("fdm", "concrete")


@dataclass(frozen=True)
class Orientation:
    """How one unit lies on the bed.

    rotation : (3, 3) float, proper rotation (det +1)
    offset : (3,) float, mm; ``rotation @ p + offset`` has its box minimum at 0
    extents : (3,) float, mm; the box of the turned unit along bed x, y, z
    margin : float, mm; min(bed - extents), negative when it does not fit
    method : "min-box" or "resting-face"
    face : str or None; which face of the unit is down ("front", "back", "left", ...)
    why : str; one sentence for the manifest
    contact_fraction, overhang_area : floats (resting-face only; 0 otherwise)
    """

    rotation: np.ndarray
    offset: np.ndarray
    extents: np.ndarray
    margin: float
    method: str
    face: str | None
    why: str
    contact_fraction: float = 0.0
    overhang_area: float = 0.0

    @property
    def fits(self) -> bool:
        return self.margin >= 0.0


def _proper(R: np.ndarray) -> np.ndarray:
    """R with its last row negated when det(R) < 0 (a mirror is not a rotation)."""
    R = np.array(R, dtype=np.float64)
    if np.linalg.det(R) < 0:
        R[2] = -R[2]
    return R


def axis_permutations() -> list[np.ndarray]:
    """The 6 proper rotations that permute the coordinate axes (x, y, z), identity first."""
    out = []
    for perm in ((0, 1, 2), (1, 0, 2), (0, 2, 1), (2, 1, 0), (1, 2, 0), (2, 0, 1)):
        out.append(_proper(np.eye(3)[list(perm)]))
    return out


_PERMS = axis_permutations()


def base_rotations(V: np.ndarray) -> list[tuple[str, np.ndarray]]:
    """Candidate rotations whose axes bound ``V`` tightly: axis-aligned, principal axes, min-volume box."""
    out = [("axis-aligned", np.eye(3))]
    centred = V - V.mean(axis=0)
    try:
        _, _, axes = np.linalg.svd(centred, full_matrices=False)
        out.append(("principal-axes", _proper(axes)))
    except np.linalg.LinAlgError:
        pass
    try:
        import trimesh

        to_origin, _ = trimesh.bounds.oriented_bounds(V)
        out.append(("min-volume", _proper(np.asarray(to_origin)[:3, :3])))
    except Exception as exc:  # qhull on a flat or degenerate point set: keep the other boxes
        if "Qhull" not in type(exc).__name__ and "qhull" not in str(exc).lower():
            raise
    return out


def _box(V: np.ndarray, R: np.ndarray):
    P = V @ R.T
    lo = P.min(axis=0)
    return P.max(axis=0) - lo, -lo


def _result(V, R, bed, method, face, why, **kw) -> Orientation:
    ext, off = _box(V, R)
    return Orientation(rotation=R, offset=off, extents=ext, margin=float(np.min(bed - ext)), method=method,
                       face=face, why=why, **kw)


def orient_free(V: np.ndarray, bed, technology: str = "powder") -> Orientation:
    """Smallest box, turned onto the bed axes (powder and resin). ``V`` (n, 3) mm."""
    bed = np.asarray(bed, dtype=np.float64)
    cands = []
    for name, R0 in base_rotations(V):
        ext0, _ = _box(V, R0)
        vol = float(np.prod(ext0))
        for P in _PERMS:
            ext = np.abs(P) @ ext0
            cands.append((name, vol, P @ R0, ext, float(np.min(bed - ext))))
    vmin = min(c[1] for c in cands)
    fitting = [c for c in cands if c[4] >= 0]

    def objective(c):
        ext = c[3]
        if technology == "resin":
            return (round(ext[0] * ext[1], 6), round(ext[2], 6))
        return (round(ext[2], 6), round(ext[0] * ext[1], 6))

    if fitting:
        # the smallest box that fits (boxes within _SAME of each other are equal: the first kind wins)
        vfit = min(c[1] for c in fitting)
        same = [c for c in fitting if c[1] <= vfit * (1 + 1e-6)]
        kind = same[0][0]
        best = min((c for c in same if c[0] == kind), key=objective)
        why = (f"turned freely ({technology}): the {best[0]} box {_dims(best[3])} mm, "
               + ("the smallest that holds the unit" if vfit <= vmin * (1 + 1e-6) else
                  "the smallest box that fits the bed")
               + (", with the smallest footprint" if technology == "resin" else ", lying as low as it can"))
    else:
        best = max(cands, key=lambda c: (round(c[4], 9), -c[1]))
        why = f"does not fit the bed in any orientation tried; the best box is {_dims(best[3])} mm"
    return _result(V, best[2], bed, "min-box", None, why)


def _dims(ext) -> str:
    return " x ".join(f"{x:.1f}" for x in ext)


def _rotation_to_down(n: np.ndarray) -> np.ndarray:
    """A rotation taking the unit vector ``n`` to (0, 0, -1) (Rodrigues; deterministic axis)."""
    n = n / np.linalg.norm(n)
    down = np.array([0.0, 0.0, -1.0])
    c = float(n @ down)
    if c > 1 - 1e-12:
        return np.eye(3)
    if c < -1 + 1e-12:  # n points up: half a turn about x
        return np.diag([1.0, -1.0, -1.0])
    axis = np.cross(n, down)
    s = np.linalg.norm(axis)
    k = axis / s
    K = np.array([[0, -k[2], k[1]], [k[2], 0, -k[0]], [-k[1], k[0], 0]])
    return np.eye(3) + s * K + (1 - c) * (K @ K)


def _hull_faces(V: np.ndarray):
    """Outward normals and areas of the convex hull's planar faces (coplanar facets merged)."""
    from scipy.spatial import ConvexHull

    hull = ConvexHull(V)
    normals = hull.equations[:, :3]
    tri = V[hull.simplices]
    areas = 0.5 * np.linalg.norm(np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0]), axis=1)
    key = np.round(normals, 6)
    uniq, inv = np.unique(key, axis=0, return_inverse=True)
    inv = inv.reshape(-1)
    area = np.bincount(inv, weights=areas)
    # a merged face's normal: the area-weighted mean of its facets' normals
    mean = np.zeros((len(uniq), 3))
    np.add.at(mean, inv, normals * areas[:, None])
    mean /= np.maximum(np.linalg.norm(mean, axis=1, keepdims=True), 1e-300)
    order = np.lexsort((uniq[:, 2], uniq[:, 1], uniq[:, 0], -np.round(area, 6)))
    return mean[order], area[order]


def _footprint_rotation(P2: np.ndarray) -> tuple[np.ndarray, float]:
    """Rotation about z (3, 3) that aligns the smallest rectangle around 2D points with x, y; its area."""
    import trimesh

    try:
        T, rect = trimesh.bounds.oriented_bounds_2D(P2)
    except Exception as exc:  # qhull on collinear points
        if "qhull" not in str(exc).lower() and "Qhull" not in type(exc).__name__:
            raise
        return np.eye(3), float(np.prod(np.ptp(P2, axis=0)))
    Rz = np.eye(3)
    Rz[:2, :2] = np.asarray(T)[:2, :2]
    return _proper(Rz), float(np.prod(rect))


def orient_resting(V: np.ndarray, F: np.ndarray, bed, frame: dict | None = None,
                   technology: str = "fdm") -> Orientation:
    """Rest the unit on its flattest face with the least overhang (FDM, concrete extrusion).

    Parameters
    ----------
    V : (n, 3) float, mm
    F : (m, 3) int, outward triangles
    bed : (3,) mm
    frame : dict name -> (3,) outward unit direction of the unit's faces ("front", "back",
        "left", "right", "bottom", "top"), in the same frame as V; names the resting face.
    """
    bed = np.asarray(bed, dtype=np.float64)
    tri = V[F]
    fn = np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0])
    dbl = np.linalg.norm(fn, axis=1)
    area = 0.5 * dbl
    fn = fn / np.maximum(dbl, 1e-300)[:, None]
    cen = tri.mean(axis=1)
    normals, _ = _hull_faces(V)
    cos_flat = np.cos(np.radians(FLAT_DEGREES))
    sin_over = np.sin(np.radians(OVERHANG_DEGREES))
    cands = []
    # the largest hull faces, and the hull face nearest each of the unit's own faces: a
    # curved face's hull is many small faces, which can all rank below the largest few
    # (more hull faces on a unit's back, e.g. around its pocket, pushed a unit's flat
    # bottom out of the first ones, and it was stood on a worse face)
    ks = list(range(min(len(normals), MAX_REST_CANDIDATES)))
    for name in sorted(frame or {}):
        k = int(np.argmax(normals @ np.asarray(frame[name], dtype=np.float64)))
        if k not in ks:
            ks.append(k)
    for k in ks:
        n = normals[k]
        R = _rotation_to_down(n)
        z = cen @ R[2]
        z0 = float((V @ R[2]).min())
        nz = fn @ R[2]
        on_bed = z - z0 <= CONTACT_MM
        contact = float(area[on_bed & (nz <= -cos_flat)].sum())
        overhang = float(area[~on_bed & (nz < -sin_over)].sum())
        P = V @ R.T
        Rz, foot = _footprint_rotation(P[:, :2])
        R2 = Rz @ R
        ext, _ = _box(V, R2)
        if ext[0] > bed[0] or ext[1] > bed[1]:   # a quarter turn may fit where the first did not
            Q = np.array([[0.0, -1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, 1.0]])
            ext_q, _ = _box(V, Q @ R2)
            if np.min(bed - ext_q) > np.min(bed - ext):
                R2, ext = Q @ R2, ext_q
        margin = float(np.min(bed - ext))
        cands.append({"k": k, "n": n, "R": R2, "ext": ext, "margin": margin, "contact": contact,
                      "fraction": contact / max(foot, 1e-300), "overhang": overhang})
    flat = [c for c in cands if c["fraction"] >= MIN_CONTACT_FRACTION]
    flat_fit = [c for c in flat if c["margin"] >= 0]
    if flat_fit:
        biggest = max(c["contact"] for c in flat_fit)
        flat_fit = [c for c in flat_fit if c["contact"] >= STABLE_CONTACT * biggest]
    pool = flat_fit or flat or cands
    scale = max(float(area.sum()), 1e-300)

    def key(c):
        return (round(c["overhang"] / scale, 6), -round(c["fraction"], 3), round(c["ext"][2], 6), c["k"])

    if flat_fit:
        best = min(pool, key=key)
    elif flat:
        best = max(pool, key=lambda c: (round(c["margin"], 9), -c["k"]))
    else:
        fit = [c for c in cands if c["margin"] >= 0]
        best = max(fit or cands, key=lambda c: (round(c["fraction"], 3), round(c["margin"], 9), -c["k"]))
    face = face_name(best["n"], frame)
    pct = 100.0 * best["fraction"]
    if best in flat_fit:
        why = (f"rests on its {face} face: flat (triangles within {FLAT_DEGREES:g} deg of level cover "
               f"{pct:.0f} % of the footprint), {best['overhang']:.0f} mm^2 overhang steeper than "
               f"{OVERHANG_DEGREES:g} deg, the least of {len(flat_fit)} flat face(s) that fit the bed with at "
               f"least {STABLE_CONTACT:.0%} of the largest contact")
    elif flat:
        why = f"rests on its {face} face, the flat face that comes closest to fitting the bed"
    else:
        why = (f"no face is flat enough ({MIN_CONTACT_FRACTION:.0%} of the footprint within "
               f"{FLAT_DEGREES:g} deg): rests on its {face} face, the largest contact ({pct:.0f} %); "
               "print it with a brim or supports")
    return _result(V, best["R"], bed, "resting-face", face, why, contact_fraction=best["fraction"],
                   overhang_area=best["overhang"])


def face_name(n: np.ndarray, frame: dict | None) -> str:
    """Name of the unit face whose outward direction is closest to ``n``; "hull face" without a frame."""
    if not frame:
        return "hull face"
    names = sorted(frame)
    dots = [float(np.dot(n, np.asarray(frame[k], dtype=np.float64))) for k in names]
    return names[int(np.argmax(dots))]


def orient(V: np.ndarray, F: np.ndarray, printer, frame: dict | None = None) -> Orientation:
    """Print orientation of a unit (``V`` mm) on ``printer`` (a PrinterSpec), by its technology."""
    V = np.asarray(V, dtype=np.float64)
    if printer.technology in RESTING_TECHNOLOGIES:
        return orient_resting(V, np.asarray(F, dtype=np.int64), printer.bed, frame, printer.technology)
    return orient_free(V, printer.bed, printer.technology)


def unit_frame(model, row: int, col: int) -> dict:
    """Outward directions of a unit's faces at its cell centre (for naming the resting face)."""
    g = model.grid
    u = 0.5 * (float(g.u[col]) + float(g.u[col + 1]))
    v = 0.5 * (float(g.v[row]) + float(g.v[row + 1]))
    _, su, sv, n = model.surface.frame(np.array(u), np.array(v))
    su = su / max(np.linalg.norm(su), 1e-300)
    sv = sv / max(np.linalg.norm(sv), 1e-300)
    sign = model.sign
    return {"front": -sign * n, "back": sign * n, "left": -su, "right": su, "bottom": -sv, "top": sv}
