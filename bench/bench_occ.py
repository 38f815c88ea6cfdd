"""brickwork vs an OpenCASCADE library (build123d), the same unit side by side (issue 5).

    .venv/bin/python bench/bench_occ.py            # N = 20 builds per side
    .venv/bin/python bench/bench_occ.py -n 5 --keep

The unit: D11 (row 4, column 11) of ``examples/standard-wall.toml`` with 12 columns
(flat 16 x 8 in wall, 8 x 12 cells of 33.9 x 25.4 mm, 25.4 mm thick, void, label "D11"
on the back): all four neighbours, so a right and a top tab, a left and a bottom notch,
the pocket and a 3-character label. On a flat rectangle every piece is an axis-aligned
box (up to the 1e-5 tilt of the insertion direction), so brickwork's own pieces are
exported as boxes in mm (their bounding boxes, checked against their volumes) with the
label's text, height and place, and build123d builds
``Box + tab boxes - notch boxes - pocket box - extruded Text`` and writes an STL.
Each side writes every build to a new file, as a build writes its units' files (rewriting
one file instead costs brickwork's writer 0.2-4 ms of wall time more on ext4, which flushes
a file truncated to zero when it is closed; build123d's export, about 12 ms of meshing,
measured the same either way).

build123d is installed on first use into ``bench/.occ-venv`` (pinned below, not a
project dependency); the OCC side runs there as ``bench/occ_unit.py`` in a subprocess.
Exit 0 on PASS (brickwork >= 30x faster per unit), 1 on FAIL, 2 when build123d cannot
be installed.
"""

from __future__ import annotations

import time

T_START = time.perf_counter()

import argparse  # noqa: E402
import json
import os
import subprocess  # noqa: E402
import sys  # noqa: E402
import tempfile  # noqa: E402
from importlib.metadata import version  # noqa: E402
from pathlib import Path  # noqa: E402

import numpy as np  # noqa: E402

HERE = Path(__file__).resolve().parent
ROOT = HERE.parent
VENV = HERE / ".occ-venv"
BUILD123D = "build123d==0.13.0"   # its OCP: cadquery-ocp-novtk 8.0.1 (manylinux wheels for 3.11)
DESIGN = ROOT / "examples" / "standard-wall.toml"
OVERRIDES = {"rows": 8, "columns": 12}
ROW, COL = 3, 10          # D11: interior, all four neighbours
TARGET = 30.0


def occ_python() -> Path:
    """The venv's python, creating the venv and installing build123d on first use."""
    py = VENV / "bin" / "python"
    stamp = VENV / ".installed"
    if py.exists() and stamp.exists() and stamp.read_text().strip() == BUILD123D:
        return py
    print(f"installing {BUILD123D} into {VENV.relative_to(ROOT)} (once; OCP is a large wheel) ...",
          flush=True)
    try:
        if not py.exists():
            subprocess.run([sys.executable, "-m", "venv", str(VENV)], check=True)
        pip = subprocess.run([str(py), "-m", "pip", "install", "-q", BUILD123D],
                             capture_output=True, text=True)
        if pip.returncode != 0:
            print(pip.stdout[-3000:] + pip.stderr[-3000:], file=sys.stderr)
            raise subprocess.CalledProcessError(pip.returncode, "pip install")
        subprocess.run([str(py), "-c", "import build123d"], check=True)
    except (subprocess.CalledProcessError, OSError) as e:
        print(f"bench_occ: could not install {BUILD123D} into {VENV} ({e}); it needs network "
              "access to PyPI. Nothing was measured.", file=sys.stderr)
        sys.exit(2)
    stamp.write_text(BUILD123D + "\n")
    return py


def _box_of(v, f=None, what=""):
    from brickwork.unit.block import signed_volume

    v = np.asarray(v, dtype=float).reshape(-1, 3)
    lo, hi = v.min(0), v.max(0)
    if f is not None:   # the piece really is (nearly) its bounding box
        vol, bvol = signed_volume(v, f), float(np.prod(hi - lo))
        if abs(vol - bvol) > 1e-3 * bvol:
            raise SystemExit(f"bench_occ: {what} is not a box ({vol:.3f} vs {bvol:.3f} mm^3)")
    return [lo.tolist(), hi.tolist()]


