#!/usr/bin/env python
"""How fast could a unit be built with its booleans as they are?  manifold3d's own work, alone.

Issue 5 asks for 1,000 units/s on 2 cores, that is 2 CPU-ms per unit.  This script measures
how much of that budget manifold3d's own C++ work takes on the bench wall's units, by
recording every manifold3d operation the unit builder performs and replaying the same
operations on the same operands with nothing else around them:

1. ``whole``: a sample of units of the ``bench_build.py`` wall, built and written by a pool
   worker's own function (``pipeline._build_batch``: the sample's joints together, then per
   unit ``build_unit``, ``write_stl`` and its manifest entry), CPU time per unit;
2. ``record``: the same units again, with ``brickwork.unit.builder``'s ``Manifold`` (and its
   notch pieces) behind a recording proxy: every constructor (with a copy of its mesh), convex
   hull (with its points), boolean, simplify, refine/warp (with the warped points), volume,
   decompose and ``to_mesh64`` call, in order, with which solid each one took and gave;
3. ``replay``: those calls alone, in the same order, on fresh manifold3d objects (a warp's
   callback returns the recorded points, so Python's share of it is not counted); CPU time per
   unit, best of ``--reps``. The replay must give the builder's volumes (to 1e-9 relative: a
   notch piece is replayed as the hull of its own vertices, which may order them differently),
   or the script stops;
4. ``one constructor``: a manifold3d constructor of each finished unit's mesh, which is what
   checking a unit made without booleans (stitched directly) would still cost manifold3d.

Everything runs on one CPU (``brickwork.cpus.single_cpu``), as a build runs its units.

The replay is the floor of any builder that keeps today's per-unit booleans: even if every
line of Python around them took no time, units/s on W cores could not exceed
``W / replay``.  It prints that bound next to issue 5's target.

Usage::

    .venv/bin/python bench/bench_floor.py                  # 400 units of the 10,000-unit wall
    taskset -c 0 .venv/bin/python bench/bench_floor.py --sample 1000 --reps 5
"""

from __future__ import annotations

import argparse
import shutil
import statistics
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))
sys.path.insert(0, str(ROOT / "bench"))

from bench_build import SCALE_UPS, TARGET_WORKERS, design_toml, grid_for


class Recorder:
    """The log of one run of manifold3d calls: (op, arguments, result ids), in order."""

    def __init__(self):
        self.log = []           # (op, self id, args, result ids)
        self.next_id = 0
        self.leaves = 0         # solids that reached a boolean without being made by a logged call
        self.volumes = []       # what the builder's volume() calls gave (the replay must give the same)
        self.finished = []      # the finished units' meshes (to_mesh64 of the last solid)

    def new_id(self):
        self.next_id += 1
        return self.next_id


