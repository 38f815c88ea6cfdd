"""Assembly family of ``run_check``: each unit slides into place along its insertion direction."""

from __future__ import annotations

import json

import numpy as np
import pytest

from brickwork.export.manifest import read_manifest, write_manifest
from brickwork.verify.assembly import insertion_samples, surrounding
from brickwork.verify.check import run_check

EXAMPLES = "/work/main/examples"


def _fails(report, family="assembly"):
    return [f for f in report.failures if f.startswith(family + ":")]


def _build(root, name):
    from brickwork.design import load_design
    from brickwork.pipeline import build

    out = root / "o"
    build(load_design(f"{EXAMPLES}/{name}.toml"), out, workers=2)
    return out


@pytest.fixture(scope="module")
def standard_wall(tmp_path_factory):
    return _build(tmp_path_factory.mktemp("standard"), "standard-wall")


@pytest.fixture(scope="module")
def non_standard_wall(tmp_path_factory):
    return _build(tmp_path_factory.mktemp("non-standard"), "non-standard-wall")


# --- helpers ---------------------------------------------------------------

def test_samples_geometric_and_linear():
    s = insertion_samples(0.4, 70.0, 3.0)
    assert s[0] == pytest.approx(0.008) and s[-1] == pytest.approx(70.0)
    assert np.all(np.diff(s) > 0)
    geo = s[s < 0.3]
    assert np.allclose(geo[1:] / geo[:-1], 1.6)
    assert np.sum((s > 0.3) & (s <= 6.0)) >= 8           # linear samples up to 2 x protrusion
    assert insertion_samples(0.4, 70.0, None).size < s.size


def test_surrounding_cells_wrap_on_closed_walls():
    cells = {(r, c): f"{r}{c}" for r in range(3) for c in range(4)}
    assert sorted(surrounding(cells, 1, 0, 3, 4, closed_u=False)) == ["00", "01", "11", "20", "21"]
    assert sorted(surrounding(cells, 1, 0, 3, 4, closed_u=True)) == [
        "00", "01", "03", "11", "13", "20", "21", "23"]
    two = {(0, 0): "a", (0, 1): "b"}
    assert surrounding(two, 0, 0, 1, 2, closed_u=True) == ["b"]   # wrapped twice, counted once


# --- hand-built walls (conftest) ---------------------------------------------

def test_hand_built_wall_is_insertable(make_out, tmp_path):
    rep = run_check(make_out(tmp_path / "out", rows=2, columns=3).path)
    assert rep.ok, rep.failures
    fig = rep.figures["assembly"]
    json.dumps(fig)
    assert fig["ok"] and fig["units_checked"] == 6 and fig["units_insertable"] == 6
    assert fig["failing"] == [] and fig["worst_intersection_ratio"] <= 1e-9
    # placed neighbours: A1 none, A2 A1, A3 A2, B1 A1 A2, B2 A1 A2 A3 B1, B3 A2 A3 B2
    assert fig["pairs_checked"] == 0 + 1 + 1 + 2 + 4 + 3


def test_hand_built_wall_in_inches(make_out, tmp_path):
    rep = run_check(make_out(tmp_path / "out", rows=2, columns=2, length_unit="in").path)
    assert rep.figures["assembly"]["ok"], rep.failures


def test_unit_pushed_down_into_the_row_below_fails(make_out, tmp_path):
    out = make_out(tmp_path / "out", rows=2, columns=2)
    b1 = next(u for u in out.manifest["units"] if u["id"] == "B1")
    b1["insertion_direction"] = [0.0, 0.0, 1.0]          # arrives from below, through A1
    write_manifest(out.path / "manifest.json", out.manifest)
    rep = run_check(out.path)
    assert not rep.ok and rep.figures["assembly"]["ok"] is False
    assert rep.figures["assembly"]["units_insertable"] == 3
    assert any(f.startswith("B1 hits A1 at s=") for f in rep.figures["assembly"]["failing"])
    assert any("B1 hits A1" in f and "mm^3" in f for f in _fails(rep))
    # the other families do not look at insertion directions
    assert all(rep.figures[k]["ok"] for k in ("ids", "solids", "overlaps", "tabs", "budget", "bed"))


def test_bad_direction_is_a_failure_not_a_crash(make_out, tmp_path):
    out = make_out(tmp_path / "out")
    out.manifest["units"][1]["insertion_direction"] = [0, 0, 0]
    write_manifest(out.path / "manifest.json", out.manifest)
    rep = run_check(out.path)
    assert any("A2" in f and "insertion_direction" in f for f in _fails(rep))


# --- real builds -------------------------------------------------------------

def test_standard_wall_is_insertable(standard_wall):
    rep = run_check(standard_wall)
    fig = rep.figures["assembly"]
    assert fig["ok"], _fails(rep)
    assert fig["units_checked"] == 64 and fig["units_insertable"] == 64
    assert rep.ok, rep.failures


def test_non_standard_wall_is_insertable(non_standard_wall):
    rep = run_check(non_standard_wall)
    fig = rep.figures["assembly"]
    n = len(read_manifest(non_standard_wall / "manifest.json")["units"])
    assert fig["units_checked"] == n == 24
    assert fig["ok"], _fails(rep)
    assert fig["units_insertable"] == n
    assert rep.ok, rep.failures


