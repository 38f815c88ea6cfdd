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
    # fixed means: it builds and passes the check, or it is refused with a clear DesignError
    # (a design brickwork cannot make, such as a fold along a joint or a clearance below what
    # a float32 STL can hold)
    if outcome.kind == "rejected":
        assert outcome.error.key and outcome.error.message, f"{path.name}: a rejection must name the key"
        return
    assert outcome.kind == "ok", f"{path.name}: " + outcome.message()
