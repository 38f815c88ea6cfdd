"""Per-side fit, stability and surface deviation families of ``run_check``, and ``check.json``."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

from brickwork.cli.main import main
from brickwork.verify.check import REPORT_FILE, run_check
from brickwork.verify.fit import SIDES, closest_points, min_distance, segment_distances

TOL = 0.2  # tests/verify/conftest.py


def _fails(report, family):
    return [f for f in report.failures if f.startswith(family + ":")]


# --- geometry helper ----------------------------------------------------------

def test_closest_points_against_brute_force():
    rng = np.random.default_rng(7)
    tri = rng.normal(size=(40, 3, 3))
    p = rng.normal(size=(25, 3)) * 2
    q = closest_points(p[:, None], tri[None, :, 0], tri[None, :, 1], tri[None, :, 2])
    d = np.linalg.norm(q - p[:, None], axis=-1)
    # brute force: dense barycentric sampling never gets closer than the exact answer, and gets within 1e-2
    w = np.stack(np.meshgrid(np.linspace(0, 1, 61), np.linspace(0, 1, 61)), -1).reshape(-1, 2)
    w = w[w.sum(1) <= 1]
    pts = tri[:, 0, None] + w[None, :, :1] * (tri[:, 1, None] - tri[:, 0, None]) \
        + w[None, :, 1:] * (tri[:, 2, None] - tri[:, 0, None])          # (40, k, 3)
    brute = np.linalg.norm(pts[None] - p[:, None, None], axis=-1).min(-1)
    assert np.all(d <= brute + 1e-12)
    assert np.all(brute - d < 2e-2 * (1 + np.abs(tri).max()))
    assert min_distance(p, tri) == pytest.approx(d.min())
    assert min_distance(p[:0], tri) == math.inf


def test_segment_distances_against_brute_force():
    rng = np.random.default_rng(3)
    p1, q1, p2, q2 = rng.normal(size=(4, 50, 3))
    q2[:5] = p2[:5]                                              # a few segments that are points
    d = segment_distances(p1, q1, p2, q2)
    s = np.linspace(0, 1, 201)
    a = p1[:, None] + s[None, :, None] * (q1 - p1)[:, None]      # (50, 401, 3)
    b = p2[:, None] + s[None, :, None] * (q2 - p2)[:, None]
    brute = np.linalg.norm(a[:, :, None] - b[:, None, :], axis=-1).min(axis=(1, 2))
    assert np.all(d <= brute + 1e-12) and np.all(brute - d < 2e-2)
    # crossing segments: the distance is the offset between them
    assert segment_distances(np.array([-1.0, 0, 0]), np.array([1.0, 0, 0]),
                             np.array([0.0, -1, 0.3]), np.array([0.0, 1, 0.3])) == pytest.approx(0.3)


# --- hand-built walls ------------------------------------------------------------

def test_every_side_measured_at_the_tolerance(make_out, tmp_path):
    rep = run_check(make_out(tmp_path / "out", rows=2, columns=3).path)
    assert rep.ok, rep.failures
    fit = rep.figures["fit"]
    assert fit["joints_measured"] == 7 and fit["sides_measured"] == 35
    # the notches are swept down and to the left: the tab's a- side is the way in
    assert fit["entry_sides"] == 7
    for name, j in fit["joints"].items():
        assert set(j["clearance"]) == set(SIDES), name
        assert j["entry"] == ["a-"], name
        for side in ("a+", "b+", "t-", "t+"):
            assert j["clearance"][side] == pytest.approx(TOL, rel=1e-4), (name, side)
    assert fit["min_side_ratio"] == pytest.approx(1.0, abs=1e-4)
    assert fit["max_side_ratio"] == pytest.approx(1.0, abs=1e-4)


def test_one_loose_side_fails_only_the_fit(make_out, tmp_path):
    """5 % more room on the t+ side only: the least gap (the tabs family) cannot see it, the fit does."""
    rep = run_check(make_out(tmp_path / "out", loose_t=0.05).path)
    assert rep.figures["tabs"]["ok"], rep.failures          # least gap still the tolerance
    fit = rep.figures["fit"]
    assert not rep.ok and fit["ok"] is False and fit["failing_joints"] == ["A1->A2"]
    c = fit["joints"]["A1->A2"]["clearance"]
    assert c["t+"] == pytest.approx(1.05 * TOL, rel=1e-4)
    assert c["t-"] == pytest.approx(TOL, rel=1e-4)
    (msg,) = _fails(rep, "fit")
    assert "t+" in msg and "too loose" in msg and "t-" not in msg


def test_two_percent_loose_side_passes(make_out, tmp_path):
    rep = run_check(make_out(tmp_path / "out", loose_t=0.02).path)
    assert rep.ok, rep.failures
    assert rep.figures["fit"]["max_side_ratio"] == pytest.approx(1.02, abs=1e-4)


def test_unit_lifted_off_its_support_hangs(make_out, tmp_path):
    rep = run_check(make_out(tmp_path / "out", rows=2, columns=2, shift={"B1": (0.0, 0.0, 0.5)}).path)
    st = rep.figures["stability"]
    assert st["hanging"] == ["B1"] and st["on_ground"] == 2 and st["resting"] == 1
    assert any(f.startswith("stability: B1 would hang") for f in rep.failures)
    good = run_check(make_out(tmp_path / "good", rows=2, columns=2).path).figures["stability"]
    assert good["ok"] and good["hanging"] == [] and good["resting"] == 2
    # B1 and B2 sit on 10 x 6 mm bottom faces minus the mouth of the notch for the tab below: the
    # tab grown by 0.2 (4.4 x 3.4 mm, reaching 2.2 mm above the interface) swept down and to the left
    # at 45 degrees, so the mouth is 4.4 + 2.2 mm wide
    assert good["min_contact_ratio"] == pytest.approx((60.0 - 6.6 * 3.4) / 60.0, rel=1e-3)


def test_planar_wall_has_no_surface_deviation(make_out, tmp_path):
    rep = run_check(make_out(tmp_path / "out", rows=2, columns=2).path)
    s = rep.figures["surface"]
    assert s["ok"] and s["facets_measured"]["front"] >= 8 and s["facets_measured"]["back"] >= 8
    assert s["worst_deviation"] < 1e-5


def test_check_json_is_written_and_deterministic(make_out, tmp_path, capsys):
    out = make_out(tmp_path / "out", rows=1, columns=2).path
    assert main(["check", str(out)]) == 0
    text = (out / REPORT_FILE).read_text()
    doc = json.loads(text)
    assert doc["ok"] is True and "seconds" not in doc["figures"]
    assert list(doc) == sorted(doc) and list(doc["figures"]) == sorted(doc["figures"])
    printed = capsys.readouterr().out
    assert "units insertable: 2" in printed and "min side clearance (mm): 0.2" in printed
    assert main(["check", str(out), "--json"]) == 0
    shown = json.loads(capsys.readouterr().out)
    assert (out / REPORT_FILE).read_text() == text                    # same bytes the second time
    shown.pop("seconds")
    assert shown == doc


# --- real builds ---------------------------------------------------------------

CYLINDER = """
name = "quarter cylinder"
units = "mm"
[form]
kind = "surface"
degree_u = 2
degree_v = 1
points = [[[200, 0, 0, 1], [200, 0, 120, 1]],
          [[200, 200, 0, 0.7071067811865476], [200, 200, 120, 0.7071067811865476]],
          [[0, 200, 0, 1], [0, 200, 120, 1]]]