def export_unit(model, row, col) -> dict:
    """brickwork's own pieces of unit (row, col), as boxes in mm, and its label."""
    from manifold3d import Manifold, OpType

    from brickwork.unit.block import block_mesh
    from brickwork.unit.builder import TAB_FOLD
    from brickwork.unit.connectors import joint, notch_lattice, notch_pieces
    from brickwork.unit.label import fit_label
    from brickwork.unit.void import pocket_lattice, pocket_region
    from brickwork.typology import unit_id

    d = model.design
    v, f, _ = model.cell_body(row, col)
    spec = {"cell": _box_of(v, f, "cell"), "tabs": [], "notches": []}
    for side in ("right", "top"):
        tv, tf, _ = block_mesh(joint(model, side, row, col).tab, fold=TAB_FOLD)
        spec["tabs"].append(_box_of(tv, tf, f"{side} tab"))
    for side, nb in (("right", (row, col - 1)), ("top", (row - 1, col))):
        j = joint(model, side, *nb)
        if j.planes is not None:     # lofted notch: one block
            nv, nf, _ = block_mesh(notch_lattice(j, 0.0), fold="out")
            spec["notches"].append(_box_of(nv, nf, f"{side} notch"))
        else:                        # lengthwise sweep: offset convex hull pieces
            u = Manifold.batch_boolean(notch_pieces(j), OpType.Add) if len(notch_pieces(j)) > 1 \
                else notch_pieces(j)[0]
            m = u.to_mesh64()
            nv = np.array(m.vert_properties)[:, :3]
            box = _box_of(nv)
            if abs(u.volume() - np.prod(np.ptp(nv, 0))) > 1e-3 * u.volume():
                raise SystemExit(f"bench_occ: {side} notch is not a box")
            spec["notches"].append(box)
    has = dict(left=True, right=True, bottom=True, top=True)
    pk = pocket_region(model, row, col, has, True)
    lat = pocket_lattice(model, row, col, pk)
    pv, pf, _ = block_mesh(lat[:, :, [0, 2]])
    spec["pocket"] = _box_of(pv, pf, "pocket")
    # the label as brickwork makes it (builder._label_solid): fitted to the pocket floor,
    # engraved label_depth below it, cut from t_floor - depth through depth + over
    text = d.unit.label_text.format(id=unit_id(row, col), row=row + 1, column=col + 1)
    polys, height = fit_label(text, pk.width, pk.height, d.unit.label_min_height)
    allp = np.concatenate(polys)
    ext = allp.max(0) - allp.min(0)
    depth = d.unit.label_depth
    over = min(0.5 * (pk.t_top - pk.t_floor), max(1.0, depth))
    uc, vc = 0.5 * (pk.u0 + pk.u1), 0.5 * (pk.v0 + pk.v1)
    base = model.shell.points(np.array([uc]), np.array([vc]), np.array([pk.t_floor - depth]))[0]
    above = model.shell.points(np.array([uc]), np.array([vc]), np.array([pk.t_floor]))[0]
    normal = (above - base) / np.linalg.norm(above - base)
    import matplotlib

    spec["label"] = {
        "text": text, "height": float(height), "turned": bool(ext[0] < ext[1]),
        "base": base.tolist(), "normal": normal.tolist(), "length": depth + over, "depth": depth,
        "font_path": str(Path(matplotlib.get_data_path()) / "fonts" / "ttf" / "DejaVuSans-Bold.ttf"),
    }
    if abs(abs(normal[1]) - 1) > 1e-9:
        raise SystemExit("bench_occ: the label is not on a face normal to y")
    return spec


def stl_check(path):
    """(closed, volume mm^3, triangles) of an STL, by brickwork's own reader and test."""
    from brickwork.export.stl import read_stl
    from brickwork.unit.block import signed_volume
    from brickwork.verify.solids import edge_defects

    V, F = read_stl(path)
    return edge_defects(F, len(V)) is None, float(signed_volume(V, F)), len(F)


def bench_brickwork(model, row, col, n, out):
    from brickwork.export.stl import write_stl
    from brickwork.unit.builder import build_unit

    times = []
    r = None
    for i in range(n):
        model.drop_caches()     # joints, insertion directions, tab solids, cells: from scratch
        t0 = time.perf_counter()
        r = build_unit(model, row, col)
        write_stl(out / f"bw-{i}.stl", r.vertices, r.faces)
        times.append(time.perf_counter() - t0)
    return r, times


