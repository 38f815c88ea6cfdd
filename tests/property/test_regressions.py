"""Every design in tests/designs/ must build and pass ``brickwork check``.

The files are designs that property tests (test_property_build.py) found failing. Those that
still fail are listed in KNOWN_FAILURES with the failure seen when they were saved; they are
marked xfail(strict=True), so a fix turns them into XPASS -> remove the entry then.
"""

from __future__ import annotations

from pathlib import Path

import pytest

from property_designs import build_and_check

DESIGNS = Path(__file__).resolve().parents[1] / "designs"

# file name -> reason (the failure observed when the design was saved)
KNOWN_FAILURES: dict[str, str] = {
    "budget-mismatch-two-curves-01.toml":
        "(failed): overlap: A1/A2 overlap by 47.8 mm^3 (8.60e-04 of the smaller unit, limit 1e-09); tabs: A1->A2: clearance 0 mm is too tight (tolerance 0.087493 mm, accepted 0.08487..0.09012 mm); tabs: A2->A3: clearance 0.000686 mm is ...",
    "neighbour-overlap-quad-edges-01.toml":
        "(failed): overlap: A2/A3 overlap by 155 mm^3 (1.36e-03 of the smaller unit, limit 1e-09); tabs: A2->A3: clearance 0 mm is too tight (tolerance 0.0285242 mm, accepted 0.02767..0.02938 mm)",
    "neighbour-overlap-surface-bulged-wall-01.toml":
        "(failed): overlap: B3/C3 overlap by 24.4 mm^3 (2.15e-04 of the smaller unit, limit 1e-09); tabs: B3->C3: clearance 0 mm is too tight (tolerance 0.0153924 mm, accepted 0.01493..0.01585 mm); assembly: C3 hits B3 at s=0.0003078 mm...",
    "neighbour-overlap-surface-quadric-01.toml":
        "(failed): overlap: C1/C2 overlap by 55.6 mm^3 (8.77e-04 of the smaller unit, limit 1e-09); tabs: C1->C2: clearance 0 mm is too tight (tolerance 0.0980186 mm, accepted 0.09508..0.101 mm)",
    "neighbour-overlap-two-curves-01.toml":
        "(failed): overlap: A4/A5 overlap by 2.32 mm^3 (8.97e-06 of the smaller unit, limit 1e-09); tabs: A4->A5: clearance 0.01988 mm is too tight (tolerance 0.277774 mm, accepted 0.2694..0.2861 mm)",
    "no-insertion-direction-two-curves-01.toml":
        "(crashed): GeometryError('unit B1: no straight insertion direction avoids the units already placed (worst face conflict 0.0119); use more columns or rows')",
    "pinched-mesh-two-curves-01.toml":
        "(crashed): GeometryError('unit A1: the mesh stays pinched (not closed after float32 rounding) whatever the notch construction; try other rows/columns')",
    "tab-clearance-far-too-tight-surface-bulged-wall-01.toml":
        "(failed): tabs: A1->A2: clearance 0.009222 mm is too tight (tolerance 0.076454 mm, accepted 0.07416..0.07875 mm); tabs: A2->A3: clearance 0.008246 mm is too tight (tolerance 0.076454 mm, accepted 0.07416..0.07875 mm)",
    "tab-clearance-far-too-tight-two-curves-01.toml":
        "(failed): tabs: A1->A2: clearance 0 mm is too tight (tolerance 0.10351 mm, accepted 0.1004..0.1066 mm)",
    "tab-clearance-slightly-tight-quad-edges-01.toml":
        "(failed): tabs: A2->B2: clearance 0.06268 mm is too tight (tolerance 0.065559 mm, accepted 0.06359..0.06753 mm); tabs: B2->C2: clearance 0.06351 mm is too tight (tolerance 0.065559 mm, accepted 0.06359..0.06753 mm)",
    "tab-clearance-slightly-tight-two-curves-01.toml":
        "(failed): tabs: A2->B2: clearance 0.1872 mm is too tight (tolerance 0.201193 mm, accepted 0.1952..0.2072 mm)",
    "tiny-tolerance-tight-surface-quadric-01.toml":
        "(failed): tabs: A1->A2: clearance 0.001854 mm is too tight (tolerance 0.0020066 mm, accepted 0.001946..0.002067 mm); tabs: A1->B1: clearance 0.001871 mm is too tight (tolerance 0.0020066 mm, accepted 0.001946..0.002067 mm); tab...",
    "tiny-tolerance-tight-two-curves-01.toml":
        "(failed): tabs: A1->A2: clearance 0 mm is too tight (tolerance 0.001 mm, accepted 0.00097..0.00103 mm)",
    "unit-fell-apart-two-curves-01.toml":
        "(crashed): GeometryError('unit C1: the unit fell apart into 2 pieces (a notch, pocket or label cut through it)')",
    "zero-tolerance-check-crash-quad-corners-01.toml":
        "(crashed): ZeroDivisionError('float division by zero')",
}


def _cases():
    for path in sorted(DESIGNS.glob("*.toml")):
        marks = []
        if path.name in KNOWN_FAILURES:
            marks.append(pytest.mark.xfail(strict=True, reason=KNOWN_FAILURES[path.name]))
        yield pytest.param(path, id=path.stem, marks=marks)


@pytest.mark.parametrize("path", list(_cases()))
def test_saved_design_builds_and_checks(path, tmp_path):
    import tomllib

    raw = tomllib.loads(path.read_text(encoding="utf-8"))
    outcome = build_and_check(raw, workdir=tmp_path)
    assert outcome.kind == "ok", f"{path.name}: " + outcome.message()
