"""Build one unit: body + tabs - swept notches - pocket - label, checked and rounded for STL.

Every unit is computed from its grid indices and the model alone, so the
result is the same whichever process builds it and in whatever order.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from manifold3d import CrossSection, FillRule, Manifold, Mesh64, OpType

from ..errors import DesignError, GeometryError
from ..export.stl import merge_points
from ..lengths import factor
from ..surfaces.base import row_norms
from ..typology import typology, unit_id
from ..verify.solids import edge_defects
from .block import A_MAX, A_MIN, B_MAX, B_MIN, C_MAX, block_mesh, cross, signed_volume
from .connectors import (insertion_direction, joint, joints, notch_lattice, notch_pieces, protrusion,
                         tab_root)
from .label import engraved_block, fit_label
from .void import pocket_lattice, pocket_region


TAB_FOLD = "in"    # tabs fold into themselves on twisted faces, notches out (see block_mesh)
_NOTCH_SIMPLIFY = 2.5e-3  # x tolerance
_LABEL_EDGE_MM = 1.0       # shortest edge the label is refined to before warping
_BODY_FACE = 1 << 30  # manifold keeps face ids as 32-bit integers


@dataclass(frozen=True)
class UnitResult:
    """A finished unit, ready to write (lengths in the output unit)."""

    id: str
    row: int
    column: int
    typology: str
    vertices: np.ndarray      # (n, 3) float32, output units
    faces: np.ndarray         # (m, 3) int32
    volume: float             # output units^3, of the float32 mesh
    bbox: tuple
    removed: dict             # mm^3: void, label, notch_clearance
    tab_volume: float         # mm^3 of this unit's tabs beyond its cell
    cell_volume: float        # mm^3 of its nominal cell (the body before connectors)
    labelled: bool
    insertion_direction: tuple
    tabs: tuple               # ((side, receiver id), ...)


def _manifold(v, f, name, what, face_ids=False):
    # body triangles carry face ids >= _BODY_FACE so they can be told apart after booleans
    kw = {"face_id": np.arange(_BODY_FACE, _BODY_FACE + len(f), dtype=np.uint64)} if face_ids else {}
    # Mesh64 copies its arrays and takes only writable, C-ordered float64 / uint64 ones:
    # np.require copies only those that are not (read-only cached meshes, int64 triangles)
    m = Manifold(Mesh64(vert_properties=np.require(v, np.float64, "CW"),
                        tri_verts=np.require(f, np.uint64, "CW"), **kw))
    if m.status().name != "NoError":
        raise GeometryError(name, f"{what} is not a valid solid ({m.status().name})")
    return m


def _tab_solid(model, j, name):
    """(manifold, vertices, faces) of a joint's tab; cached per model with the joints,
    so the owner that carries it and the receiver that verifies it build it once."""
    cache = model.__dict__.setdefault("_tab_solids", {})
    key = (j.side, j.owner)
    if key not in cache:
        tv, tf, _ = block_mesh(j.tab, fold=TAB_FOLD)
        cache[key] = (_manifold(tv, tf, name, f"{j.side} tab"), tv, tf)
    return cache[key]


def _components(f: np.ndarray, n: int) -> int:
    """Connected components of the vertices used by triangles ``f`` (edges as links)."""
    from scipy.sparse import coo_matrix
    from scipy.sparse.csgraph import connected_components

    a = f.ravel()
    b = f[:, [1, 2, 0]].ravel()
    g = coo_matrix((np.ones(len(a), dtype=np.int8), (a, b)), shape=(n, n))
    count, labels = connected_components(g, directed=False)
    used = np.zeros(n, dtype=bool)
    used[a] = True
    return len(np.unique(labels[used]))


def _check(m, name, what):
    if m.status().name != "NoError":
        raise GeometryError(name, f"{what} failed ({m.status().name})")
    return m


def _label_outline(model, row, col, pk, name):
    """The unit's label text as a cross-section in mm, centred on the label area (pk); or None
    when it does not fit and the design allows unlabelled units."""
    d = model.design
    text = d.unit.label_text.format(id=name, row=row + 1, column=col + 1)   # unit.label_text (1-based)
    fitted = fit_label(text, pk.width, pk.height, d.unit.label_min_height)
    if fitted is not None and model.surface.may_fold and _label_area_folds(model, pk):
        fitted = None
        why = "its area crosses a fold of the surface (e.g. a polyline corner)"
    else:
        why = (f"{pk.width:.1f} x {pk.height:.1f} mm free, text at least "
               f"{d.unit.label_min_height} mm tall")
    if fitted is None:
        if d.unit.allow_unlabelled:
            return None
        raise DesignError(
            "unit.label",
            f"label {text!r} does not fit on unit {name} ({why}); lower unit.label_min_height, use "
            "fewer rows/columns, or set unit.allow_unlabelled = true to leave such units unlabelled",
        )
    polys, height = fitted
    # engraved text needs no finer outline than a hundredth of its height
    return CrossSection(polys, FillRule.EvenOdd).simplify(0.01 * height)


def _label_frame(model, pk):
    """(uc, vc, sx, sy): the label's frame on the area pk. x, y in mm about the area's
    centre (uc, vc) map to u = uc + sx x, v = vc + sy y, with the surface's speeds there.
    Read from the back: looking against the offset direction, +u is to the right when the
    offset follows the normal; mirrored (sx < 0) when it is flipped."""
    uc, vc = 0.5 * (pk.u0 + pk.u1), 0.5 * (pk.v0 + pk.v1)
    # the gradients pocket_region measured there (the same evaluation)
    gu, gv = pk.centre_gradients or model.shell.gradient_norms(uc, vc, pk.t_floor)
    return uc, vc, float(gu) * (1.0 if model.sign > 0 else -1.0), float(gv)


def _label_warp(model, frame, t_base):
    """The map from the label's frame (:func:`_label_frame`; z in mm above the level
    t = t_base) onto the unit: (n, 3) -> (n, 3)."""
    uc, vc, sx, sy = frame
    shell = model.shell

    def warp(p):
        p = np.asarray(p)
        return shell.points(uc + sx * p[:, 0], vc + sy * p[:, 1], t_base + p[:, 2])
    return warp


def _label_edge(pk) -> float:
    """Longest edge (mm) a solid in the label's frame may keep when it is warped onto the
    unit: the cell's lattice steps (which keep the chord tolerance; measured by
    pocket_region, pk.step), so that the warped faces follow the curved unit instead of
    cutting chords under it (which would leave islands of material in the letters)."""
    return max(pk.step, _LABEL_EDGE_MM)


def _warped(solid, warp, edge, name, what):
    """``solid`` (a manifold built flat in the label's frame) refined to edges no longer
    than ``edge`` (:func:`_label_edge`) and warped onto the unit by ``warp`` (:func:`_label_warp`)."""
    return _check(solid.refine_to_length(edge).warp_batch(warp), name, what)


def _label_solid(model, row, col, pk, cs, name):
    """The label alone as a solid warped onto the back face or pocket floor (a prism of
    the text from label_depth below pk.t_floor to above it)."""
    depth = model.design.unit.label_depth
    over = min(0.5 * (pk.t_top - pk.t_floor), max(1.0, depth))
    warp = _label_warp(model, _label_frame(model, pk), pk.t_floor - depth)
    return _warped(cs.extrude(depth + over), warp, _label_edge(pk), name, "label")


def _engraved_pocket(model, row, col, pk, cs, name):
    """The pocket with the label engraved in its floor, as one solid built directly
    (label.engraved_block) in the label's frame and warped onto the unit; or None where
    the pocket box does not hold the text with room to spare (then the two are cut apart)."""
    depth = model.design.unit.label_depth
    frame = uc, vc, sx, sy = _label_frame(model, pk)
    xs = sorted(((pk.u0 - uc) / sx, (pk.u1 - uc) / sx))
    ys = ((pk.v0 - vc) / sy, (pk.v1 - vc) / sy)
    rings = cs.to_polygons()
    outline = np.concatenate(rings)
    lo, hi = outline.min(0), outline.max(0)
    margin = 1e-3 * min(xs[1] - xs[0], ys[1] - ys[0])
    if lo[0] < xs[0] + margin or lo[1] < ys[0] + margin or hi[0] > xs[1] - margin or hi[1] > ys[1] - margin:
        return None
    edge = _label_edge(pk)
    v, f = engraved_block(rings, (xs[0], ys[0], xs[1], ys[1]), depth, pk.t_top - pk.t_floor, edge)
    warp = _label_warp(model, frame, pk.t_floor - depth)
    w, within = _chords_within(warp, v, f, model.design.unit.chord_tolerance)
    if within:
        # bent as it is, it follows the unit within the chord tolerance (the box is divided
        # at the lattice step; the floor's triangles between the rim and the letters are
        # measured): no refinement, one constructor of the bent vertices
        return _manifold(w, f, name, "pocket with the label")
    return _warped(_manifold(v, f, name, "pocket with the label"), warp, edge, name, "pocket with the label")


def _chords_within(warp, v, f, tol: float):
    """(w, within): the flat mesh ``v`` bent by ``warp``, and whether its level triangles
    (all three corners at one z: the floor, the top, the letters' bottoms) lie within
    ``tol`` of the offset surfaces they stand for: measured at every edge's midpoint and
    every triangle's centroid, as the check measures the unit's faces. (The upright walls
    are ruled along the offset direction, as a block's sides are.) The vertices and those
    points are bent in one call: the surface is evaluated point by point, so each point
    comes out as it would alone, and one evaluation costs far less than two."""
    z = v[:, 2][f]
    level = f[(z[:, 0] == z[:, 1]) & (z[:, 1] == z[:, 2])]
    corners = v[level]                                                  # (k, 3 corners, 3)
    nxt = [1, 2, 0]
    # per triangle the midpoints of its edges a-b, b-c, c-a, then its centroid ((a + b) + c:
    # a sum over the corners' axis adds them in turn)
    flat = np.concatenate([v, (0.5 * (corners + corners[:, nxt])).reshape(-1, 3), corners.sum(1) / 3.0])
    bent = warp(flat)
    w = bent[:len(v)]
    ends = w[level]
    chord = np.concatenate([(0.5 * (ends + ends[:, nxt])).reshape(-1, 3), ends.sum(1) / 3.0])
    d = bent[len(v):] - chord
    return w, float(np.einsum("ij,ij->i", d, d).max()) <= tol * tol


def _label_area_folds(model, pk) -> bool:
    """A label warped across a fold would fold onto itself: look for one in its area."""
    from .shell import kinked

    U, V = np.meshgrid(np.linspace(pk.u0, pk.u1, 17), np.linspace(pk.v0, pk.v1, 17), indexing="ij")
    n = model.surface.normal(U, V)
    cos_limit = np.cos(np.radians(0.5))
    return kinked(n, 0, cos_limit) or kinked(n, 1, cos_limit)


def _shared_mask(model, row, col, tags):
    """Which body triangles (by their face tags) lie on a side the unit shares with a neighbour."""
    on = np.zeros(C_MAX + 1, dtype=bool)
    for side, tag in (("left", A_MIN), ("right", A_MAX), ("below", B_MIN), ("above", B_MAX)):
        on[tag] = model.neighbour(row, col, side) is not None
    return on[tags]


def _round_directed(v64, f, tri_src, body_v, body_f, shared):
    """Round to float32 keeping boolean-made vertices on shared faces inside the unit.

    Lattice vertices round to nearest, identically in both neighbours. A vertex
    created by a boolean on a shared interface triangle is moved, ulp by ulp,
    until it lies on this unit's side of that triangle's (rounded) plane, so
    float32 rounding can only open hair gaps, never overlaps.
    """
    v32 = v64.astype(np.float32)
    on_shared = (tri_src >= 0) & shared[np.maximum(tri_src, 0)]
    if not on_shared.any():
        return v32
    # (take: a plain gather of rows, faster than fancy indexing)
    tris = np.flatnonzero(on_shared)
    pair_v = f.take(tris, axis=0).ravel()
    pair_t = np.repeat(tri_src.take(tris), 3)
    # the (rounded) plane of every shared body triangle, once, then one per pair
    planes = np.flatnonzero(shared)
    row_of = np.add.accumulate(shared, dtype=np.int64) - 1     # (as np.cumsum, without its set-up)
    c = body_v.astype(np.float32).astype(np.float64).take(body_f.take(planes, axis=0), axis=0)  # (s, 3, 3)
    n = cross(c[:, 1] - c[:, 0], c[:, 2] - c[:, 0])
    n /= row_norms(n)[:, None]
    at = row_of.take(pair_t)
    c0, n = c[:, 0].take(at, axis=0), n.take(at, axis=0)
    for step in range(1, 33):
        dist = np.einsum("ij,ij->i", v32.take(pair_v, axis=0).astype(np.float64) - c0, n)
        bad = dist > 0
        if step == 1 and bad.any():
            # original lattice vertices are shared exactly and never move: their pairs are
            # dropped. Only a vertex outside now can be one that moves (a later step finds
            # outside only vertices moved before), so only those are looked up in the body.
            lattice = np.zeros(len(v64), dtype=bool)
            lattice[pair_v.compress(bad)] = True
            out = np.flatnonzero(lattice)
            lattice[out] = _same_rows(v64.take(out, axis=0), body_v)
            keep = ~lattice.take(pair_v)
            if not keep.all():
                pair_v, bad = pair_v.compress(keep), bad.compress(keep)
                c0, n = c0.compress(keep, axis=0), n.compress(keep, axis=0)
        if not bad.any():
            return v32
        # move each offending vertex inwards, against the mean normal of all the
        # shared faces it lies on, by a growing number of float32 steps, then
        # round to nearest (per-axis ulp steps would skew the direction)
        moving = np.zeros(len(v64), dtype=bool)
        moving[pair_v.compress(bad)] = True
        idx = np.flatnonzero(moving)                 # the offending vertices, sorted
        # only the pairs of these vertices can be outside after this step (the others are
        # inside and stay put): the next step measures them alone
        mine = moving.take(pair_v)
        pair_v, c0, n = pair_v.compress(mine), c0.compress(mine, axis=0), n.compress(mine, axis=0)
        push = np.zeros((len(idx), 3))
        np.add.at(push, np.searchsorted(idx, pair_v), n)
        push /= row_norms(push)[:, None]
        vi = v64.take(idx, axis=0)
        ulp = np.spacing(np.abs(vi).max(axis=1).astype(np.float32)).astype(np.float64)
        v32[idx] = (vi - push * (step * ulp)[:, None]).astype(np.float32)
    raise _Pinched("float32 rounding could not keep every interface vertex inside the unit")


def _same_rows(a, b):
    """Which rows of ``a`` (k, 3) float64 are bit for bit a row of ``b`` (n, 3) float64."""
    row = np.dtype((np.void, 24))
    ka = np.ascontiguousarray(a).view(row).ravel()
    kb = np.sort(np.ascontiguousarray(b).view(row).ravel())
    at = np.minimum(np.searchsorted(kb, ka), len(kb) - 1)
    return kb[at] == ka


# Notch constructions tried in turn, as (overlap of the hull pieces, extra
# growth as a fraction of the tolerance): with some, the boolean of nearly
# coplanar pieces, or a notch corner landing exactly on a facet, pinches the
# surface (two sheets meet), which no STL reader can tell from a hole. The
# extra growth stays within 0.6 % of the tolerance, well inside the +-3 % the
# check allows. The same sequence is tried everywhere: output stays deterministic.
_ATTEMPTS = ((0.0, 0.0, False), (0.0, 0.0, True), (0.0, 1e-3, True), (0.02, 0.0, True),
             (0.0, 3e-3, True), (0.05, 2e-3, True), (0.0, 6e-3, True), (0.1, 4e-3, True))


class _Pinched(Exception):
    """This construction of the unit failed a check; the next attempt may pass."""

    def __init__(self, why: str = "the mesh is pinched (not closed after float32 rounding)"):
        super().__init__(why)
        self.why = why


def unit_joints(model, row: int, col: int) -> list:
    """Keys (side, row, col) of the joints unit (row, col) needs: the tabs it carries (its
    right and top joints) and the notches it receives (its left and lower neighbours')."""
    me = (row, col)
    keys = []
    for side, nb_side in (("right", "right"), ("top", "above")):
        nb = model.neighbour(row, col, nb_side)
        if nb is not None and nb != me:
            keys.append((side, row, col))
    for side, nb_side in (("right", "left"), ("top", "below")):
        nb = model.neighbour(row, col, nb_side)
        if nb is not None and nb != me:
            keys.append((side, *nb))
    return keys


def build_unit(model, row: int, col: int) -> UnitResult:
    """Build, check and round the unit at (row, col)."""
    why = ""
    for reach, extra, merge in _ATTEMPTS:
        try:
            return _build_unit(model, row, col, reach, extra, merge)
        except _Pinched as failed:
            why = failed.why
    raise GeometryError(unit_id(row, col), f"{why}, whatever the notch construction; try other rows/columns")


def _build_unit(model, row: int, col: int, reach: float, extra: float, merge: bool = True) -> UnitResult:
    g = model.grid
    d = model.design
    name = unit_id(row, col)
    me = (row, col)
    v, f, tags = model.cell_body(row, col)
    body = _manifold(v, f, name, "body", face_ids=True)
    joints(model, unit_joints(model, row, col))        # its four joints, computed together

    adds = [body]
    tabs = []
    tab_volume = 0.0
    for side, nb_side in (("right", "right"), ("top", "above")):
        nb = model.neighbour(row, col, nb_side)
        if nb is None or nb == me:
            continue
        j = joint(model, side, row, col)
        tab, tv, tf = _tab_solid(model, j, name)
        adds.append(tab)
        tabs.append((side, unit_id(*nb)))
        # the part of the tab beyond the interface (between the root and end levels)
        tab_volume += signed_volume(tv, tf) * protrusion(model) / (protrusion(model) + tab_root(model))

    cuts = []
    received = []   # neighbours' joints whose notch here is joined from pieces (verified below)
    has = {"left": False, "right": bool(any(s == "right" for s, _ in tabs)),
           "bottom": False, "top": bool(any(s == "top" for s, _ in tabs))}
    pieces = []     # convex pieces of lengthwise sweeps, to be joined
    for side, nb_side, flag in (("right", "left", "left"), ("top", "below", "bottom")):
        nb = model.neighbour(row, col, nb_side)
        if nb is None or nb == me:
            continue
        j = joint(model, side, *nb)
        lat = notch_lattice(j, extra) if j.planes is not None else None
        if lat is not None:
            cuts.append(_manifold(*block_mesh(lat, fold="out")[:2], name, f"notch of {side} tab"))
        else:
            mine = notch_pieces(j, reach, extra)
            pieces += mine
            if len(mine) > 1:
                received.append(j)      # a notch joined from pieces: verify it below
        has[flag] = True

    # One CSG tree, evaluated once: (body + tabs) - (notches + pocket + label).
    # Removed volumes of the pocket and the label come from their own shapes,
    # the notches' from the balance.
    solid = Manifold.batch_boolean(adds, OpType.Add) if len(adds) > 1 else body
    subs = list(cuts)
    if pieces and merge and len(pieces) > 1:
        # Merge the notch pieces first and drop the hair-thin edges where nearly
        # coplanar pieces cross (moving the notch surface by < 1e-3 mm, 0.3 % of
        # a 0.39 mm tolerance); left in, they end up as vertices a float32 STL
        # cannot keep apart. (The cheaper first attempt cuts the pieces directly;
        # the checks below send a unit that needs this here.)
        notch = _check(Manifold.batch_boolean(pieces, OpType.Add), name, "joining the notch pieces")
        subs.append(notch.simplify(_NOTCH_SIMPLIFY * d.connectors.tolerance))
    else:
        subs += pieces
    pk = pocket_region(model, row, col, has, d.unit.void)
    cs = _label_outline(model, row, col, pk, name) if d.unit.label == "back" else None
    labelled = cs is not None
    # engraved volume: the glyph area times the depth below the floor (the rest is in the pocket)
    label_volume = cs.area() * d.unit.label_depth if labelled else 0.0
    void_volume = 0.0
    label_alone = labelled      # cut as a solid of its own, unless engraved in the pocket's floor
    if d.unit.void:
        lat = pocket_lattice(model, row, col, pk)
        void_volume = signed_volume(*block_mesh(lat[:, :, [0, 1]])[:2])
        # pocket and label in one solid where the pocket is one smooth box (on a folded
        # surface its lattice follows the folds: cut apart)
        joined = None
        if labelled and not model.shell.folded:
            joined = _engraved_pocket(model, row, col, pk, cs, name)
        if joined is not None:
            subs.append(joined)
            label_alone = False
        else:
            pv, pf, _ = block_mesh(lat[:, :, [0, 2]])
            subs.append(_manifold(pv, pf, name, "pocket"))
    if label_alone:
        subs.append(_label_solid(model, row, col, pk, cs, name))
    if subs:
        solid = Manifold.batch_boolean([solid] + subs, OpType.Subtract)
    solid = _check(solid, name, "the booleans")
    vol_final = solid.volume()
    if vol_final <= 0:
        raise GeometryError(name, "the unit has no volume left")
    # Verified, not trusted: the tabs received by notches joined from convex
    # pieces must be clear of this unit (booleans of the pieces' nearly coplanar
    # faces are what has lost volume before). A notch made as one solid (a
    # lofted block, or a single convex piece) contains the sweep of the grown
    # tab by construction and is cut in one boolean; brickwork check measures
    # every joint's clearance again from the written files.
    if received:
        # the received tabs are disjoint (left and bottom): one intersection for both
        tabs_in = [_tab_solid(model, j, name)[0] for j in received]
        both = tabs_in[0] if len(tabs_in) == 1 else Manifold.compose(tabs_in)
        if (solid ^ both).volume() > 1e-9 * vol_final:
            raise _Pinched("a neighbour's tab would collide with the unit (its notch came out short)")
    parts = solid.decompose()
    if len(parts) != 1:
        # Booleans of pieces that meet on a common face can leave zero-volume
        # sheets; those are no material and are dropped. Anything with volume is
        # a real second piece: the unit was cut through.
        vols = np.array([abs(q.volume()) for q in parts])
        k = int(np.argmax(vols))
        if vols.sum() - vols[k] > 1e-9 * vols[k]:
            raise _Pinched(f"the unit fell apart into {len(parts)} pieces "
                           "(a notch, pocket or label cut through it)")
        solid = parts[k]

    out = solid.to_mesh64()
    scale = 1.0 / factor(d.output_units)
    v_out = out.vert_properties[:, :3] * scale         # (a new array: out's own is read-only)
    fo = out.tri_verts.astype(np.int64)
    face_id = np.fromiter(out.face_id, np.int64, len(fo))   # (a list; fromiter reads it fastest)
    tri_src = np.where(face_id >= _BODY_FACE, face_id - _BODY_FACE, -1)
    v32 = _round_directed(v_out, fo, tri_src, v * scale, f, _shared_mask(model, row, col, tags))
    # merge vertices that became identical in float32 exactly as an STL reader
    # does (read_stl), drop collapsed triangles, and apply the check's own test
    # (every vertex of a manifold's mesh is used, so merging the vertex list is
    # merging the triangles' corners, as the reader does)
    uniq, index = merge_points(v32)
    f32 = index.take(fo)
    ok = (f32[:, 0] != f32[:, 1]) & (f32[:, 1] != f32[:, 2]) & (f32[:, 2] != f32[:, 0])
    collapsed = not ok.all()
    if collapsed:
        f32 = f32[ok]
    if edge_defects(f32, len(uniq)) is not None:
        raise _Pinched("the mesh is not closed after float32 rounding (a pinched edge)")
    # what a reader of the STL gets must be one solid: closed (above) and connected
    # (merging float32 vertices cannot split the solid; dropping collapsed triangles might)
    if collapsed and _components(f32, len(uniq)) != 1:
        raise _Pinched("the float32 mesh is not one solid")
    v_final = uniq                                      # (k, 3) float32, C-ordered
    body_volume = signed_volume(v, f)
    vol_out = signed_volume(v_final.astype(np.float64), f32)
    dirn = insertion_direction(model, row, col)
    return UnitResult(
        id=name, row=row, column=col,
        typology=typology(row, col, g.rows, g.columns, g.closed_u),
        vertices=v_final, faces=f32.astype(np.int32), volume=vol_out,
        bbox=(tuple(map(float, v_final.min(0))), tuple(map(float, v_final.max(0)))),
        removed={"void": void_volume, "label": label_volume,
                 "notch_clearance": body_volume + tab_volume - vol_final - void_volume - label_volume},
        tab_volume=tab_volume, cell_volume=body_volume, labelled=labelled,
        insertion_direction=tuple(float(x) for x in dirn), tabs=tuple(tabs),
    )
