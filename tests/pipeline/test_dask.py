"""``brickwork build --scheduler`` (issue 5): units built on a Dask cluster, byte for byte a local build."""

from __future__ import annotations

import socket
import sys
from pathlib import Path

import pytest

distributed = pytest.importorskip("distributed", reason="Dask is an optional extra: pip install brickwork[dask]")

from brickwork.cli.main import main  # noqa: E402
from brickwork.design import load_design  # noqa: E402
from brickwork.pipeline import build  # noqa: E402

EXAMPLES = Path(__file__).resolve().parents[2] / "examples"


def _files(folder: Path) -> dict:
    return {p.relative_to(folder).as_posix(): p.read_bytes() for p in sorted(folder.rglob("*")) if p.is_file()}


@pytest.fixture(scope="module")
def cluster():
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                                  dashboard_address=":0") as c:
        yield c


def test_cli_build_on_a_cluster_is_byte_identical_to_a_local_build(tmp_path, cluster, capsys):
    common = [str(EXAMPLES / "standard-wall.toml"), "--rows", "2", "--columns", "8", "--no-progress", "--no-verify"]
    assert main(["build", *common, "-o", str(tmp_path / "local"), "--workers", "1"]) == 0
    assert main(["build", *common, "-o", str(tmp_path / "dask"), "--scheduler", cluster.scheduler_address]) == 0
    assert "built 16 units" in capsys.readouterr().out
    a, b = _files(tmp_path / "local"), _files(tmp_path / "dask")
    assert sum(k.startswith("units/") and k.endswith(".stl") for k in a) == 16 and "manifest.json" in a
    assert a.keys() == b.keys()
    assert [k for k in a if a[k] != b[k]] == []
    # the tiles ran in the cluster's worker processes (each keeps the model it built), not here
    from brickwork.scale import dask as scale

    with distributed.Client(cluster.scheduler_address, set_as_default=False) as client:
        held = client.run(_models_held)
    assert len(held) == 2 and sum(held.values()) >= 1 and scale._MODELS == {}


def _models_held() -> int:
    from brickwork.scale import dask as scale

    return len(scale._MODELS)


def test_ring_surface_with_closures_on_a_cluster(tmp_path, cluster):
    # the ring's surface holds lambdas: the payload must go by cloudpickle, and still match
    design = load_design(EXAMPLES / "ring-wall.toml", {"rows": 2})
    build(design, tmp_path / "local", workers=1)
    build(design, tmp_path / "dask", scheduler=cluster.scheduler_address)
    a, b = _files(tmp_path / "local"), _files(tmp_path / "dask")
    assert len(a) > 3 and a.keys() == b.keys()
    assert [k for k in a if a[k] != b[k]] == []


def test_scheduler_local_starts_a_local_cluster(tmp_path):
    design = load_design(EXAMPLES / "standard-wall.toml", {"rows": 1, "columns": 4})
    build(design, tmp_path / "local", workers=1)
    report = build(design, tmp_path / "dask", workers=2, scheduler="local")
    assert report.units == 4
    assert _files(tmp_path / "local") == _files(tmp_path / "dask")


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def test_unreachable_scheduler_exits_2_with_one_line_and_writes_nothing(tmp_path, capsys):
    import dask

    out = tmp_path / "sub" / "out"
    address = f"tcp://127.0.0.1:{_free_port()}"
    with dask.config.set({"distributed.comm.timeouts.connect": "1s"}):
        assert main(["build", "-o", str(out), "--no-progress", "--scheduler", address]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "--scheduler" in err and address in err and "nothing was written" in err
    assert not (tmp_path / "sub").exists()


def test_not_an_address_exits_2(tmp_path, capsys):
    assert main(["build", "-o", str(tmp_path / "out"), "--scheduler", "http://example:8787"]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "tcp://HOST:PORT" in err
    assert list(tmp_path.iterdir()) == []


def test_dask_missing_says_how_to_install(tmp_path, capsys, monkeypatch):
    monkeypatch.setitem(sys.modules, "distributed", None)     # import distributed -> ImportError
    assert main(["build", "-o", str(tmp_path / "out"), "--scheduler", "local"]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "pip install brickwork[dask]" in err
    assert list(tmp_path.iterdir()) == []