def install(rec: Recorder):
    """Put the recording proxy in the builder's names; returns a function that takes it out."""
    import manifold3d

    from brickwork.unit import builder

    Real = manifold3d.Manifold

    def ids(ms):
        out = []
        for m in ms:
            if not isinstance(m, P):
                # made outside the logged calls (e.g. a label extruded from a CrossSection):
                # taken as given (its mesh), not timed
                rec.leaves += 1
                p = P(m, rec.new_id())
                rec.log.append(("leaf", None, (m.to_mesh64(),), (p.uid,)))
                m = p
            out.append(m)
        return out

    class P:
        """A recorded manifold: the real one and its id in the log."""
        __slots__ = ("m", "uid")

        def __init__(self, m, uid):
            self.m, self.uid = m, uid

        def _call(self, op, *args):
            res = getattr(self.m, op)(*[a.m if isinstance(a, P) else a for a in args])
            if isinstance(res, Real):
                p = P(res, rec.new_id())
                rec.log.append((op, self.uid, args, (p.uid,)))
                return p
            if isinstance(res, list) and res and isinstance(res[0], Real):
                ps = [P(r, rec.new_id()) for r in res]
                rec.log.append((op, self.uid, (), tuple(p.uid for p in ps)))
                return ps
            rec.log.append((op, self.uid, args, ()))
            if op == "volume":
                rec.volumes.append(res)
            elif op == "to_mesh64":
                rec.finished.append(_copy_mesh(res))
            return res

        def status(self):
            return self._call("status")

        def volume(self):
            return self._call("volume")

        def decompose(self):
            return self._call("decompose")

        def to_mesh64(self):
            return self._call("to_mesh64")

        def simplify(self, tol):
            return self._call("simplify", tol)

        def refine_to_length(self, length):
            return self._call("refine_to_length", length)

        def warp_batch(self, fn):
            seen = []

            def keep(points):
                out = fn(points)
                seen.append(out.copy())
                return out
            res = self.m.warp_batch(keep)
            p = P(res, rec.new_id())
            rec.log.append(("warp_batch", self.uid, tuple(seen), (p.uid,)))
            return p

        def __xor__(self, other):
            (o,) = ids([other])
            res = P(self.m ^ o.m, rec.new_id())
            rec.log.append(("xor", self.uid, (o.uid,), (res.uid,)))
            return res

        def __getattr__(self, k):
            raise AttributeError(f"bench_floor's proxy does not record Manifold.{k}: add it")

    class MP:
        def __new__(cls, mesh):
            p = P(Real(mesh), rec.new_id())
            # the builder's meshes are rebuilt per call: keep a copy of the arrays
            rec.log.append(("ctor", None, (_copy_mesh(mesh),), (p.uid,)))
            return p

        @staticmethod
        def batch_boolean(ms, op):
            ms = ids(ms)
            p = P(Real.batch_boolean([m.m for m in ms], op), rec.new_id())
            rec.log.append(("batch_boolean", None, (tuple(m.uid for m in ms), op), (p.uid,)))
            return p

        @staticmethod
        def compose(ms):
            ms = ids(ms)
            p = P(Real.compose([m.m for m in ms]), rec.new_id())
            rec.log.append(("compose", None, (tuple(m.uid for m in ms),), (p.uid,)))
            return p

    real_pieces = builder.notch_pieces

    def notch_pieces(*a, **k):
        out = []
        for m in real_pieces(*a, **k):
            p = P(m, rec.new_id())
            # the hull manifold3d takes of the offset points, replayed as the hull of its own
            # vertices (those of the points that are on it)
            rec.log.append(("hull", None, (m.to_mesh64().vert_properties[:, :3].copy(),), (p.uid,)))
            out.append(p)
        return out

    saved = builder.Manifold, builder.notch_pieces
    builder.Manifold, builder.notch_pieces = MP, notch_pieces

    def uninstall():
        builder.Manifold, builder.notch_pieces = saved
    return uninstall


def _copy_mesh(mesh):
    from manifold3d import Mesh64

    kw = {}
    fid = getattr(mesh, "face_id", None)
    if fid is not None and len(fid):
        kw["face_id"] = np.array(fid, dtype=np.uint64)
    return Mesh64(vert_properties=mesh.vert_properties.copy(), tri_verts=mesh.tri_verts.copy(), **kw)


def _handing_back(points):
    """A warp callback that returns the recorded warped points in turn."""
    it = iter(points)
    return lambda p: next(it)


def replay(log, volumes) -> float:
    """CPU seconds of the logged calls alone, in order, on fresh manifold3d objects (checked:
    the volumes they give are those the builder got)."""
    from manifold3d import Manifold

    live = {}
    # leaves are given, not made: build them before the clock starts
    for op, _, args, res in log:
        if op == "leaf":
            live[res[0]] = Manifold(args[0])
    got = []
    t0 = time.process_time()
    for op, me, args, res in log:
        if op == "leaf":
            continue
        if op == "ctor":
            m = Manifold(args[0])
        elif op == "hull":
            m = Manifold.hull_points(args[0])
        elif op == "batch_boolean":
            m = Manifold.batch_boolean([live[i] for i in args[0]], args[1])
        elif op == "compose":
            m = Manifold.compose([live[i] for i in args[0]])
        elif op == "xor":
            m = live[me] ^ live[args[0]]
        elif op == "warp_batch":
            m = live[me].warp_batch(_handing_back(args))
        elif op == "decompose":
            for i, part in zip(res, live[me].decompose()):
                live[i] = part
            continue
        elif op == "volume":
            got.append(live[me].volume())
            continue
        else:
            m = getattr(live[me], op)(*args)
        if res:
            live[res[0]] = m
    dt = time.process_time() - t0
    if len(got) != len(volumes) or any(abs(a - b) > 1e-9 * abs(b) for a, b in zip(got, volumes)):
        d = np.abs(np.subtract(got, volumes)) / np.abs(volumes) if len(got) == len(volumes) else None
        raise SystemExit(f"bench_floor: the replay did not give the builder's volumes ({len(got)} vs "
                         f"{len(volumes)}; worst relative difference {None if d is None else d.max():.3g})")
    return dt


