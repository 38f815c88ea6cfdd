"""Print orientation and packing: facts that hold whatever the unit or the plate."""

from __future__ import annotations

import numpy as np
import pytest

from brickwork.design import PRINTERS
from brickwork.job.orientation import (CONTACT_MM, FLAT_DEGREES, MIN_CONTACT_FRACTION, orient, orient_free,
                                       orient_resting)
from brickwork.job.packing import Placement, lower_bound, pack_2d, pack_3d, plate_count

BOX_F = np.array([[0, 2, 1], [0, 3, 2], [4, 5, 6], [4, 6, 7], [0, 1, 5], [0, 5, 4],
                  [1, 2, 6], [1, 6, 5], [2, 3, 7], [2, 7, 6], [3, 0, 4], [3, 4, 7]])


def box(a, b, c):
    V = np.array([[0, 0, 0], [a, 0, 0], [a, b, 0], [0, b, 0], [0, 0, c], [a, 0, c], [a, b, c], [0, b, c]], float)
    return V, BOX_F.copy()


def random_rotation(rng):
    q, r = np.linalg.qr(rng.normal(size=(3, 3)))
    q = q @ np.diag(np.sign(np.diag(r)))
    if np.linalg.det(q) < 0:
        q[:, 0] = -q[:, 0]
    return q


def placed(o, V):
    return V @ o.rotation.T + o.offset


def test_free_orientation_finds_the_box_of_a_turned_block():
    rng = np.random.default_rng(7)
    bed = (203.2, 254.0, 203.2)
    for _ in range(20):
        dims = rng.uniform(10, 150, 3)
        V, _ = box(*dims)
        V = (V - V.mean(0)) @ random_rotation(rng).T + rng.uniform(-500, 500, 3)
        o = orient_free(V, bed, "powder")
        P = placed(o, V)
        assert np.allclose(np.sort(o.extents), np.sort(dims), atol=1e-6 * dims.max())
        assert abs(np.linalg.det(o.rotation) - 1) < 1e-9
        assert P.min(0) == pytest.approx([0, 0, 0], abs=1e-9)
        assert np.allclose(P.max(0), o.extents, atol=1e-9)
        assert o.margin == pytest.approx(float(np.min(np.asarray(bed) - o.extents)))
        assert o.fits and (P.max(0) <= np.asarray(bed) + 1e-9).all()
        assert o.extents[2] == pytest.approx(min(dims))       # powder: as low as it lies


def test_free_orientation_turns_a_long_unit_to_the_long_side_of_the_bed():
    V, _ = box(240.0, 20.0, 30.0)        # only fits along the bed's 254 mm side
    o = orient_free(V, (203.2, 254.0, 203.2), "powder")
    assert o.fits and o.extents[1] == pytest.approx(240.0)
    o = orient_free(V, (143.0, 89.0, 245.0), "resin")     # ... or standing up on a small bed
    assert o.fits and o.extents[2] == pytest.approx(240.0)
    o = orient_free(V, (100.0, 100.0, 100.0), "powder")
    assert not o.fits and o.margin == pytest.approx(100.0 - 240.0)


def test_resting_face_of_a_slab_with_a_pocket():
    """A 60 x 40 x 10 slab with a pocket in its back: it prints on its front, flat, no overhang."""
    import manifold3d as m3

    slab = m3.Manifold.cube([60.0, 40.0, 10.0])
    pocket = m3.Manifold.cube([40.0, 20.0, 5.0]).translate([10.0, 10.0, 5.01])
    mesh = (slab - pocket).to_mesh()
    V, F = np.asarray(mesh.vert_properties)[:, :3].astype(float), np.asarray(mesh.tri_verts).astype(int)
    rng = np.random.default_rng(3)
    R = random_rotation(rng)
    Vt = V @ R.T
    frame = {"front": R @ [0, 0, -1.0], "back": R @ [0, 0, 1.0], "left": R @ [-1.0, 0, 0],
             "right": R @ [1.0, 0, 0], "bottom": R @ [0, -1.0, 0], "top": R @ [0, 1.0, 0]}
    o = orient_resting(Vt, F, (250, 210, 220), frame)
    assert o.face == "front" and o.overhang_area == pytest.approx(0.0, abs=1e-6)
    assert o.extents == pytest.approx([60, 40, 10], abs=1e-6)
    P = placed(o, Vt)
    tri = P[F]
    n = np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0])
    n /= np.linalg.norm(n, axis=1, keepdims=True)
    on_bed = tri[:, :, 2].max(axis=1) <= CONTACT_MM
    # the face it rests on is flat within the stated angle and covers the footprint
    assert on_bed.any() and (n[on_bed, 2] <= -np.cos(np.radians(FLAT_DEGREES))).all()
    area = 0.5 * np.linalg.norm(np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0]), axis=1)
    assert area[on_bed].sum() == pytest.approx(60 * 40, rel=1e-6)
    assert o.contact_fraction >= MIN_CONTACT_FRACTION
    assert "front" in o.why


