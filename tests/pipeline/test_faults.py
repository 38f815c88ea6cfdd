"""Faults: a worker that raises, a worker killed, the build killed, and the time limit.

Each case asserts that an existing output folder is byte-for-byte what it was, that no
temporary folder stays behind that the next build would not remove, and that the
build stops instead of hanging (a SIGALRM guard fails the test after 60 s).
"""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from brickwork.cli.main import main
from brickwork.design import load_design
from brickwork.errors import GeometryError, LimitError
from brickwork.pipeline import build

ROOT = Path(__file__).resolve().parents[2]
WALL = ROOT / "examples" / "standard-wall.toml"
ENV = {**os.environ, "PYTHONPATH": os.pathsep.join([str(ROOT), os.environ.get("PYTHONPATH", "")])}


def _files(folder: Path):
    return {p.relative_to(folder).as_posix(): p.read_bytes() for p in sorted(folder.rglob("*")) if p.is_file()}


def _temporaries(folder: Path):
    return sorted(p.name for p in folder.iterdir() if p.name.startswith(".brickwork-tmp"))


@pytest.fixture
def guard():
    """Fail (instead of hanging forever) when a build does not return within 60 s."""
    def alarm(signum, frame):
        raise TimeoutError("the build hung")

    old = signal.signal(signal.SIGALRM, alarm)
    signal.alarm(60)
    yield
    signal.alarm(0)
    signal.signal(signal.SIGALRM, old)


@pytest.fixture
def previous(tmp_path):
    """An output folder from an earlier build, and its bytes."""
    out = tmp_path / "out"
    build(load_design(WALL, {"rows": 1, "columns": 2}), out, workers=1)
    return out, _files(out)


def _patch_unit(monkeypatch, fn):
    """Replace the builder's build_unit (forked workers inherit the patch)."""
    import brickwork.unit.builder as builder

    real = builder.build_unit

    def patched(model, row, col):
        fn(row, col)
        return real(model, row, col)

    monkeypatch.setattr(builder, "build_unit", patched)


def test_worker_that_raises_names_the_unit(tmp_path, monkeypatch, capsys, previous, guard):
    out, before = previous

    def fail(row, col):
        if (row, col) == (1, 2):
            raise GeometryError("B3", "simulated failure in a worker")

    _patch_unit(monkeypatch, fail)
    code = main(["build", str(WALL), "-o", str(out), "--rows", "2", "--columns", "8", "--workers", "2",
                 "--no-progress", "--no-verify"])
    err = capsys.readouterr().err
    assert code == 3
    assert err.count("\n") == 1 and "unit B3" in err and "simulated failure" in err and "Traceback" not in err
    assert _files(out) == before
    assert _temporaries(tmp_path) == []


def test_worker_killed_fails_instead_of_hanging(tmp_path, monkeypatch, previous, guard):
    out, before = previous

    def die(row, col):
        if (row, col) == (0, 5):
            os.kill(os.getpid(), signal.SIGKILL)

    _patch_unit(monkeypatch, die)
    t0 = time.perf_counter()
    with pytest.raises(GeometryError, match="worker process died"):
        build(load_design(WALL, {"rows": 2, "columns": 8}), out, workers=2)
    assert time.perf_counter() - t0 < 30
    assert _files(out) == before
    assert _temporaries(tmp_path) == []


def test_workers_give_the_same_bytes_as_one_process(tmp_path):
    design = load_design(WALL, {"rows": 2, "columns": 8})         # 2 tiles
    build(design, tmp_path / "a", workers=1)
    build(design, tmp_path / "b", workers=2)
    assert _files(tmp_path / "a") == _files(tmp_path / "b")


SLOW_BUILD = """
import sys, time
import brickwork.unit.builder as builder
real = builder.build_unit
def slow(model, row, col):
    time.sleep(0.15)
    return real(model, row, col)
builder.build_unit = slow
from brickwork.cli.main import main
sys.exit(main(sys.argv[1:]))
"""


def test_build_killed_mid_way_leaves_the_old_output(tmp_path, previous, guard):
    """SIGKILL of the main process while units are being written: the old output stays, the
    workers die with it, and the next build removes the temporary folder it left."""
    out, before = previous
    proc = subprocess.Popen([sys.executable, "-c", SLOW_BUILD, "build", str(WALL), "-o", str(out),
                             "--rows", "4", "--columns", "8", "--workers", "2", "--no-progress", "--no-verify"],
                            env=ENV, cwd=tmp_path, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)
    deadline = time.monotonic() + 40
    while time.monotonic() < deadline:                 # wait until some units are written
        tmps = [tmp_path / n for n in _temporaries(tmp_path)]
        if tmps and len(list((tmps[0] / "units").glob("*.stl"))) >= 2:
            break
        assert proc.poll() is None, proc.stderr.read().decode()
        time.sleep(0.05)
    else:
        pytest.fail("the build wrote no units")
    children = subprocess.run(["pgrep", "-P", str(proc.pid)], capture_output=True, text=True).stdout.split()
    assert len(children) == 2                           # the two workers
    proc.kill()
    proc.wait()
    assert _files(out) == before                        # the old output, untouched
    stale = _temporaries(tmp_path)
    assert len(stale) == 1 and f"-{proc.pid}-" in stale[0]
    for _ in range(100):                                # the workers die with the build
        if not any(Path(f"/proc/{c}").exists() and "Z" not in _state(c) for c in children):
            break
        time.sleep(0.05)
    else:
        pytest.fail(f"workers {children} outlived the killed build")
    build(load_design(WALL, {"rows": 1, "columns": 3}), out, workers=1)
    assert _temporaries(tmp_path) == []
    assert sorted(_files(out)) != sorted(before) and "units/A3.stl" in _files(out)
    proc.stderr.close()


def _state(pid: str) -> str:
    try:
        return Path(f"/proc/{pid}/stat").read_text().split(")")[-1].split()[0]
    except OSError:
        return "Z"


# --- time limit -----------------------------------------------------------------

def test_estimate_refuses_an_obviously_long_job(tmp_path, previous, capsys):
    out, before = previous
    with pytest.raises(LimitError) as info:
        build(load_design(WALL, {"rows": 8, "columns": 8}), out, workers=2, max_seconds=0.01)
    assert info.value.key == "max_seconds" and "--max-seconds" in info.value.message
    assert _files(out) == before and _temporaries(tmp_path) == []
    code = main(["build", str(WALL), "-o", str(out), "--max-seconds", "0.01", "--no-progress"])
    err = capsys.readouterr().err
    assert code == 2 and err.count("\n") == 1 and "max_seconds" in err
    assert _files(out) == before


@pytest.mark.parametrize("workers", [1, 2])
def test_build_past_the_limit_is_stopped(tmp_path, monkeypatch, previous, guard, workers):
    out, before = previous
    _patch_unit(monkeypatch, lambda row, col: time.sleep(0.1))
    t0 = time.perf_counter()
    with pytest.raises(LimitError, match="ran longer than the limit of 0.5 s"):
        build(load_design(WALL, {"rows": 2, "columns": 8}), out, workers=workers, max_seconds=0.5)
    assert time.perf_counter() - t0 < 10
    assert _files(out) == before and _temporaries(tmp_path) == []


def test_no_time_limit(tmp_path):
    build(load_design(WALL, {"rows": 1, "columns": 2}), tmp_path / "o", workers=1, max_seconds=0)
    assert (tmp_path / "o" / "manifest.json").is_file()
