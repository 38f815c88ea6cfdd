"""The command line, with fake pipeline / verify modules (brickwork.cli)."""

from __future__ import annotations

import json
import os
import subprocess
import sys
import types
from dataclasses import dataclass, field
from pathlib import Path

import pytest

from brickwork.cli import build as build_cmd
from brickwork.cli.main import main
from brickwork.errors import GeometryError, OutputError

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "design"))
from test_design_schema import BAD, RECT  # noqa: E402

ROOT = Path(__file__).resolve().parents[2]
# the checkout first on the path, whatever the state of the editable install
ENV = {**os.environ, "PYTHONPATH": os.pathsep.join([str(ROOT), os.environ.get("PYTHONPATH", "")])}


@dataclass
class FakeBuildReport:
    units: int
    typology_counts: dict
    volume: float
    seconds: float
    out_dir: Path
    notes: list = field(default_factory=list)


@dataclass
class FakeCheckReport:
    ok: bool
    figures: dict
    failures: list


@pytest.fixture
def fake_pipeline(monkeypatch):
    calls = []
    module = types.ModuleType("brickwork.pipeline")

    def build(design, out_dir, workers=None, progress=False, verify=False):
        calls.append({"design": design, "out_dir": Path(out_dir), "workers": workers, "progress": progress,
                      "verify": verify})
        n = design.grid.rows * design.grid.columns
        return FakeBuildReport(units=n, typology_counts={"IB": n - 8, "BLE": 1, "TLE": 1, "TIB": 6},
                               volume=16387.064, seconds=1.25, out_dir=Path(out_dir),
                               notes=["3 labels were shortened"])

    module.build = build
    monkeypatch.setitem(sys.modules, "brickwork.pipeline", module)
    return calls


@pytest.fixture
def fake_check(monkeypatch):
    state = {"report": FakeCheckReport(True, {"units": 64, "max_gap_mm": 0.0123456789}, []), "calls": []}
    module = types.ModuleType("brickwork.verify.check")

    def run_check(out_dir, progress=False, workers=1):
        state["calls"].append(out_dir)
        if isinstance(state["report"], Exception):
            raise state["report"]
        return state["report"]

    module.run_check = run_check
    monkeypatch.setitem(sys.modules, "brickwork.verify.check", module)
    return state


def test_build_summary(tmp_path, monkeypatch, capsys, fake_pipeline):
    monkeypatch.chdir(tmp_path)
    (tmp_path / "w.toml").write_text(RECT)
    assert main(["build", "w.toml", "--workers", "2", "--no-progress"]) == 0
    call = fake_pipeline[0]
    assert call["out_dir"] == Path("out") / "wall"
    assert call["workers"] == 2 and call["progress"] is False
    out = capsys.readouterr().out
    assert "built 64 units" in out
    assert "TLE 1  TIB 6  IB 56  BLE 1" in out                  # thesis order
    assert "1 in^3" in out and "16,387 mm^3" in out          # 16387.064 mm^3 = 1 in^3
    assert "1.2 s" in out or "1.3 s" in out
    assert str(Path("out") / "wall") in out
    assert "note: 3 labels were shortened" in out


def test_build_overrides_and_output(tmp_path, capsys, fake_pipeline):
    (tmp_path / "w.toml").write_text(RECT)
    out = tmp_path / "here"
    rc = main(["build", str(tmp_path / "w.toml"), "-o", str(out), "--rows", "2", "--columns", "3",
               "--thickness", "2", "--tolerance", "0.01", "--output-units", "in", "--max-units", "10"])
    assert rc == 0
    d = fake_pipeline[0]["design"]
    assert (d.grid.rows, d.grid.columns) == (2, 3)
    assert d.unit.thickness == pytest.approx(50.8)
    assert d.connectors.tolerance == pytest.approx(0.254)
    assert d.output_units == "in"
    assert fake_pipeline[0]["out_dir"] == out
    assert fake_pipeline[0]["progress"] is False            # stderr is not a TTY under pytest


def test_build_default_design(tmp_path, monkeypatch, capsys, fake_pipeline):
    monkeypatch.chdir(tmp_path)
    assert main(["build", "--no-progress"]) == 0
    assert fake_pipeline[0]["out_dir"] == Path("out") / "semi-enclosed-shell"
    assert fake_pipeline[0]["design"].source is None
    assert "mm^3" in capsys.readouterr().out


def test_progress_only_on_tty(tmp_path, monkeypatch, fake_pipeline):
    monkeypatch.chdir(tmp_path)
    monkeypatch.setattr(sys.stderr, "isatty", lambda: True, raising=False)
    main(["build"])
    main(["build", "--no-progress"])
    assert [c["progress"] for c in fake_pipeline] == [True, False]