def test_the_units_own_faces_are_tried_whatever_the_hull_face_ranking(monkeypatch):
    """The resting faces tried are the largest hull faces and the hull face nearest each of
    the unit's named faces: a curved wall's unit has a hull of many small faces, and its
    flat bottom once ranked below the first MAX_REST_CANDIDATES (it was stood on a worse
    face). Here only the largest hull face is ranked in: a slab whose back (with the
    pocket, overhanging when it faces down) is larger than its front still prints on its
    front."""
    import manifold3d as m3

    from brickwork.job import orientation

    # a frustum: back 60 x 40 at z = 10, front 50 x 30 at z = 0 (so the back is the largest face)
    pts = [[x, y, 10.0] for x in (0.0, 60.0) for y in (0.0, 40.0)] + \
          [[x, y, 0.0] for x in (5.0, 55.0) for y in (5.0, 35.0)]
    slab = m3.Manifold.hull_points(pts)
    pocket = m3.Manifold.cube([30.0, 16.0, 5.0]).translate([15.0, 12.0, 5.01])
    mesh = (slab - pocket).to_mesh()
    V, F = np.asarray(mesh.vert_properties)[:, :3].astype(float), np.asarray(mesh.tri_verts).astype(int)
    frame = {"front": np.array([0, 0, -1.0]), "back": np.array([0, 0, 1.0]), "left": np.array([-1.0, 0, 0]),
             "right": np.array([1.0, 0, 0]), "bottom": np.array([0, -1.0, 0]), "top": np.array([0, 1.0, 0])}
    monkeypatch.setattr(orientation, "MAX_REST_CANDIDATES", 1)
    o = orient_resting(V, F, (250, 210, 220), frame)
    assert o.face == "front" and o.overhang_area == pytest.approx(0.0, abs=1e-6)
    assert o.extents == pytest.approx([60, 40, 10], abs=1e-6)
    # without the unit's faces (no frame) only the largest hull face, the back, is tried
    assert orient_resting(V, F, (250, 210, 220), None).overhang_area > 100.0


@pytest.mark.parametrize("printer", ["zprinter-400", "prusa-mk4", "generic-resin", "concrete-gantry"])
def test_built_units_lie_inside_the_bed(built, printer):
    from brickwork.export.stl import read_stl
    from brickwork.model import Model
    from brickwork.job.orientation import unit_frame
    from brickwork.export.manifest import read_manifest

    out = built("standard-wall")
    m = read_manifest(out / "manifest.json")
    model = Model.from_manifest(m)
    p = PRINTERS[printer]
    for e in m["units"][:12]:
        V, F = read_stl(out / e["file"])
        o = orient(V, F, p, unit_frame(model, e["row"], e["column"]))
        P = placed(o, V)
        assert (P.min(0) >= -1e-6).all() and (P.max(0) <= np.asarray(p.bed) + 1e-6).all()
        assert o.margin >= 0 and o.margin == pytest.approx(float(np.min(np.asarray(p.bed) - o.extents)))
        if p.technology in ("fdm", "concrete"):
            tri = P[F]
            n = np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0])
            a = np.linalg.norm(n, axis=1)
            low = tri[:, :, 2].mean(axis=1) <= CONTACT_MM
            flat = low & (n[:, 2] / np.maximum(a, 1e-300) <= -np.cos(np.radians(FLAT_DEGREES)))
            footprint = o.extents[0] * o.extents[1]     # the smallest rectangle around its plan
            assert 0.5 * a[flat].sum() >= MIN_CONTACT_FRACTION * footprint * (1 - 1e-9)
            assert o.contact_fraction == pytest.approx(0.5 * a[flat].sum() / footprint, rel=1e-6)
            assert o.face in {"front", "back", "left", "right", "bottom", "top"}


