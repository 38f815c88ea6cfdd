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


# ---------------------------------------------------------------------------
# the bulk suite (issue 4: at least 500 generated designs in the normal test suite)
# ---------------------------------------------------------------------------
# Tiny grids (1-3 rows and columns), every desktop printer profile, the printer's own
# tolerance or a drawn one, workers=1, no deliverables (plates, rhino, glb, guide): every
# check family of run_check still runs on the units and the manifest. Each kind is split
# into shards (separate test functions with their own seed in the CI profile) so that
# pytest-xdist spreads them over the cores. conftest.py adds the "<kind>: ok" counts of
# every worker and fails the session when the whole bulk suite ran in the CI profile with
# fewer than BULK_MIN_OK designs built and checked (refusals do not count).

import os
import re

import hypothesis
from hypothesis import settings

from property_designs import DESKTOP_PRINTERS, no_deliverables

BULK_MIN_OK = 500
# kind -> (shards, valid examples per shard in the CI profile); sum = 552 designs
BULK = {
    "quad-corners": (6, 25),
    "quad-edges": (4, 22),
    "two-curves": (6, 24),
    "surface-bulged-wall": (5, 22),
    "surface-quadric": (2, 15),
    "ring": (2, 15),
}
BULK_SHARDS = sum(n for n, _ in BULK.values())

# Failures already saved in tests/designs/ (strict xfail in test_regressions.py): a generated
# design whose every check failure matches one of these is counted as "known failure" (it does
# not count toward BULK_MIN_OK); any other failure fails the test.
KNOWN_BULK_FAILURES: dict = {
    # (empty. Fixed: pinched-mesh-two-curves-02/03 and unit-fell-apart-two-curves-02, the pocket
    # crossing itself at a concave polyline corner; unit-fell-apart-two-curves-03, a label sized
    # past its pocket. Add a class here only with its saved design.)
}


def _bulk_check(raw, kind):
    outcome = build_and_check(raw, skip=no_deliverables())
    note(outcome.toml)
    STATS["bulk tests: examples"] += 1
    STATS[f"bulk {kind}: {outcome.kind}"] += 1
    if outcome.kind == "rejected":
        STATS[f"bulk {kind}: rejected by {outcome.error.key}"] += 1
        assume(False)
    if outcome.kind in ("failed", "crashed"):
        texts = outcome.failures if outcome.kind == "failed" else [repr(outcome.error)]
        known = [name for name, rx in KNOWN_BULK_FAILURES.items()
                 if texts and all(rx.match(f) for f in texts)]
        if known:
            STATS[f"bulk {kind}: known failure {known[0]}"] += 1
            assume(False)
    assert outcome.kind == "ok", outcome.message()
    STATS["bulk: built and checked"] += 1


def _bulk_test(kind, shard, examples):
    strategy = designs(FORMS[kind], tiny=True, printers=DESKTOP_PRINTERS)

    @given(raw=strategy)
    def test(raw):
        _bulk_check(raw, kind)

    if os.environ.get("HYPOTHESIS_PROFILE", "ci") == "ci":
        # derandomize would give every shard of a kind the same examples: one seed each
        test = settings(max_examples=examples)(test)
        test = hypothesis.seed(1000 * (1 + list(BULK).index(kind)) + shard)(test)
    name = f"test_bulk_{kind.replace('-', '_')}_{shard:02d}"
    test.__name__ = test.__qualname__ = name

    def run():
        STATS["bulk tests: run"] += 1
        test()
    run.__name__ = run.__qualname__ = name
    run.__doc__ = f"{examples} tiny {kind} designs (shard {shard}) build and pass every check family."
    return name, run


for _kind, (_shards, _examples) in BULK.items():
    for _shard in range(_shards):
        _name, _fn = _bulk_test(_kind, _shard, _examples)
        globals()[_name] = _fn


@given(raw=designs(FORMS["quad-corners"], tiny=True, concrete=True))
@settings(max_examples=10)
def test_bulk_concrete_quads_build_and_check(raw):
    outcome = build_and_check(raw, skip=no_deliverables())
    note(outcome.toml)
    STATS[f"bulk concrete: {outcome.kind}"] += 1
    assume(outcome.kind != "rejected")
    assert outcome.kind == "ok", outcome.message()
