"""``run_check`` on hand-built folders: a good one passes, each kind of defect fails."""

from __future__ import annotations

import json

import pytest

from brickwork.errors import OutputError
from brickwork.export.manifest import write_manifest
from brickwork.verify.check import run_check
from brickwork.verify.joints import grid_pairs

TOL = 0.2  # the tolerance of the hand-built folders in tests/verify/conftest.py


def _fails(report, family):
    return [f for f in report.failures if f.startswith(family + ":")]


def test_good_pair_passes(make_out, tmp_path):
    out = make_out(tmp_path / "out")
    rep = run_check(out.path)
    assert rep.ok, rep.failures
    fig = rep.figures
    json.dumps(fig)                                   # JSON-able
    assert fig["ids"]["ids_match"]
    assert fig["solids"]["units_checked"] == 2 and fig["solids"]["closed_manifold"] == 2
    assert fig["overlaps"]["pairs_checked"] == 1
    assert fig["tabs"]["joints_checked"] == 1
    assert fig["tabs"]["min_clearance"] == pytest.approx(TOL, rel=1e-3)
    assert fig["budget"]["budget_error_pct"] == pytest.approx(0.0, abs=1e-6)
    assert fig["budget"]["shell_error_pct"] == pytest.approx(0.0, abs=1e-9)
    assert fig["bed"]["units_fitting"] == 2


def test_good_wall_in_inches_passes(make_out, tmp_path):
    out = make_out(tmp_path / "out", rows=2, columns=3, length_unit="in")
    rep = run_check(out.path)
    assert rep.ok, rep.failures
    assert rep.figures["tabs"]["joints_checked"] == 7  # 2 x 2 right + 3 top
    assert rep.figures["overlaps"]["pairs_checked"] == 2 * 2 + 3 + 2 * 2  # rows, columns, diagonals
    assert 0.99 < rep.figures["tabs"]["min_clearance_ratio"] <= rep.figures["tabs"]["max_clearance_ratio"] < 1.01
    # the in^3 volumes were converted: the figures are mm^3
    assert rep.figures["budget"]["shell_volume"] == pytest.approx(6 * 600.0)


def test_notch_too_tight_fails(make_out, tmp_path):
    rep = run_check(make_out(tmp_path / "out", notch_grow=0.5).path)
    assert not rep.ok
    assert rep.figures["tabs"]["failing_joints"] == ["A1->A2"]
    assert any("too tight" in f for f in _fails(rep, "tabs"))


def test_notch_five_percent_loose_fails(make_out, tmp_path):
    rep = run_check(make_out(tmp_path / "out", notch_grow=1.05).path)
    assert not rep.ok
    assert rep.figures["tabs"]["failing_joints"] == ["A1->A2"]
    assert any("too loose" in f for f in _fails(rep, "tabs"))
    assert rep.figures["tabs"]["max_clearance_ratio"] == pytest.approx(1.05, rel=1e-3)


def test_notch_two_percent_loose_passes(make_out, tmp_path):
    assert run_check(make_out(tmp_path / "out", notch_grow=1.02).path).ok


def test_overlapping_units_fail(make_out, tmp_path):
    rep = run_check(make_out(tmp_path / "out", shift={"A2": (-0.5, 0, 0)}).path)
    assert _fails(rep, "overlap")
    assert rep.figures["overlaps"]["worst_overlap_ratio"] > 1e-3
    assert rep.figures["overlaps"]["worst_overlap_pair"] == "A1/A2"


def test_missing_stl_fails_ids(make_out, tmp_path):
    out = make_out(tmp_path / "out")
    (out.path / "units" / "A2.stl").unlink()
    rep = run_check(out.path)
    assert not rep.ok
    assert rep.figures["ids"]["ids_match"] is False and rep.figures["ids"]["missing"] == ["A2"]
    assert _fails(rep, "ids")


def test_extra_stl_fails_ids(make_out, tmp_path):
    out = make_out(tmp_path / "out")
    (out.path / "units" / "Z9.stl").write_bytes((out.path / "units" / "A1.stl").read_bytes())
    rep = run_check(out.path)
    assert rep.figures["ids"]["extra"] == ["Z9"] and not rep.ok


def test_open_mesh_fails_solids(make_out, tmp_path):
    rep = run_check(make_out(tmp_path / "out", drop_triangle="A1").path)
    assert not rep.ok
    assert rep.figures["solids"]["closed_manifold"] == 1
    assert any("A1: not closed" in f for f in _fails(rep, "solids"))


def test_corrupt_stl_is_a_failure_not_a_crash(make_out, tmp_path):
    out = make_out(tmp_path / "out")
    p = out.path / "units" / "A2.stl"
    p.write_bytes(p.read_bytes()[:-10])
    rep = run_check(out.path)
    assert any("A2" in f and "truncated" in f for f in _fails(rep, "solids"))