def bench_boxes(spec, n, out):
    """brickwork's solid pipeline on the pieces build123d is given (like for like): manifold3d
    boxes, body + tabs - notches - the pocket box with brickwork's label engraved in its
    floor (its glyph outlines, simplified as builder._label_outline does, in one solid built
    by label.engraved_block as builder._engraved_pocket does, placed on the flat back),
    float32 STL. None of the unit's geometry (joints, sections, pocket region) is derived
    here; on a flat wall the builder's own pieces are these boxes (export_unit checks it)."""
    from manifold3d import CrossSection, FillRule, Manifold, Mesh64, OpType

    from brickwork.export.stl import write_stl
    from brickwork.unit.label import engraved_block, text_outline

    def box(lo, hi):
        lo, hi = np.asarray(lo), np.asarray(hi)
        return Manifold.cube(tuple(hi - lo)).translate(tuple(lo))

    lab = spec["label"]
    z = np.asarray(lab["normal"], float)
    x = np.array([1.0, 0.0, 0.0])
    y = np.cross(z, x)
    base = np.asarray(lab["base"], float)
    place = np.column_stack([x, y, z, base])   # 3 x 4: text plane -> world
    # the pocket box in the text plane's coordinates: its floor at z = depth above the base
    plo, phi = spec["pocket"]
    corners = np.array([[a, b, c] for a in (plo[0], phi[0]) for b in (plo[1], phi[1]) for c in (plo[2], phi[2])])
    local = (corners - base) @ np.column_stack([x, y, z])
    lo, hi = local.min(0), local.max(0)
    depth = lab["depth"]
    times, solid = [], None
    for i in range(n):
        t0 = time.perf_counter()
        polys, (x0, y0, x1, y1) = text_outline(lab["text"])
        k = lab["height"] / (y1 - y0)
        polys = [(p - ((x0 + x1) / 2, (y0 + y1) / 2)) * k for p in polys]
        if lab["turned"]:
            polys = [np.stack([-q[:, 1], q[:, 0]], axis=1) for q in polys]
        rings = CrossSection(polys, FillRule.EvenOdd).simplify(0.01 * lab["height"]).to_polygons()
        v, f = engraved_block(rings, (lo[0], lo[1], hi[0], hi[1]), depth, hi[2] - depth)
        pocket = Manifold(Mesh64(vert_properties=v, tri_verts=f.astype(np.uint64))).transform(place)
        body = Manifold.batch_boolean([box(*spec["cell"])] + [box(*t) for t in spec["tabs"]], OpType.Add)
        tools = [box(*nb) for nb in spec["notches"]] + [pocket]
        solid = Manifold.batch_boolean([body] + tools, OpType.Subtract)
        m = solid.to_mesh()
        write_stl(out / f"bx-{i}.stl", np.asarray(m.vert_properties)[:, :3], np.asarray(m.tri_verts))
        times.append(time.perf_counter() - t0)
    return times


