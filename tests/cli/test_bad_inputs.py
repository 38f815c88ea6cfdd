"""Every bad input of docs/bad-inputs.md: exit 2, one line naming the key or file, nothing written.

The cases live in bad_inputs.py; the document is generated from them and must match
(``BRICKWORK_WRITE_DOCS=1`` rewrites it).
"""

from __future__ import annotations

import contextlib
import io
import os
from pathlib import Path

import pytest

from bad_inputs import CASES, EXAMPLES, render
from brickwork.cli.main import main

ROOT = Path(__file__).resolve().parents[2]
DOC = ROOT / "docs" / "bad-inputs.md"
PREFIX = "brickwork: error: "


def _tree(folder: Path) -> dict:
    return {p.relative_to(folder).as_posix(): (p.read_bytes() if p.is_file() else None)
            for p in sorted(folder.rglob("*"))}


@pytest.fixture(scope="module")
def existing_out(tmp_path_factory):
    """An output folder written by a real build before the bad inputs are tried."""
    from brickwork.design import load_design
    from brickwork.pipeline import build

    out = tmp_path_factory.mktemp("existing") / "out"
    build(load_design(EXAMPLES / "standard-wall.toml", {"rows": 1, "columns": 2}), out, workers=1)
    return out, _tree(out)


def test_enough_cases():
    assert len(CASES) >= 40
    assert len({c.id for c in CASES}) == len(CASES)


def run_case(case, work: Path, out: Path, before: dict) -> tuple[str, str, str, int]:
    """Run one case in ``work`` against the existing output ``out``; assert every promise;
    returns its table row (id, input, message with DIR/OUT for the folders, exit code)."""
    work.mkdir()
    old = Path.cwd()
    os.chdir(work)
    try:
        argv = case.setup(work)
        target = out if case.out is None else (Path(case.out) if case.out.startswith("/") else work / case.out)
        inputs = _tree(work)
        buf, sink = io.StringIO(), io.StringIO()
        with contextlib.redirect_stderr(buf), contextlib.redirect_stdout(sink):
            code = main(argv + ["-o", str(target), "--no-progress", "--workers", "1"])
    finally:
        os.chdir(old)
    err = buf.getvalue()
    assert code == 2, err
    assert err.endswith("\n") and err.count("\n") == 1, err
    assert err.startswith(PREFIX) and "Traceback" not in err
    assert case.key in err, err
    assert _tree(out) == before                           # the existing output, byte for byte
    assert _tree(work) == inputs                          # nothing written next to the inputs
    assert not [p for p in out.parent.iterdir() if p.name.startswith(".brickwork-tmp")]
    message = err[len(PREFIX):-1].replace(str(work), "DIR").replace(str(out), "OUT")
    return case.id, case.input, message, code


@pytest.mark.parametrize("case", CASES, ids=[c.id for c in CASES])
def test_bad_input(case, tmp_path, existing_out):
    run_case(case, tmp_path / "work", *existing_out)


def test_doc_matches_the_cases(tmp_path, existing_out):
    """docs/bad-inputs.md is the table of the cases (all run again here, so that the table holds
    the messages of this checkout whatever the test order or distribution)."""
    rows = [run_case(c, tmp_path / f"w{i}", *existing_out) for i, c in enumerate(CASES)]
    text = render(rows)
    if os.environ.get("BRICKWORK_WRITE_DOCS") == "1":
        DOC.parent.mkdir(exist_ok=True)
        DOC.write_text(text, encoding="utf-8")
    assert DOC.is_file(), "docs/bad-inputs.md is missing: run with BRICKWORK_WRITE_DOCS=1"
    assert DOC.read_text(encoding="utf-8") == text, "docs/bad-inputs.md is out of date: run with BRICKWORK_WRITE_DOCS=1"
