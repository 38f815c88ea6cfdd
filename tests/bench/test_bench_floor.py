"""bench/bench_floor.py records the builder's manifold3d calls and replays them alone: on a
small wall the replay must run, give the builder's volumes and print the bound."""

import importlib.util
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]


def _load():
    spec = importlib.util.spec_from_file_location("bench_floor", ROOT / "bench" / "bench_floor.py")
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


def test_replay_matches_the_builder_and_prints_the_bound(capsys):
    bench_floor = _load()
    assert bench_floor.main(["--units", "100", "--sample", "30", "--reps", "1"]) == 0
    out = capsys.readouterr().out
    assert "manifold3d alone (replay, best)" in out
    assert "ctor" in out and "batch_boolean" in out
    bound = int(out.split("if everything else took no time: ")[1].split()[0])
    assert bound > 0
