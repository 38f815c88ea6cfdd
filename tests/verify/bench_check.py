"""Benchmark (not collected by pytest): ``run_check`` on a hand-built wall.

    .venv/bin/python tests/verify/bench_check.py [rows] [columns] [refine]

Builds rows x columns box units (refine=4 gives about 1,700 triangles a unit,
close to the builder's NURBS units), then times the check.
"""

from __future__ import annotations

import sys
import tempfile
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).parent))

import brickwork.model  # noqa: E402
import conftest  # noqa: E402
from brickwork.verify.check import run_check  # noqa: E402


def main(rows=25, columns=40, refine=4):
    brickwork.model.Model = conftest.FakeModel
    with tempfile.TemporaryDirectory() as tmp:
        t = time.perf_counter()
        out = conftest.build_out(Path(tmp) / "out", rows=rows, columns=columns, refine=refine)
        print(f"built {rows * columns} units in {time.perf_counter() - t:.1f} s")
        t = time.perf_counter()
        rep = run_check(out.path, progress=True)
        print(f"checked in {time.perf_counter() - t:.1f} s, ok={rep.ok}, failures={len(rep.failures)}")
        for f in rep.failures[:5]:
            print("  ", f)


if __name__ == "__main__":
    main(*map(int, sys.argv[1:]))
