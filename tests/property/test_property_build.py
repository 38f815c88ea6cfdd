"""Property tests: random but sensible designs of every form kind build into units that pass
``brickwork check``.

A ``DesignError`` (input the tool refuses with a message, e.g. cells too small for the tabs
or a unit too thick for the curvature) is an accepted outcome: the example is rejected and
counted. Anything else must build, and ``run_check(out).ok`` must hold; on failure the
assertion message holds the design TOML and the check's failures (save it under
tests/designs/ to keep it as a regression).
"""

from __future__ import annotations

import filecmp
from pathlib import Path

import pytest
from hypothesis import assume, event, given, note

from property_designs import FORMS, STATS, build_and_check, designs, to_toml


def _check_design(raw, kind):
    outcome = build_and_check(raw)
    note(outcome.toml)
    STATS[f"{kind}: {outcome.kind}"] += 1
    if outcome.kind == "rejected":
        event(f"rejected ({outcome.error.key})")
        STATS[f"{kind}: rejected by {outcome.error.key}"] += 1
        assume(False)
    event(outcome.kind)
    assert outcome.kind == "ok", outcome.message()


@given(raw=designs(FORMS["quad-corners"]))
def test_quad_corners_build_and_check(raw):
    _check_design(raw, "quad-corners")


@given(raw=designs(FORMS["quad-edges"]))
def test_quad_edges_build_and_check(raw):
    _check_design(raw, "quad-edges")


@given(raw=designs(FORMS["two-curves"]))
def test_two_curves_build_and_check(raw):
    _check_design(raw, "two-curves")


@given(raw=designs(FORMS["surface-quadric"]))
def test_nurbs_saddle_and_dome_build_and_check(raw):
    _check_design(raw, "surface-quadric")


@given(raw=designs(FORMS["surface-bulged-wall"]))
def test_nurbs_bulged_wall_build_and_check(raw):
    _check_design(raw, "surface-bulged-wall")


@given(raw=designs(FORMS["quad-corners"], tolerance=0.0))
def test_zero_tolerance_is_refused_with_a_clear_message(raw):
    """A zero clearance can be neither printed nor verified: the build refuses it, naming the key."""
    outcome = build_and_check(raw)
    assert outcome.kind == "rejected", outcome.message()
    assert outcome.error.key in ("connectors.tolerance", "unit.thickness", "grid", "unit.void", "unit.label")


# ---------------------------------------------------------------------------
# determinism across worker counts
# ---------------------------------------------------------------------------

SMALL_DESIGN = {
    "name": "determinism",
    "units": "mm",
    "form": {"kind": "quad", "corners": [[0, 0, 0], [250, 0, 0], [240, 25, 170], [15, -10, 180]]},
    # 4 x 5 = 20 units: two tiles of 4 x 4 cells, so workers=2 really uses two processes
    "grid": {"rows": 4, "columns": 5},
    "unit": {"thickness": 10, "void": True, "label": "back", "allow_unlabelled": True},
    "connectors": {"tolerance": 0.2},
    "printer": {"profile": "generic-fdm"},
}


def _tree(root: Path):
    return sorted(p.relative_to(root).as_posix() for p in root.rglob("*") if p.is_file())


def test_workers_1_and_2_give_identical_files(tmp_path):
    from brickwork.design import load_design
    from brickwork.pipeline import TILE, build

    rows, cols = SMALL_DESIGN["grid"]["rows"], SMALL_DESIGN["grid"]["columns"]
    assert rows * cols > TILE * TILE, "the design must span more than one task"
    path = tmp_path / "design.toml"
    path.write_text(to_toml(SMALL_DESIGN), encoding="utf-8")
    design = load_design(path, {})
    build(design, tmp_path / "w1", workers=1)
    build(design, tmp_path / "w2", workers=2)
    t1, t2 = _tree(tmp_path / "w1"), _tree(tmp_path / "w2")
    assert t1 == t2
    assert "manifest.json" in t1 and len([p for p in t1 if p.endswith(".stl")]) == rows * cols
    differ = [p for p in t1 if not filecmp.cmp(tmp_path / "w1" / p, tmp_path / "w2" / p, shallow=False)]
    assert not differ, f"files differ between workers=1 and workers=2: {differ}"
