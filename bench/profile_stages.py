#!/usr/bin/env python
"""Per-unit time breakdown of a 1-worker build, by stage, including manifold3d's C++ work.

cProfile cannot see into manifold3d (nanobind functions are not reported as
calls, and booleans are lazy: they run inside whichever call first needs the
result, usually ``status()`` in ``builder._check``).  This script therefore
patches the names ``brickwork.unit.builder`` uses - ``Manifold``,
``CrossSection``, ``joint``, ``notch_pieces``, ``fit_label`` ... - with timing
wrappers (in this process only; no file is changed), forces every manifold
operation to evaluate right where it is called, and charges the time to the
stage it belongs to (exclusive CPU times of the process, ``time.process_time``, so that
other load on the machine does not inflate them; a stage's time excludes the
stages timed inside it).  Forcing each operation separately matches what ``_build_unit``
does anyway (every boolean is followed by ``_check``), so totals stay close to
an unpatched build.

Usage::

    .venv/bin/python bench/profile_stages.py [--units 500]
"""

from __future__ import annotations

import argparse
import shutil
import sys
import tempfile
import time
from collections import defaultdict
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))
sys.path.insert(0, str(Path(__file__).resolve().parent))

from bench_build import design_toml, grid_for  # noqa: E402

TOTALS = defaultdict(float)
COUNTS = defaultdict(int)
_stack: list[list] = []  # [name, start, child_time]


class timed:
    def __init__(self, name):
        self.name = name

    def __enter__(self):
        _stack.append([self.name, time.process_time(), 0.0])

    def __exit__(self, *exc):
        name, t0, child = _stack.pop()
        dt = time.process_time() - t0
        TOTALS[name] += dt - child
        COUNTS[name] += 1
        if _stack:
            _stack[-1][2] += dt


def wrap_fn(name, fn):
    def f(*a, **k):
        with timed(name):
            return fn(*a, **k)
    f.__wrapped__ = fn
    return f