def test_wrong_recorded_volume_fails(make_out, tmp_path):
    out = make_out(tmp_path / "out")
    out.manifest["units"][0]["volume"] *= 1.00001
    write_manifest(out.path / "manifest.json", out.manifest)
    rep = run_check(out.path)
    assert any("A1" in f and "differs" in f for f in _fails(rep, "solids"))


def test_budget_mismatch_fails(make_out, tmp_path):
    out = make_out(tmp_path / "out")
    out.manifest["totals"]["shell_volume"] *= 1.01
    write_manifest(out.path / "manifest.json", out.manifest)
    rep = run_check(out.path)
    fails = _fails(rep, "budget")
    assert len(fails) == 2                            # budget and recomputed shell both off
    assert rep.figures["budget"]["budget_error_pct"] == pytest.approx(-100 * 0.01 / 1.01, rel=0.05)


def test_unit_larger_than_bed_fails(make_out, tmp_path):
    rep = run_check(make_out(tmp_path / "out", bed=(11.0, 5.0, 12.0)).path)
    assert not rep.ok
    assert rep.figures["bed"]["units_fitting"] == 0 and rep.figures["bed"]["worst_margin_mm"] < 0
    assert len(_fails(rep, "bed")) == 2


def test_bed_fit_any_orientation(make_out, tmp_path):
    # 12 x 6 x 10 mm units (tab included) fit a 10.5 x 20 x 6.5 bed only when turned
    rep = run_check(make_out(tmp_path / "out", bed=(20.0, 10.5, 6.5)).path)
    assert rep.ok, rep.failures


def test_missing_manifest_raises(tmp_path):
    (tmp_path / "out" / "units").mkdir(parents=True)
    with pytest.raises(OutputError, match="manifest.json"):
        run_check(tmp_path / "out")
    with pytest.raises(OutputError):
        run_check(tmp_path / "nowhere")


def test_malformed_manifest_raises(make_out, tmp_path):
    out = make_out(tmp_path / "out")
    del out.manifest["design"]["connectors"]
    write_manifest(out.path / "manifest.json", out.manifest)
    with pytest.raises(OutputError, match="design.connectors.tolerance"):
        run_check(out.path)


def test_grid_pairs_diagonals_and_wrap():
    cells = {(r, c): f"{r}{c}" for r in range(2) for c in range(3)}
    open_pairs = {frozenset(p) for p in grid_pairs(cells, 2, 3, closed_u=False)}
    assert len(open_pairs) == 4 + 3 + 4
    assert frozenset(("00", "11")) in open_pairs and frozenset(("02", "11")) in open_pairs
    assert frozenset(("00", "02")) not in open_pairs
    closed = {frozenset(p) for p in grid_pairs(cells, 2, 3, closed_u=True)}
    assert frozenset(("00", "02")) in closed and frozenset(("02", "10")) in closed
    assert len(closed) == 6 + 3 + 6
    two = grid_pairs({(0, 0): "a", (0, 1): "b"}, 1, 2, closed_u=True)
    assert two == [("a", "b")]                       # wrap does not count the same pair twice


def test_model_that_cannot_be_rebuilt_is_a_failure(make_out, tmp_path, monkeypatch):
    from brickwork.errors import DesignError

    out = make_out(tmp_path / "out")

    class Broken:
        @classmethod
        def from_manifest(cls, manifest):
            raise DesignError("form.kind", "unknown kind 'blob'")

    import brickwork.model

    monkeypatch.setattr(brickwork.model, "Model", Broken, raising=False)
    rep = run_check(out.path)
    assert not rep.ok
    assert rep.figures["tabs"]["ok"] is False and rep.figures["solids"]["ok"] is True
    assert any(f.startswith("model:") and "form.kind" in f for f in rep.failures)
    assert rep.figures["budget"]["shell_volume_recomputed"] is None


def test_progress_bars_do_not_change_the_result(make_out, tmp_path):
    out = make_out(tmp_path / "out", rows=2, columns=2)
    a, b = run_check(out.path, progress=True), run_check(out.path)
    assert a.ok and b.ok and a.failures == b.failures


def test_recorded_tab_that_is_not_there_fails(make_out, tmp_path):
    out = make_out(tmp_path / "out")
    out.manifest["units"][1]["tabs"] = [{"side": "left", "into": "A1"}, {"side": "top", "into": "Q7"}]
    write_manifest(out.path / "manifest.json", out.manifest)
    rep = run_check(out.path)
    fails = _fails(rep, "tabs")
    assert any("A2->A1" in f and "no tab found" in f for f in fails)
    assert any("A2->Q7" in f and "unknown unit" in f for f in fails)
    assert rep.figures["tabs"]["failing_joints"] == ["A2->A1", "A2->Q7"]