def test_max_units_cli(tmp_path, monkeypatch, capsys, fake_pipeline):
    monkeypatch.chdir(tmp_path)
    (tmp_path / "w.toml").write_text(RECT)
    assert main(["build", "w.toml", "--rows", "600", "--columns", "600"]) == 2
    assert "--max-units" in capsys.readouterr().err
    assert main(["build", "w.toml", "--rows", "600", "--columns", "600", "--max-units", "360000"]) == 0


@pytest.mark.parametrize("text,key,expect", [b[1:] for b in BAD], ids=[b[0] for b in BAD])
def test_bad_design_exit_2(tmp_path, monkeypatch, capsys, fake_pipeline, text, key, expect):
    monkeypatch.chdir(tmp_path)
    (tmp_path / "bad.toml").write_text(text)
    assert main(["build", "bad.toml"]) == 2
    captured = capsys.readouterr()
    err = captured.err
    assert err.startswith("brickwork: error: ")
    assert err.count("\n") == 1                                 # one line
    assert "Traceback" not in err
    assert key in err
    assert fake_pipeline == []
    assert not (tmp_path / "out").exists()
    assert sorted(p.name for p in tmp_path.iterdir()) == ["bad.toml"]


def test_missing_design_file(tmp_path, monkeypatch, capsys, fake_pipeline):
    monkeypatch.chdir(tmp_path)
    assert main(["build", "nope.toml"]) == 2
    assert "no such file" in capsys.readouterr().err
    assert not (tmp_path / "out").exists()


def test_usage_errors(capsys):
    assert main(["build", "--rows", "many"]) == 2
    assert main(["build", "--workers", "0"]) == 2
    assert main([]) == 2
    assert main(["explode"]) == 2
    assert main(["--help"]) == 0
    assert "build" in capsys.readouterr().out


def test_geometry_and_output_errors(tmp_path, monkeypatch, capsys):
    def boom(exc):
        def build(design, out_dir, workers=None, progress=False, **options):
            raise exc
        return build

    monkeypatch.chdir(tmp_path)
    monkeypatch.setattr(build_cmd, "pipeline_build", boom(GeometryError("B3", "tab does not fit")))
    assert main(["build"]) == 3
    assert capsys.readouterr().err == "brickwork: error: unit B3: tab does not fit\n"
    monkeypatch.setattr(build_cmd, "pipeline_build", boom(OutputError("cannot write out/x: read-only")))
    assert main(["build"]) == 2
    assert capsys.readouterr().err == "brickwork: error: cannot write out/x: read-only\n"


def test_check_ok(tmp_path, capsys, fake_check):
    assert main(["check", str(tmp_path)]) == 0
    out = capsys.readouterr().out
    assert "units: 64\n" in out and "max_gap_mm: 0.0123457\n" in out
    assert fake_check["calls"] == [tmp_path]


def test_check_json_and_failure(tmp_path, capsys, fake_check):
    fake_check["report"] = FakeCheckReport(False, {"units": 63}, ["A1.stl missing"])
    assert main(["check", str(tmp_path), "--json"]) == 1
    data = json.loads(capsys.readouterr().out)
    assert data == {"ok": False, "figures": {"units": 63}, "failures": ["A1.stl missing"], "warnings": []}
    assert main(["check", str(tmp_path)]) == 1
    out = capsys.readouterr().out
    assert "FAIL: A1.stl missing" in out


def test_check_unreadable(tmp_path, capsys, fake_check):
    fake_check["report"] = OutputError(f"{tmp_path / 'nope'}: no manifest.json")
    assert main(["check", str(tmp_path / "nope")]) == 2
    err = capsys.readouterr().err
    assert err.startswith("brickwork: error: ") and "manifest.json" in err


def test_python_dash_m_help():
    res = subprocess.run([sys.executable, "-m", "brickwork", "--help"], capture_output=True, text=True,
                         cwd=ROOT, timeout=60, env=ENV)
    assert res.returncode == 0 and "build" in res.stdout and "check" in res.stdout
    # --help must not import the heavy modules
    res = subprocess.run([sys.executable, "-c",
                          "import sys\nfrom brickwork.cli.main import main\n"
                          "try:\n    main(['build', '--help'])\nexcept SystemExit:\n    pass\n"
                          "bad = [m for m in ('brickwork.pipeline', 'brickwork.verify.check', 'numpy', "
                          "'trimesh', 'manifold3d') if m in sys.modules]\nprint('HEAVY', bad)"],
                         capture_output=True, text=True, cwd=ROOT, timeout=60, env=ENV)
    assert "HEAVY []" in res.stdout, res.stdout + res.stderr


def test_python_dash_m_bad_design(tmp_path):
    (tmp_path / "bad.toml").write_text(RECT.replace("rows = 8", "rows = 0"))
    res = subprocess.run([sys.executable, "-m", "brickwork", "build", "bad.toml"], capture_output=True,
                         text=True, cwd=tmp_path, timeout=60, env=ENV)
    assert res.returncode == 2
    assert res.stderr == "brickwork: error: grid.rows: must be at least 1, got 0\n"
    assert not (tmp_path / "out").exists()