def test_sideways_insertion_into_left_neighbour_fails(standard_wall, tmp_path):
    import shutil

    out = tmp_path / "o"
    shutil.copytree(standard_wall, out)
    manifest = read_manifest(out / "manifest.json")
    units = {u["id"]: u for u in manifest["units"]}
    x = units["C4"]
    left = units[x["neighbours"]["left"]]
    centroid = lambda u: np.mean(np.asarray(u["bbox"], dtype=float), axis=0)  # noqa: E731
    # d points from the left neighbour to C4: on its way in (C4 - s d) C4 comes
    # sideways out of the left neighbour
    d = centroid(x) - centroid(left)
    x["insertion_direction"] = (d / np.linalg.norm(d)).tolist()
    write_manifest(out / "manifest.json", manifest)
    rep = run_check(out)
    fig = rep.figures["assembly"]
    assert not rep.ok and fig["ok"] is False
    assert fig["units_insertable"] == 63
    assert any(f.startswith(f"C4 hits {left['id']} at s=") for f in fig["failing"]), fig["failing"]
    assert all(f.startswith("assembly: C4 ") for f in _fails(rep))


# --- the swept test: nothing passes between two samples -------------------------------

def _box_unit(uid, row, col, lo, hi, order, d):
    import trimesh

    from brickwork.verify.solids import LoadedUnit, to_manifold

    box = trimesh.creation.box(bounds=[lo, hi])
    V, F = np.asarray(box.vertices, float), np.asarray(box.faces, np.int64)
    m = to_manifold(V, F)
    return LoadedUnit(id=uid, row=row, column=col, V=V, F=F, volume=float(box.volume), manifold=m,
                      info={"order": order, "insertion_direction": list(d)})


def test_a_thin_wall_between_two_samples_is_found():
    """X, a 0.1 mm slab, comes down along -z from its own size above; a 0.1 mm plate of Y
    lies 2.3 mm above X's place, so X passes through it for s in (2.2, 2.4) mm only: between
    the samples at 2.13 and 3.41 mm (geometric, tolerance 0.39 mm). The samples see nothing;
    the swept region does."""
    from brickwork.verify.assembly import check_assembly, swept_volume_in

    d = (0.0, 0.0, -1.0)
    x = _box_unit("B1", 1, 0, [0, 0, 0.0], [3, 3, 0.1], 1, d)
    y = _box_unit("A1", 0, 0, [-1, -1, 2.3], [4, 4, 2.4], 0, d)
    manifest = {"grid": {"rows": 2, "columns": 1, "closed_u": False},
                "design": {"connectors": {"tolerance": 0.39}}}
    s = insertion_samples(0.39, float(np.linalg.norm([3, 3, 0.1])), None)
    assert not np.any((s > 2.2) & (s < 2.4)) and not np.any((s > 2.1) & (s < 2.5) & (s + 0.1 > 2.3))
    figures, failures = check_assembly({"B1": x, "A1": y}, manifest)
    assert figures["worst_intersection_ratio"] == 0.0          # no sample penetrates
    assert figures["units_insertable"] == 1 and figures["swept_pairs"] == 1     # A1 (on the ground) only
    assert any("between the sampled positions" in f and "B1 enters A1" in f for f in failures), failures
    # the swept region of X over its path holds the whole plate above it: 3 x 3 x 0.1 mm
    vol = swept_volume_in(x.manifold.translate([0, 0, 0.01]), np.array([0, 0, 4.0]), y.manifold)
    assert vol == pytest.approx(0.9, rel=1e-6)
    # and a clear path stays clear: the plate moved out of the way
    y2 = _box_unit("A1", 0, 0, [5, 5, 2.3], [6, 6, 2.4], 0, d)
    figures, failures = check_assembly({"B1": x, "A1": y2}, manifest)
    assert figures["units_insertable"] == 2 and not failures


def test_a_prism_proved_clear_meets_nothing():
    """prisms_clear may skip a swept prism's boolean only when the boolean is empty: random
    prisms (some far, some touching, some crossing, some wholly inside) around a notched block
    (not convex), each proved clear only if manifold3d finds no intersection; the far ones and
    the ones inside are told apart (a prism inside meets no face but is not clear)."""
    from manifold3d import Manifold

    from brickwork.verify.assembly import prisms_clear, winding_numbers

    y = Manifold.cube([10.0, 10.0, 10.0]) - Manifold.cube([4.0, 12.0, 4.0]).translate([3.0, -1.0, 6.0])
    rng = np.random.default_rng(7)
    T = rng.uniform(-6.0, 16.0, size=(400, 1, 3)) + rng.normal(scale=1.5, size=(400, 3, 3))
    w = np.array([0.3, -0.2, 2.5])
    inside = np.array([[2.0, 2.0, 2.0], [2.5, 2.0, 2.0], [2.0, 2.5, 2.2]])        # wholly in y, path too
    touching = np.array([[3.0, 2.0, 6.0], [7.0, 2.0, 6.0], [5.0, 8.0, 6.0]])      # on the notch's floor
    T = np.concatenate([T, inside[None], touching[None]])
    P = np.concatenate([T, T + w], axis=1)
    clear = prisms_clear(P, w, y)
    for k in range(len(P)):
        meets = not (Manifold.hull_points(P[k]) ^ y).is_empty()
        assert not (clear[k] and meets), k
    assert not clear[-2] and not clear[-1]
    assert clear.sum() > 100                    # the far ones are proved clear
    # winding numbers of a closed mesh: 1 inside, 0 outside
    mesh = y.to_mesh64()
    tris = np.asarray(mesh.vert_properties)[:, :3][np.asarray(mesh.tri_verts, dtype=np.int64)]
    wn = winding_numbers(np.array([[1.0, 1.0, 1.0], [5.0, 5.0, 8.0], [20.0, 0.0, 0.0]]), tris)
    assert wn == pytest.approx([1.0, 0.0, 0.0], abs=1e-9)