def bench_pipeline(design, out):
    from brickwork.deliverables import WRITERS
    from brickwork.pipeline import build

    t0 = time.perf_counter()
    rep = build(design, out, workers=1, skip=frozenset(name for name, _ in WRITERS), verify=False)
    return rep.units, time.perf_counter() - t0


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("-n", type=int, default=20, help="builds per side (default 20)")
    ap.add_argument("--keep", action="store_true", help="keep the STLs (printed folder)")
    args = ap.parse_args(argv)

    t_pre = time.perf_counter()
    py = occ_python()
    t_start = time.perf_counter() - (t_pre - T_START)   # numpy's import counts, the install not
    import brickwork
    import brickwork.export.stl
    import brickwork.unit.builder
    from brickwork.design import load_design
    from brickwork.model import Model
    t_imported = time.perf_counter()

    design = load_design(DESIGN, OVERRIDES)
    model = Model(design)
    spec = export_unit(model, ROW, COL)
    tmp = Path(tempfile.mkdtemp(prefix="bench-occ-"))
    try:
        t0 = time.perf_counter()
        proc = subprocess.run([str(py), str(HERE / "occ_unit.py"), str(tmp), str(args.n)],
                              input=json.dumps(spec), capture_output=True, text=True)
        occ_wall = time.perf_counter() - t0
        if proc.returncode != 0:
            print(proc.stderr, file=sys.stderr)
            raise SystemExit("bench_occ: the build123d side failed")
        occ = json.loads(proc.stdout.strip().splitlines()[-1])

        r, times = bench_brickwork(model, ROW, COL, args.n, tmp)
        bw = float(np.mean(times))
        box_times = bench_boxes(spec, args.n, tmp)
        bx = float(np.mean(box_times))
        bx_ok, bx_vol, bx_tris = stl_check(tmp / f"bx-{args.n - 1}.stl")
        units, secs = bench_pipeline(design, tmp / "build")

        bw_ok, bw_vol, bw_tris = stl_check(tmp / f"bw-{args.n - 1}.stl")
        occ_ok, occ_vol, occ_tris = stl_check(tmp / f"occ-{args.n - 1}.stl")
    finally:
        if args.keep:
            print(f"STLs kept in {tmp}")
        else:
            import shutil
            shutil.rmtree(tmp, ignore_errors=True)

    ratio = occ["per_unit_s"] / bw
    ratio_min = occ["min_s"] / min(times)
    dv = (occ_vol - bw_vol) / bw_vol
    try:
        commit = subprocess.run(["git", "-C", str(ROOT), "rev-parse", "--short", "HEAD"],
                                capture_output=True, text=True).stdout.strip()
    except OSError:
        commit = "?"
    print(f"unit {r.id} of {DESIGN.relative_to(ROOT)} ({OVERRIDES['rows']} x {OVERRIDES['columns']}): "
          f"body, tabs {[s for s, _ in r.tabs]}, 2 notches, void, label {spec['label']['text']!r} "
          f"({spec['label']['height']:.2f} mm tall); N = {args.n} per side; commit {commit}")
    print(f"versions: Python {sys.version.split()[0]}; brickwork {getattr(brickwork, '__version__', '?')} "
          f"+ manifold3d {version('manifold3d')}, "
          f"numpy {np.__version__}; {BUILD123D.replace('==', ' ')} "
          f"(OCP {occ['versions'].get('ocp', '?')}) in bench/.occ-venv")
    print(f"imports (not in the per-unit times): brickwork {t_imported - t_start:.2f} s in-process; "
          f"build123d {occ['import_s']:.2f} s, whole subprocess {occ_wall:.2f} s wall")
    print(f"{'':12} {'ms/unit':>9} {'min ms':>8} {'STL tris':>9} {'closed':>7} {'volume mm^3':>12}")
    print(f"{'build123d':12} {1e3 * occ['per_unit_s']:9.1f} {1e3 * occ['min_s']:8.1f} {occ_tris:9d} {str(occ_ok):>7} "
          f"{occ_vol:12.1f}")
    print(f"{'brickwork':12} {1e3 * bw:9.2f} {1e3 * min(times):8.2f} {bw_tris:9d} {str(bw_ok):>7} "
          f"{bw_vol:12.1f}")
    print(f"{'same boxes':12} {1e3 * bx:9.2f} {1e3 * min(box_times):8.2f} {bx_tris:9d} {str(bx_ok):>7} "
          f"{bx_vol:12.1f}")
    print("  brickwork: the unit built from the design (joints, sections, pocket and label derived "
          "from the surface; its joint caches dropped before each build, so all four joints are "
          "computed); same boxes: brickwork's solid pipeline (manifold3d, its label, float32 STL) "
          "on the boxes build123d is given")
    print(f"brickwork pipeline, whole {units}-unit wall, 1 worker, no deliverables: "
          f"{1e3 * secs / units:.2f} ms/unit ({units / secs:.0f} units/s, model setup and manifest included)")
    print(f"volumes: build123d {occ_vol:.1f} vs brickwork {bw_vol:.1f} mm^3 ({100 * dv:+.2f} %): "
          "the geometry differs in details: boxes vs brickwork's lattices (its notch sweep tilts "
          "1e-5, its tab sections follow the surface), OCC's own Text outline of the same font "
          "vs brickwork's simplified matplotlib outline")
    same = abs(dv) <= 0.03 and bw_ok and occ_ok and occ["solids"] == 1
    print(f"both closed single solids within 3 % in volume: {'yes' if same else 'NO'}")
    ok = ratio >= TARGET and same
    print(f"ratio build123d / brickwork per unit: {ratio:.1f}x (target >= {TARGET:.0f}x): "
          f"{'PASS' if ok else 'FAIL'} (fastest build of each: {ratio_min:.1f}x; first builds "
          f"{1e3 * occ['first_s']:.0f} / {1e3 * times[0]:.1f} ms)")
    print(f"like for like (both given the same boxes and text): build123d / brickwork "
          f"{occ['per_unit_s'] / bx:.1f}x (fastest builds {occ['min_s'] / min(box_times):.1f}x); "
          f"volume {bx_vol:.1f} mm^3, closed {bx_ok} (information: the target above is judged "
          "on the whole unit build)")
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
