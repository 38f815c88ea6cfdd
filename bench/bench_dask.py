#!/usr/bin/env python
"""Scaling of ``brickwork build --scheduler`` on a Dask LocalCluster (issue 5).

Builds the wall of ``bench_build.py`` (labelled, voided, two-curves, 50 x 25 mm
cells) of N units on a ``LocalCluster`` of 1 and then 2 worker processes (one
thread each), and, for reference, with the local process pool of the same size;
prints wall seconds and units per second side by side, the 2-worker / 1-worker
ratio, and the Dask / pool ratio (the cost of shipping STL bytes back).
The cluster's start-up is timed apart and not counted in units/s: a real
cluster is started once for many builds. Like ``bench_build.py``, units and manifest
only (``--deliverables`` adds plates, .3dm, GLB and guide, which the building process
writes itself); no ``brickwork check`` (verify) runs.

Usage::

    .venv/bin/python bench/bench_dask.py                       # 2,000 units, workers 1,2
    .venv/bin/python bench/bench_dask.py --units 1000 --workers 1,2,4
    .venv/bin/python bench/bench_dask.py --scheduler tcp://HOST:8786   # an existing cluster

With ``--scheduler`` the given cluster is used as it is (one run, its own worker
count); see bench/README.md for SLURM and Kubernetes.
"""

from __future__ import annotations

import argparse
import shutil
import sys
import tempfile
import time
from pathlib import Path

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE))

from bench_build import design_toml, grid_for  # noqa: E402


def _design(units: int, tmp: Path):
    from brickwork.design import load_design

    rows, columns = grid_for(units)
    path = tmp / "wall.toml"
    path.write_text(design_toml(rows, columns))
    return load_design(path, {"max_units": max(units, 1)})


def _timed_build(design, out: Path, deliverables: bool, **kw) -> float:
    from brickwork.deliverables import WRITERS
    from brickwork.pipeline import build

    skip = frozenset() if deliverables else frozenset(n for n, _ in WRITERS)
    t = time.perf_counter()
    report = build(design, out, max_seconds=0, skip=skip, **kw)
    dt = time.perf_counter() - t
    assert report.units == design.grid.rows * design.grid.columns
    shutil.rmtree(out)
    return dt


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--units", type=int, default=2000)
    ap.add_argument("--workers", default="1,2", help="comma-separated LocalCluster sizes")
    ap.add_argument("--scheduler", help="an existing cluster's tcp://HOST:PORT instead of LocalClusters")
    ap.add_argument("--no-pool", action="store_true", help="skip the local process pool reference builds")
    ap.add_argument("--deliverables", action="store_true",
                    help="also write plates, .3dm, GLB and guide (written locally, not on the cluster)")
    args = ap.parse_args(argv)

    import distributed

    with tempfile.TemporaryDirectory(prefix="bench-dask-") as d:
        tmp = Path(d)
        design = _design(args.units, tmp)
        n = design.grid.rows * design.grid.columns
        print(f"{n} units ({design.grid.rows} x {design.grid.columns}), two-curves wall, void, label")
        rows = []
        if args.scheduler:
            with distributed.Client(args.scheduler, set_as_default=False) as c:
                threads = sum(c.nthreads().values())
            dt = _timed_build(design, tmp / "out", args.deliverables, scheduler=args.scheduler)
            rows.append((f"{args.scheduler} ({threads} threads)", None, dt, None))
        else:
            for w in (int(x) for x in args.workers.split(",")):
                t = time.perf_counter()
                cluster = distributed.LocalCluster(n_workers=w, threads_per_worker=1, processes=True,
                                                   dashboard_address=":0", silence_logs=40)
                start = time.perf_counter() - t
                try:
                    dt = _timed_build(design, tmp / "out", args.deliverables, scheduler=cluster.scheduler_address)
                finally:
                    cluster.close()
                pool = None if args.no_pool else _timed_build(design, tmp / "out", args.deliverables, workers=w)
                rows.append((f"LocalCluster {w} worker(s)", start, dt, pool))
        print(f"{'':28s} {'start s':>8s} {'dask s':>8s} {'dask u/s':>9s} {'pool s':>8s} {'pool u/s':>9s} "
              f"{'dask/pool':>9s}")
        for name, start, dt, pool in rows:
            print(f"{name:28s} {start if start is not None else float('nan'):8.2f} {dt:8.2f} {n / dt:9.1f} "
                  + (f"{pool:8.2f} {n / pool:9.1f} {pool / dt:9.2f}" if pool else f"{'-':>8s} {'-':>9s} {'-':>9s}"))
        if len(rows) >= 2:
            print(f"ratio {rows[-1][0]} / {rows[0][0]}: {rows[0][2] / rows[-1][2]:.2f}x units/s")
    return 0


if __name__ == "__main__":
    sys.exit(main())
