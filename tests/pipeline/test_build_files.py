"""Determinism, atomic output and the CLI end to end."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from brickwork.cli.main import main
from brickwork.design import load_design
from brickwork.errors import GeometryError, OutputError
from brickwork.pipeline import build

EXAMPLES = Path(__file__).resolve().parents[2] / "examples"


def _files(folder: Path):
    return {p.relative_to(folder).as_posix(): p.read_bytes() for p in sorted(folder.rglob("*")) if p.is_file()}


def test_same_design_same_bytes_any_worker_count(tmp_path):
    design = load_design(EXAMPLES / "non-standard-wall.toml", {"rows": 2, "columns": 3})
    build(design, tmp_path / "a", workers=1)
    build(design, tmp_path / "b", workers=2)
    a, b = _files(tmp_path / "a"), _files(tmp_path / "b")
    assert a.keys() == b.keys() and sum(k.startswith("units/") for k in a) == 6 and "manifest.json" in a
    assert a == b


def test_failed_build_leaves_output_untouched(tmp_path, monkeypatch):
    design = load_design(EXAMPLES / "standard-wall.toml", {"rows": 2, "columns": 2})
    out = tmp_path / "out"
    build(design, out, workers=1)
    before = _files(out)

    import brickwork.unit.builder as builder

    real = builder.build_unit

    def broken(model, row, col):
        if (row, col) == (1, 1):
            raise GeometryError("B2", "simulated failure")
        return real(model, row, col)

    monkeypatch.setattr(builder, "build_unit", broken)
    with pytest.raises(GeometryError, match="B2"):
        build(load_design(EXAMPLES / "standard-wall.toml", {"rows": 2, "columns": 3}), out, workers=1)
    assert _files(out) == before
    assert not [p for p in tmp_path.iterdir() if p.name.startswith(".brickwork-tmp")]


def test_output_path_that_is_a_file(tmp_path):
    f = tmp_path / "taken"
    f.write_text("x")
    with pytest.raises(OutputError, match="is a file"):
        build(load_design(EXAMPLES / "standard-wall.toml", {"rows": 1, "columns": 2}), f, workers=1)
    assert f.read_text() == "x"


def test_stale_temporary_folder_is_cleaned(tmp_path):
    stale = tmp_path / ".brickwork-tmp-out-999999999-deadbeef"
    (stale / "units").mkdir(parents=True)
    build(load_design(EXAMPLES / "standard-wall.toml", {"rows": 1, "columns": 2}), tmp_path / "out", workers=1)
    assert not stale.exists()


def test_cli_build_then_check(tmp_path, capsys):
    out = tmp_path / "wall"
    assert main(["build", str(EXAMPLES / "standard-wall.toml"), "-o", str(out), "--rows", "2",
                 "--columns", "4", "--no-progress"]) == 0
    text = capsys.readouterr().out
    assert "built 8 units" in text and "BLE 1" in text
    assert main(["check", str(out)]) == 0
    capsys.readouterr()
    assert main(["check", str(out), "--json"]) == 0
    report = json.loads(capsys.readouterr().out)
    assert report["ok"] is True


def test_cli_check_detects_a_broken_file(tmp_path, capsys):
    out = tmp_path / "wall"
    assert main(["build", str(EXAMPLES / "standard-wall.toml"), "-o", str(out), "--rows", "2",
                 "--columns", "2", "--no-progress"]) == 0
    stl = out / "units" / "A1.stl"
    data = bytearray(stl.read_bytes())
    stl.write_bytes(bytes(data[: len(data) // 2]))
    assert main(["check", str(out)]) == 1
    assert main(["check", str(tmp_path / "nothing-here")]) == 2


def test_cli_bad_geometry_is_a_design_error(tmp_path, capsys):
    """A thickness beyond what the curvature allows: exit 2, a message naming the key, nothing written."""
    out = tmp_path / "o"
    ring = (EXAMPLES / "ring-wall.toml").read_text().replace("thickness = 10", "thickness = 10\nflip = true")
    design = tmp_path / "inward-ring.toml"
    design.write_text(ring)  # offset towards the axis of a ring of radius 125..150 mm
    code = main(["build", str(design), "-o", str(out), "--thickness", "140", "--rows", "1",
                 "--columns", "3", "--no-progress"])
    err = capsys.readouterr().err
    assert code == 2 and "unit.thickness" in err and "Traceback" not in err
    assert not out.exists()
    assert not [p for p in tmp_path.iterdir() if p.name.startswith(".brickwork-tmp")]


def test_cli_too_many_columns_for_tabs(tmp_path, capsys):
    out = tmp_path / "o"
    code = main(["build", str(EXAMPLES / "standard-wall.toml"), "-o", str(out), "--columns", "60", "--no-progress"])
    err = capsys.readouterr().err
    assert code == 2 and "grid" in err and "fewer rows/columns" in err
    assert not out.exists()