def construct(meshes) -> float:
    """CPU seconds of one manifold3d constructor (with its status) per finished unit mesh: what
    checking a unit made without booleans would cost manifold3d."""
    from manifold3d import Manifold

    t0 = time.process_time()
    for mesh in meshes:
        Manifold(mesh).status()
    return time.process_time() - t0


def build_sample(model, cells, out: Path):
    """The sample built and written by the pool worker's own function (pipeline._build_batch,
    with the model a forked worker inherits)."""
    from brickwork import pipeline

    saved, pipeline._MODEL = pipeline._MODEL, model
    try:
        pipeline._build_batch((str(out), cells))
    finally:
        pipeline._MODEL = saved


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--units", type=int, default=10000, help="size of the wall (default 10,000)")
    ap.add_argument("--sample", type=int, default=400, help="units built and replayed (default 400)")
    ap.add_argument("--reps", type=int, default=3, help="alternations of whole build and replay (default 3)")
    a = ap.parse_args(argv)

    from brickwork.cpus import single_cpu

    # as a build runs its units: on one CPU, so that manifold3d's TBB pool has no threads
    # (unpinned, its idle threads burn about 1.7 CPU-ms per unit more here, wall time the same)
    with single_cpu():
        return _main(a)


def _main(a) -> int:
    from brickwork.design import load_design
    from brickwork.model import Model
    from brickwork.pipeline import _validate

    rows, columns = grid_for(a.units)
    tmp = Path(tempfile.mkdtemp(prefix="brickwork-floor-"))
    try:
        (tmp / "wall.toml").write_text(design_toml(rows, columns))
        model = Model(load_design(tmp / "wall.toml", {"max_units": a.units}))
        _validate(model)
        # whole rows from the middle of the wall, as a tile of a build
        r0 = max(0, rows // 2 - (a.sample // columns) // 2)
        cells = [(r0 + i // columns, i % columns) for i in range(min(a.sample, rows * columns))]
        (tmp / "units").mkdir()

        rec = Recorder()
        uninstall = install(rec)
        try:
            build_sample(model, cells, tmp / "units")
        finally:
            uninstall()
        log = rec.log
        units_whole, units_replay, units_check = [], [], []
        build_sample(model, cells, tmp / "units")      # warm
        for _ in range(a.reps):
            t0 = time.process_time()
            build_sample(model, cells, tmp / "units")
            units_whole.append((time.process_time() - t0) / len(cells))
            units_replay.append(replay(log, rec.volumes) / len(cells))
            units_check.append(construct(rec.finished) / len(cells))
    finally:
        shutil.rmtree(tmp, ignore_errors=True)

    ops = {}
    for op, *_ in log:
        ops[op] = ops.get(op, 0) + 1
    whole = statistics.median(units_whole)
    floor = min(units_replay)
    budget = TARGET_WORKERS / SCALE_UPS
    print(f"wall {rows} x {columns} (bench_build.py's design); {len(cells)} units from row {r0 + 1}, "
          f"{a.reps} alternations")
    print("manifold3d calls per unit: " + ", ".join(f"{k} {v / len(cells):.2f}" for k, v in sorted(ops.items())))
    if rec.leaves:
        print(f"  ({rec.leaves} solids made outside the logged calls were taken as given, not timed)")
    print(f"{'':44} {'CPU ms/unit':>12}")
    print(f"{'whole unit (build, write, manifest entry)':44} {1e3 * whole:12.2f}   "
          f"(runs: {', '.join(f'{1e3 * x:.2f}' for x in units_whole)})")
    print(f"{'manifold3d alone (replay, best)':44} {1e3 * floor:12.2f}   "
          f"(runs: {', '.join(f'{1e3 * x:.2f}' for x in units_replay)}; {100 * floor / whole:.0f} % of the unit)")
    print(f"{'everything else':44} {1e3 * (whole - floor):12.2f}")
    print(f"{'one constructor of the finished unit (best)':44} {1e3 * min(units_check):12.2f}   "
          "(what verifying a unit made without booleans would cost manifold3d)")
    print(f"issue 5's target {SCALE_UPS:.0f} units/s on {TARGET_WORKERS} cores = {1e3 * budget:.2f} CPU-ms per unit; "
          f"manifold3d alone uses {100 * floor / budget:.0f} % of it")
    print(f"bound with today's booleans, if everything else took no time: {TARGET_WORKERS / floor:.0f} units/s "
          f"on {TARGET_WORKERS} cores; today's units at this CPU cost: {TARGET_WORKERS / whole:.0f} units/s")
    return 0


if __name__ == "__main__":
    sys.exit(main())
