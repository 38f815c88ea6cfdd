"""Every example design (and the built-in default) builds and passes `brickwork check`."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from brickwork.typology import TYPOLOGIES
from brickwork.verify.check import run_check

EXAMPLES = Path(__file__).resolve().parents[2] / "examples"

NAMES = [None] + sorted(p.stem for p in EXAMPLES.glob("*.toml"))
# name -> reason, for examples known to fail (strict: an XPASS fails); none now. The per-side
# fit check once found the default and shell examples 3-4 % loose on one tab side (fixed in
# brickwork/unit/connectors.py: _swept_sections).
KNOWN_FIT_FAILURES: dict = {}


def _example_params():
    for n in NAMES:
        marks = [pytest.mark.xfail(strict=True, reason=KNOWN_FIT_FAILURES[n])] if n in KNOWN_FIT_FAILURES else []
        yield pytest.param(n, id=n or "default", marks=marks)


@pytest.mark.parametrize("name", list(_example_params()))
def test_example_builds_and_checks(built, name):
    out = built(name)
    report = run_check(out)
    assert report.ok, "\n".join(report.failures)
    manifest = json.loads((out / "manifest.json").read_text())
    rows, cols = manifest["grid"]["rows"], manifest["grid"]["columns"]
    assert len(manifest["units"]) == rows * cols
    assert len(list((out / "units").glob("*.stl"))) == rows * cols
    f = report.figures
    assert f["solids"]["closed_manifold"] == rows * cols
    assert f["overlaps"]["worst_overlap_ratio"] <= 1e-9
    tol = manifest["design"]["connectors"]["tolerance"]
    assert 0.97 * tol <= f["tabs"]["min_clearance"] <= f["tabs"]["max_clearance"] <= 1.03 * tol
    assert abs(f["budget"]["budget_error_pct"]) <= 0.5
    # every unit has the manifest fields the issue names
    for u in manifest["units"]:
        assert {"id", "row", "column", "typology", "file", "volume", "bbox", "neighbours",
                "insertion_direction", "order"} <= set(u)
        assert u["typology"] in TYPOLOGIES
        assert abs(sum(x * x for x in u["insertion_direction"]) - 1.0) < 1e-7  # 9 significant digits


def test_thesis_standard_wall(built):
    """The thesis's 8 x 16 in wall: 64 units of 2 x 1 in, the nine typologies in their places."""
    out = built("standard-wall")
    m = json.loads((out / "manifest.json").read_text())
    counts = {}
    for u in m["units"]:
        counts[u["typology"]] = counts.get(u["typology"], 0) + 1
    assert counts == {"TLE": 1, "TIB": 6, "TRE": 1, "MLE": 6, "IB": 36, "MRE": 6, "BLE": 1, "BIB": 6, "BRE": 1}
    by_id = {u["id"]: u for u in m["units"]}
    assert by_id["A1"]["typology"] == "BLE" and by_id["H8"]["typology"] == "TRE"
    assert by_id["A1"]["neighbours"] == {"left": None, "right": "A2", "below": None, "above": "B1"}
    # a unit without tabs (top right) is exactly 2 x 1 x 1 in
    lo, hi = by_id["H8"]["bbox"]
    ext = sorted(h - l for l, h in zip(lo, hi))
    assert ext == pytest.approx([25.4, 25.4, 50.8], abs=1e-3)
    # the placement order is bottom row first, left to right
    assert [u["id"] for u in m["units"]][:3] == ["A1", "A2", "A3"]
    assert [u["order"] for u in m["units"]] == list(range(64))


def test_ring_wraps_and_closes(built):
    out = built("ring-wall")
    m = json.loads((out / "manifest.json").read_text())
    assert m["grid"]["closed_u"] is True
    assert m["assembly"]["ring_closure"]
    assert all(u["typology"] in ("TIB", "IB", "BIB") for u in m["units"])
    last = next(u for u in m["units"] if u["id"] == "A12")
    assert last["neighbours"]["right"] == "A1"
    assert {"side": "right", "into": "A1"} in last["tabs"]


def test_inch_output(built, tmp_path):
    """Files written in inches are read back and checked in inches."""
    out = built("standard-wall", output_units="in")
    m = json.loads((out / "manifest.json").read_text())
    assert m["length_unit"] == "in"
    lo, hi = next(u for u in m["units"] if u["id"] == "H8")["bbox"]
    assert sorted(h - l for l, h in zip(lo, hi)) == pytest.approx([1.0, 1.0, 2.0], abs=1e-5)
    assert run_check(out).ok
