"""OpenCASCADE side of bench/bench_occ.py: build one unit N times with build123d.

Runs inside bench/.occ-venv (not the project's venv): reads the unit's boxes and label
(mm, exported from brickwork by bench_occ.py) as JSON on stdin, builds
Box body + tab boxes - notch boxes - pocket box - engraved Text, writes it to a new STL
file each time (as a build writes each unit's file), and prints one JSON line with the timings and the result's volume.

    bench/.occ-venv/bin/python bench/occ_unit.py OUT_DIR N < unit.json
"""

from __future__ import annotations

import json
import sys
import time

T_START = time.perf_counter()

from pathlib import Path  # noqa: E402

import build123d as bd  # noqa: E402

T_IMPORTED = time.perf_counter()


def _box(lo, hi):
    lo, hi = bd.Vector(*lo), bd.Vector(*hi)
    size = hi - lo
    return bd.Pos(*((lo + hi) * 0.5)) * bd.Box(size.X, size.Y, size.Z)


def _label(spec):
    """Text extruded along -y from the engraving base (the unit's back face is at -y)."""
    lab = spec
    plane = bd.Plane(origin=tuple(lab["base"]), x_dir=(1, 0, 0), z_dir=tuple(lab["normal"]))
    text = bd.Text(lab["text"], font_size=lab["height"], font_path=lab["font_path"],
                   align=(bd.Align.CENTER, bd.Align.CENTER))
    if lab["turned"]:
        text = bd.Rot(0, 0, 90) * text
    bb = text.bounding_box()
    # scale so that the text's box height (along the reading direction's normal) matches brickwork's
    h = bb.size.X if lab["turned"] else bb.size.Y
    text = text.scale(lab["height"] / h)
    bb = text.bounding_box()
    text = bd.Pos(-bb.center().X, -bb.center().Y) * text
    return bd.extrude(plane * text, amount=lab["length"])


def build(spec):
    # one fuse and one cut with several tools each (OCC's multi-argument booleans), as
    # brickwork's one CSG tree; chained + / - one at a time: 147 vs 114 ms/unit in one run
    body = _box(*spec["cell"]).fuse(*[_box(*t) for t in spec["tabs"]])
    tools = [_box(*n) for n in spec["notches"]] + [_box(*spec["pocket"]), _label(spec["label"])]
    return body.cut(*tools)


def _ocp_version():
    from importlib.metadata import version

    try:
        return version("cadquery-ocp-novtk")
    except Exception:  # noqa: BLE001
        return "?"


def main(argv):
    out, n = Path(argv[0]), int(argv[1])
    spec = json.loads(sys.stdin.read())
    out.mkdir(parents=True, exist_ok=True)
    t0 = time.perf_counter()
    part = None
    times = []
    for i in range(n):
        ti = time.perf_counter()
        part = build(spec)
        bd.export_stl(part, str(out / f"occ-{i}.stl"))
        times.append(time.perf_counter() - ti)
    t1 = time.perf_counter()
    solids = part.solids()
    print(json.dumps({
        "n": n,
        "per_unit_s": (t1 - t0) / n,
        "min_s": min(times),
        "first_s": times[0],
        "import_s": T_IMPORTED - T_START,
        "volume": part.volume,
        "solids": len(solids),
        "closed": all(bool(s.is_valid) for s in solids) and bool(solids),
        "faces": len(part.faces()),
        "stl_bytes": (out / f"occ-{n - 1}.stl").stat().st_size,
        "versions": {"build123d": bd.__version__ if hasattr(bd, "__version__") else "?",
                     "ocp": _ocp_version(), "python": sys.version.split()[0]},
    }))


if __name__ == "__main__":
    main(sys.argv[1:])