[grid]
rows = 2
columns = 3
[unit]
thickness = 10
"""


@pytest.fixture(scope="module")
def cylinder(tmp_path_factory):
    from brickwork.design import load_design
    from brickwork.pipeline import build

    root = tmp_path_factory.mktemp("cyl")
    (root / "c.toml").write_text(CYLINDER)
    build(load_design(root / "c.toml"), root / "out", workers=1)
    return root / "out"


def test_cylinder_deviation_is_the_chord_sag(cylinder):
    """On an exact (rational) cylinder the worst facet point is an edge midpoint across the widest
    lattice step: it lies R (1 - cos(step / 2)) inside the surface, on both faces."""
    from brickwork.export.manifest import read_manifest
    from brickwork.model import Model

    rep = run_check(cylinder)
    assert rep.ok, rep.failures
    model = Model.from_manifest(read_manifest(cylinder / "manifest.json"))
    s = rep.figures["surface"]
    for face, pts in (("front", model.inner), ("back", model.outer)):
        r = np.hypot(pts[..., 0], pts[..., 1])
        assert np.ptp(r) < 1e-9 * r.max()                             # the lattice lies on a circle
        ang = np.arctan2(pts[:, 0, 1], pts[:, 0, 0])
        step = np.abs(np.diff(ang)).max()
        expected = r.mean() * (1 - math.cos(step / 2))
        assert s[f"worst_{face}"] == pytest.approx(expected, abs=2e-5), face
    assert s["worst_deviation"] <= s["chord_tolerance"]


def test_cylinder_fit_and_stability(cylinder):
    rep = run_check(cylinder)
    fit, tabs = rep.figures["fit"], rep.figures["tabs"]
    assert fit["joints_measured"] == tabs["joints_checked"] == 2 * 2 + 3
    # the least side clearance is the least gap manifold3d finds between the tab and its notch
    assert fit["min_side_clearance"] == pytest.approx(tabs["min_clearance"], abs=1e-6)
    assert 0.97 <= fit["min_side_ratio"] <= fit["max_side_ratio"] <= 1.03
    st = rep.figures["stability"]
    assert st["on_ground"] == 3 and st["resting"] == 3 and st["min_contact_ratio"] > 0.3


# --- build with verify -----------------------------------------------------------

def _skewed():
    from pathlib import Path

    return Path(__file__).resolve().parents[2] / "examples" / "non-standard-wall.toml"


def test_verified_build_keeps_check_json_and_is_deterministic(tmp_path, capsys):
    for name, workers in (("a", "1"), ("b", "2")):
        assert main(["build", str(_skewed()), "-o", str(tmp_path / name), "--rows", "2", "--columns", "3",
                     "--workers", workers, "--no-progress"]) == 0
    assert "check: passed (6/6 units insertable, 7 joints" in capsys.readouterr().out
    a, b = (tmp_path / "a" / REPORT_FILE).read_bytes(), (tmp_path / "b" / REPORT_FILE).read_bytes()
    assert a == b and json.loads(a)["ok"] is True
    assert main(["check", str(tmp_path / "a")]) == 0
    assert (tmp_path / "a" / REPORT_FILE).read_bytes() == a           # check rewrites the same bytes


def test_build_that_fails_its_check_keeps_the_old_output(tmp_path, capsys, monkeypatch):
    import brickwork.verify.fit as fit

    out = tmp_path / "o"
    args = ["build", str(_skewed()), "-o", str(out), "--rows", "2", "--columns", "3", "--workers", "1",
            "--no-progress"]
    assert main(args) == 0
    before = {p.name: p.read_bytes() for p in out.rglob("*") if p.is_file()}
    monkeypatch.setattr(fit, "HIGH", 1.0 + 1e-6)      # the real clearances are up to 1.0006 x tolerance
    capsys.readouterr()
    assert main(args) == 1
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "failed their check" in err and "fit: " in err and "too loose" in err
    assert {p.name: p.read_bytes() for p in out.rglob("*") if p.is_file()} == before
    assert not [p for p in tmp_path.iterdir() if p.name.startswith(".brickwork-tmp")]
    assert main(args + ["--no-verify"]) == 0           # the same build, unchecked, goes through


def test_fit_of_several_tabs_at_once_is_each_tab_on_its_own(make_out, tmp_path):
    """check_fit_each (the workers' fit of a run of tabs, measured at once) gives for every tab
    what check_fit of that tab alone gives, and check_fit of all tabs the same table."""
    from brickwork.export.manifest import read_manifest
    from brickwork.verify import check as C
    from brickwork.verify.fit import check_fit, check_fit_each
    from brickwork.verify.joints import check_tab_clearance
    from brickwork.verify.solids import check_solids, load_units

    out = make_out(tmp_path / "out", rows=2, columns=3, loose_t=0.05).path
    manifest = read_manifest(out / "manifest.json")
    units = load_units(out, manifest["units"], 1.0)
    check_solids(units, 1.0)
    cells = C.NominalCells(C._rebuild_model(manifest), 1.0)
    tol = float(manifest["design"]["connectors"]["tolerance"])
    parts: dict = {}
    check_tab_clearance(units, lambda r, c: cells.manifold(r, c, C.CELL_INSET * tol), tol, parts=parts)
    assert len(parts) >= 4
    each = check_fit_each(units, parts, cells.frames, tol)
    assert [name for name, _, _ in each] == sorted(parts)
    for name, figures, failures in each:
        assert (figures, failures) == check_fit(units, {name: parts[name]}, cells.frames, tol)
    whole, _ = check_fit(units, parts, cells.frames, tol)
    assert whole["joints"] == {k: v for _, f, _ in each for k, v in f["joints"].items()}
    assert whole["failing_joints"] and whole["joints_measured"] == len(parts)