def _assert_valid_packing(sizes, placements, bed, spacing, three_d):
    bed = np.asarray(bed, dtype=float)
    assert len(placements) == len(sizes)
    for s, p in zip(sizes, placements):
        lo = np.asarray(p.position)
        assert sorted(p.size) == pytest.approx(sorted(s))
        assert p.size[2] == pytest.approx(s[2])                       # turned about the vertical only
        assert (lo >= -1e-9).all() and (lo + p.size <= bed + 1e-9).all()
    axes = 3 if three_d else 2
    for i in range(len(placements)):
        for j in range(i + 1, len(placements)):
            a, b = placements[i], placements[j]
            if a.plate != b.plate:
                continue
            la, lb = np.asarray(a.position), np.asarray(b.position)
            gap = max(max(lb[k] - la[k] - a.size[k], la[k] - lb[k] - b.size[k]) for k in range(axes))
            assert gap >= spacing - 1e-9, (i, j, gap)
    n = plate_count(placements)
    assert sorted({p.plate for p in placements}) == list(range(n))   # no empty plate
    assert n >= lower_bound(sizes, bed, three_d, spacing) >= lower_bound(sizes, bed, three_d)


@pytest.mark.parametrize("seed", range(4))
def test_packing_random_boxes(seed):
    rng = np.random.default_rng(seed)
    n = int(rng.integers(5, 80))
    sizes = np.column_stack([rng.uniform(5, 120, n), rng.uniform(5, 100, n), rng.uniform(3, 90, n)])
    bed = (250.0, 210.0, 220.0)
    _assert_valid_packing(sizes, pack_2d(sizes, bed, 5.0), bed, 5.0, False)
    _assert_valid_packing(sizes, pack_3d(sizes, bed, 3.0), bed, 3.0, True)


def test_packing_reaches_the_bound_on_equal_squares():
    sizes = [(100.0, 100.0, 20.0)] * 12           # 4 per 250 x 210 plate with 5 mm between
    pl = pack_2d(sizes, (250.0, 210.0, 220.0), 5.0)
    assert plate_count(pl) == 3 == lower_bound(sizes, (250.0, 210.0, 220.0), False, 5.0)
    pl = pack_3d(sizes, (250.0, 210.0, 220.0), 5.0)   # 9 layers of 4 fit in one volume
    assert plate_count(pl) == 1 and {p.position[2] for p in pl} == {0.0, 25.0, 50.0}


def test_packing_refuses_an_item_larger_than_the_bed():
    with pytest.raises(ValueError, match="larger than the bed"):
        pack_2d([(300.0, 10.0, 10.0)], (250.0, 210.0, 220.0), 5.0)
    assert isinstance(pack_2d([(10.0, 300.0 - 90, 5.0)], (250.0, 210.0, 220.0), 5.0)[0], Placement)


def test_trimesh_can_rewind_a_hull():
    """The min-volume box is trimesh's (trimesh.bounds.oriented_bounds); trimesh re-winds an
    inconsistently wound convex hull with networkx, which must be installed (without it the
    build crashed with ModuleNotFoundError on such a unit)."""
    import trimesh

    box = trimesh.creation.box(extents=(3.0, 2.0, 1.0))
    faces = box.faces.copy()
    faces[0] = faces[0][::-1]
    bad = trimesh.Trimesh(box.vertices, faces, process=False)
    assert not bad.is_winding_consistent
    trimesh.repair.fix_winding(bad)
    assert bad.is_winding_consistent
