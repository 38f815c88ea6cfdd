#!/usr/bin/env python
"""Where ``brickwork build`` spends its time, by stage, and how long a rebuild takes.

A build (``pipeline.build(..., verify=True)``, every deliverable) of a design, with
the stages timed by wrappers installed in this process only (no file changed):
model and units (everything before the manifest's deliverables), each deliverable
(plates: orientation, packing, 3MF files; model.3dm; preview.glb; guide - with
several workers the plate files and model.3dm are written side by side, with
preview.glb and the guide meanwhile, and timed together) and each
family of the check (wall-clock seconds; with several workers the check's families
run side by side, so only their total is printed). Then the rebuild a designer makes:
the same design with ``connectors.tolerance`` changed, into the same folder.

Usage::

    .venv/bin/python bench/bench_rebuild.py                      # examples/curved-wall.toml, workers 1,2
    .venv/bin/python bench/bench_rebuild.py --units 1000 --workers 2   # bench_build's two-curves wall
"""

from __future__ import annotations

import argparse
import functools
import importlib
import os
import shutil
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))
sys.path.insert(0, str(ROOT / "bench"))

T: dict[str, float] = {}
STAGES = [
    ("brickwork.job.plates", "orient_units", "plates: orientation"),
    ("brickwork.job.plates", "pack", "plates: packing"),
    ("brickwork.job.plates", "write_plate_files", "plates: 3MF files"),
    ("brickwork.export.rhino", "write_3dm", "model.3dm"),
    # with several workers: the plate files and model.3dm on one pool, the other files meanwhile
    ("brickwork.deliverables", "_files_side_by_side", "3MF files + model.3dm, glb, guide"),
    ("brickwork.export.glb", "write_glb", "preview.glb"),
    ("brickwork.guide", "write_guide", "assembly guide"),
    ("brickwork.deliverables", "write_deliverables", "deliverables (all)"),
    ("brickwork.verify.check", "load_units", "check: read units"),
    ("brickwork.verify.check", "check_solids", "check: solids"),
    ("brickwork.verify.check", "check_overlaps", "check: overlaps"),
    ("brickwork.verify.check", "check_tab_clearance", "check: tabs"),
    ("brickwork.verify.check", "check_fit", "check: fit"),
    ("brickwork.verify.check", "check_assembly", "check: assembly"),
    ("brickwork.verify.check", "check_stability", "check: stability"),
    ("brickwork.verify.check", "check_deviation", "check: deviation"),
    ("brickwork.verify.check", "check_bed_fit", "check: bed"),
    ("brickwork.verify.check", "check_plates", "check: plates (3MF read back)"),
    ("brickwork.verify.files", "check_rhino", "check: model.3dm read back"),
    ("brickwork.verify.tasks", "run_families", "check: families on workers"),
    ("brickwork.pipeline", "_verify", "check (all)"),
]


def install_timers():
    for module, name, label in STAGES:
        m = importlib.import_module(module)
        fn = getattr(m, name)

        def timed(*a, _fn=fn, _label=label, **k):
            t0 = time.perf_counter()
            try:
                return _fn(*a, **k)
            finally:
                T[_label] = T.get(_label, 0.0) + time.perf_counter() - t0

        setattr(m, name, functools.wraps(fn)(timed))


def design_path(args, tmp: Path) -> Path:
    if args.units:
        from bench_build import design_toml, grid_for

        path = tmp / "wall.toml"
        path.write_text(design_toml(*grid_for(args.units)))
        return path
    return Path(args.design)


def run(path: Path, out: Path, workers: int, tolerance=None) -> tuple[float, int]:
    from brickwork import pipeline
    from brickwork.design import load_design

    design = load_design(path, {"tolerance": tolerance} if tolerance is not None else {})
    T.clear()
    t0 = time.perf_counter()
    report = pipeline.build(design, out, workers=workers, verify=True)
    return time.perf_counter() - t0, report.units


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("design", nargs="?", default=str(ROOT / "examples" / "curved-wall.toml"))
    ap.add_argument("--units", type=int, help="bench_build's two-curves wall of about this many units instead")
    ap.add_argument("--workers", default="1,2", help="comma-separated worker counts (default 1,2)")
    args = ap.parse_args(argv)
    install_timers()
    from brickwork.design import load_design

    tmp = Path(tempfile.mkdtemp(prefix="bench-rebuild-"))
    try:
        path = design_path(args, tmp)
        tol = load_design(path).connectors.tolerance
        print(f"design: {path.name if not args.units else f'two-curves wall, {args.units} units'}, "
              f"load {os.getloadavg()[0]:.1f}")
        for workers in [int(w) for w in args.workers.split(",")]:
            out = tmp / f"out-{workers}"
            total, units = run(path, out, workers)
            stages = dict(T)
            # the designer's rebuild: the tolerance changed by +25 %, into the same folder
            from brickwork.lengths import factor

            d = load_design(path)
            t_new = tol * 1.25 / factor(d.units)
            rebuild, _ = run(path, out, workers, tolerance=t_new)
            before = stages.get("deliverables (all)", 0.0) + stages.get("check (all)", 0.0)
            print(f"\n{workers} worker(s), {units} units: build {total:.2f} s, units and model "
                  f"{total - before:.2f} s; rebuild after tolerance x 1.25: {rebuild:.2f} s")
            for _, _, label in STAGES:
                if label in stages:
                    print(f"  {label:34s} {stages[label]:8.3f} s")
    finally:
        shutil.rmtree(tmp, ignore_errors=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