def install():
    import manifold3d
    from brickwork.export import stl
    from brickwork.unit import builder, connectors

    RealM = manifold3d.Manifold
    RealCS = manifold3d.CrossSection

    def unwrap(x):
        return x._m if isinstance(x, TM) else x

    def force(m, stage):
        with timed(stage):
            m.status()
        return m

    class TM:
        """Timing proxy around a manifold3d.Manifold."""
        __slots__ = ("_m", "kind")

        def __init__(self, m, kind=""):
            self._m = m
            self.kind = kind

        def __sub__(self, other):
            with timed("boolean: difference (notch/pocket/label)"):
                return TM(force(self._m - unwrap(other), "boolean: difference (notch/pocket/label)"))

        def __xor__(self, other):
            with timed("check: received-tab intersection (^)"):
                return TM(force(self._m ^ unwrap(other), "check: received-tab intersection (^)"))

        def __add__(self, other):
            with timed("boolean: union (+)"):
                return TM(force(self._m + unwrap(other), "boolean: union (+)"))

        def simplify(self, *a):
            with timed("manifold: simplify notch"):
                return TM(force(self._m.simplify(*a), "manifold: simplify notch"))

        def warp_batch(self, fn):
            def cb(p):
                with timed("label: warp callback (shell.points)"):
                    return fn(p)
            with timed("label: warp_batch (C++)"):
                return TM(force(self._m.warp_batch(cb), "label: warp_batch (C++)"))

        def decompose(self):
            with timed("check: decompose"):
                return [TM(p) for p in self._m.decompose()]

        def to_mesh64(self):
            with timed("manifold: to_mesh64"):
                return self._m.to_mesh64()

        def volume(self):
            with timed("manifold: volume/status"):
                return self._m.volume()

        def status(self):
            with timed("manifold: volume/status"):
                return self._m.status()

        def __getattr__(self, k):
            return getattr(self._m, k)

    class MProxy:
        def __new__(cls, mesh):
            with timed("manifold: Manifold(mesh) constructor"):
                m = RealM(mesh)
                m.status()
            return TM(m)

        @staticmethod
        def batch_boolean(ms, op):
            name = ("boolean: subtract notches, pocket, label" if op == manifold3d.OpType.Subtract
                    else "boolean: union (body + tabs; notch pieces)")
            with timed(name):
                return TM(force(RealM.batch_boolean([unwrap(m) for m in ms], op), name))

        @staticmethod
        def compose(ms):
            with timed("check: received-tab intersection (^)"):
                return TM(RealM.compose([unwrap(m) for m in ms]))

    class CSProxy:
        def __new__(cls, polys, rule):
            with timed("label: CrossSection + extrude"):
                cs = RealCS(polys, rule)
            return _CS(cs)

    class _CS:
        def __init__(self, cs):
            self.cs = cs

        def __getattr__(self, k):
            return getattr(self.cs, k)

        def extrude(self, h):
            with timed("label: CrossSection + extrude"):
                return TM(force(self.cs.extrude(h), "label: CrossSection + extrude"))

    real_notch = connectors.notch_pieces

    def notch_pieces(*a, **k):
        with timed("notch: hull_points pieces"):
            return [TM(m, "notch") for m in real_notch(*a, **k)]

    builder.Manifold = MProxy
    builder.CrossSection = CSProxy
    builder.notch_pieces = notch_pieces
    builder.joint = wrap_fn("surface: joint() tab/notch lattices (cached)", builder.joint)
    # the joints of a tile (pipeline._build_batch) and of a unit (build_unit) are computed
    # together by connectors.joints; both callers look the name up when they run
    label = "surface: joints() tab/notch lattices, together"
    connectors.joints = wrap_fn(label, connectors.joints)
    builder.joints = wrap_fn(label, builder.joints)
    builder.insertion_direction = wrap_fn("surface: insertion_direction", builder.insertion_direction)
    builder.fit_label = wrap_fn("label: fit_label / matplotlib TextPath", builder.fit_label)
    builder.pocket_region = wrap_fn("surface: pocket_region (gradient norms)", builder.pocket_region)
    builder.pocket_lattice = wrap_fn("surface: pocket_lattice", builder.pocket_lattice)
    builder.block_mesh = wrap_fn("mesh: block_mesh (tabs/pocket)", builder.block_mesh)
    builder.signed_volume = wrap_fn("mesh: signed_volume", builder.signed_volume)
    builder._round_directed = wrap_fn("float32: _round_directed", builder._round_directed)
    builder.edge_defects = wrap_fn("check: edge_defects (closure)", builder.edge_defects)
    builder.merge_points = wrap_fn("float32: merge_points", builder.merge_points)
    builder._components = wrap_fn("check: _components (csgraph)", builder._components)
    builder._shared_mask = wrap_fn("float32: _shared_mask", builder._shared_mask)
    stl.write_stl = wrap_fn("write: write_stl", stl.write_stl)
    real_unit = builder._build_unit
    builder._label_outline = wrap_fn("label: outline (fit, cross-section)", builder._label_outline)
    builder.engraved_block = wrap_fn("label: engraved_block (pocket + letters mesh)", builder.engraved_block)
    # the rest of the label's and pocket's solid: frame, refinement and warp (their C++ work
    # shows under the proxies' own rows where they are forced)
    builder._engraved_pocket = wrap_fn("label: engraved pocket, other (frame, refine, warp)",
                                       builder._engraved_pocket)
    builder._label_solid = wrap_fn("label: label alone, other (frame, refine, warp)", builder._label_solid)

    from brickwork.model import Model
    real_body = Model.cell_body

    def cell_body(self, r, c):
        with timed("surface: cell_body (lattice slice + block_mesh)"):
            return real_body(self, r, c)
    Model.cell_body = cell_body

    def build_unit_attempt(model, row, col, *a, **k):
        with timed("unit: other (numpy glue)"):
            COUNTS["attempts"] += 1
            return real_unit(model, row, col, *a, **k)
    builder._build_unit = build_unit_attempt


def main():
    ap = argparse.ArgumentParser(description="per-stage time breakdown of a 1-worker build")
    ap.add_argument("--units", type=int, default=500)
    a = ap.parse_args()
    install()
    from brickwork.design import load_design
    from brickwork.pipeline import build

    rows, columns = grid_for(a.units)
    tmp = Path(tempfile.mkdtemp(prefix="brickwork-prof-"))
    try:
        (tmp / "wall.toml").write_text(design_toml(rows, columns))
        design = load_design(tmp / "wall.toml", {"max_units": a.units})
        t0 = time.process_time()
        with timed("pipeline: model, manifest, rest"):
            from brickwork.deliverables import WRITERS

            rep = build(design, tmp / "out", workers=1, skip=frozenset(n for n, _ in WRITERS))
        wall = time.process_time() - t0
    finally:
        shutil.rmtree(tmp, ignore_errors=True)
    n = rep.units
    print(f"{n} units ({rows} x {columns}), 1 worker, {wall:.2f} CPU-s = {1000 * wall / n:.1f} CPU-ms/unit, "
          f"{COUNTS['attempts']} unit attempts ({COUNTS['attempts'] - n} retried after _Pinched)\n")
    print(f"{'stage':58s} {'ms/unit':>8s} {'share':>6s} {'calls':>7s}")
    for k, v in sorted(TOTALS.items(), key=lambda kv: -kv[1]):
        print(f"{k:58s} {1000 * v / n:8.2f} {100 * v / wall:5.1f}% {COUNTS[k]:7d}")
    print(f"{'total':58s} {1000 * sum(TOTALS.values()) / n:8.2f}")


if __name__ == "__main__":
    main()
