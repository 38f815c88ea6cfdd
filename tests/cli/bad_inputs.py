"""The bad-input table: every case is a test (test_bad_inputs.py) and a row of docs/bad-inputs.md.

A case builds its inputs in a folder and returns the ``brickwork`` arguments; the test
runs them in-process and records the exact error line. The design-file cases of
tests/design/test_design_schema.py (``BAD``) are reused as they are; the cases here add
geometry, files and output folders.
"""

from __future__ import annotations

import math
import sys
from dataclasses import dataclass
from pathlib import Path
from typing import Callable

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "design"))
from test_design_schema import BAD, CURVES, RECT, SURF  # noqa: E402

ROOT = Path(__file__).resolve().parents[2]
EXAMPLES = ROOT / "examples"


@dataclass(frozen=True)
class Case:
    id: str
    input: str                                  # what is wrong, for the table
    setup: Callable[[Path], list]               # folder -> argv after "brickwork" (design, -o OUT added)
    key: str                                    # the stderr line must name this (a key or a file)
    out: str | None = None                      # -o argument (default: the shared OUT)


def _design(text: str, name: str = "design.toml"):
    def setup(d: Path):
        (d / name).write_text(text, encoding="utf-8")
        return ["build", str(d / name)]
    return setup


def _changed_lines(text: str) -> str:
    """The lines of a BAD case that differ from its base design (for the table)."""
    bases = (RECT, CURVES, SURF)
    lines = [x.strip() for x in text.splitlines() if x.strip()]
    base = max(bases, key=lambda b: len(set(lines) & {x.strip() for x in b.splitlines()}))
    base_lines = [x.strip() for x in base.splitlines() if x.strip()]
    added = [x for x in lines if x not in base_lines]
    removed = [x for x in base_lines if x not in lines]
    parts = []
    if added:
        parts.append("; ".join(f"`{x}`" for x in added))
    if removed:
        parts.append("without " + "; ".join(f"`{x}`" for x in removed))
    shown = " ".join(parts) or "(see the test)"
    return shown if len(shown) <= 110 else shown[:107] + "...`"


def _quad(corners: str, rows=2, columns=2):
    return f"""
name = "quad"
[form]
kind = "quad"
corners = {corners}
[grid]
rows = {rows}
columns = {columns}
[unit]
thickness = 10
"""


def _curves(bottom: str, top: str, rows=2, columns=3):
    return f"""
name = "curves"
[form]
kind = "two-curves"
bottom = {bottom}
top = {top}
[grid]
rows = {rows}
columns = {columns}
[unit]
thickness = 10
"""


def _rhino(items, name="form.3dm", extra=""):
    """A design reading a surface from a .3dm file written by rhino3dm with ``items(rhino3dm)``."""
    def setup(d: Path):
        import rhino3dm

        f = rhino3dm.File3dm()
        f.Settings.ModelUnitSystem = rhino3dm.UnitSystem.Millimeters
        for geom, obj_name in items(rhino3dm):
            attrs = rhino3dm.ObjectAttributes()
            attrs.Name = obj_name
            if isinstance(geom, rhino3dm.Brep):
                f.Objects.AddBrep(geom, attrs)
            elif isinstance(geom, rhino3dm.Curve):
                f.Objects.AddCurve(geom, attrs)
            else:
                f.Objects.AddSurface(geom, attrs)
        assert f.Write(str(d / name), 0)
        return _design(f'[form]\nkind = "surface"\nfile = "{name}"\n{extra}\n'
                       "[grid]\nrows = 2\ncolumns = 2\n[unit]\nthickness = 10\n")(d)
    return setup


def _plane(rhino3dm, size=200.0):
    return rhino3dm.PlaneSurface(rhino3dm.Plane.WorldXY(), rhino3dm.Interval(0, size), rhino3dm.Interval(0, size))


def _disc(rhino3dm):
    circle = rhino3dm.Circle(rhino3dm.Point3d(0, 0, 0), 100.0).ToNurbsCurve()
    return rhino3dm.Brep.CreateTrimmedPlane(rhino3dm.Plane.WorldXY(), circle)


def _circle(rhino3dm):
    return rhino3dm.Circle(rhino3dm.Point3d(0, 0, 0), 100.0).ToNurbsCurve()


def _corrupt(d: Path):
    (d / "form.3dm").write_bytes(b"3D Geometry File Format " + b"\x00garbage" * 64)
    return _design('[form]\nkind = "surface"\nfile = "form.3dm"\n[grid]\nrows = 2\ncolumns = 2\n'
                   "[unit]\nthickness = 10\n")(d)


def _example(name: str, *args):
    def setup(d: Path):
        return ["build", str(EXAMPLES / f"{name}.toml"), *args]
    return setup


def _not_utf8(d: Path):
    (d / "design.toml").write_bytes(b'name = "caf\xe9"\n')
    return ["build", str(d / "design.toml")]


def _a_file(d: Path):
    (d / "taken").write_text("not a folder\n")
    return _example("standard-wall", "--rows", "1", "--columns", "2")(d)


def _under_a_file(d: Path):
    (d / "plain").write_text("a file, not a folder\n")
    return _example("standard-wall", "--rows", "1", "--columns", "2")(d)


S = 1 / math.sqrt(2)
RING_INWARD = (EXAMPLES / "ring-wall.toml").read_text().replace("thickness = 10", "thickness = 140\nflip = true")
SMALL_CYLINDER = f"""
name = "tight cylinder"
[form]
kind = "surface"
degree_u = 2
degree_v = 1
points = [[[20, 0, 0, 1], [20, 0, 100, 1]], [[20, 20, 0, {S}], [20, 20, 100, {S}]], [[0, 20, 0, 1], [0, 20, 100, 1]]]
[grid]
rows = 2
columns = 2
[unit]
thickness = 25
flip = true
"""

CASES: list[Case] = [
    Case(f"design-{bid}", _changed_lines(text), _design(text), key) for bid, text, key, _ in BAD
] + [
    Case("design-file-missing", "design file that does not exist", lambda d: ["build", str(d / "nope.toml")],
         "nope.toml"),
    Case("design-file-folder", "design path that is a folder", lambda d: ["build", str(d)], "is a folder"),
    Case("design-not-utf8", "design file that is not UTF-8 text", _not_utf8, "UTF-8"),
    Case("curve-empty", "`bottom = []`", _design(_curves("[]", "[[0,0,100],[300,0,100]]")), "form.bottom"),
    Case("curve-points-coincide", "a curve whose points all coincide",
         _design(_curves("[[0,0,0],[0,0,0],[0,0,0]]", "[[0,0,100],[300,0,100]]")), "form.bottom"),
    Case("curves-coincident", "top curve equal to the bottom curve",
         _design(_curves("[[0,0,0],[150,30,0],[300,0,0]]", "[[0,0,0],[150,30,0],[300,0,0]]")), "form.top"),
    Case("curves-crossing", "top curve crossing the bottom curve",
         _design(_curves("[[0,0,0],[300,0,200]]", "[[0,0,200],[300,0,0]]")), "form.top"),
    Case("quad-bow-tie", "quad corners in a crossed (bow-tie) order",
         _design(_quad("[[0,0,0],[300,0,200],[300,0,0],[0,0,200]]")), "form"),
    Case("quad-collapsed", "quad with two equal corners (a triangle)",
         _design(_quad("[[0,0,0],[300,0,0],[300,0,200],[300,0,200]]")), "form"),
    Case("quad-collinear", "quad whose four corners lie on one line",
         _design(_quad("[[0,0,0],[100,0,0],[200,0,0],[300,0,0]]")), "form"),
    Case("surface-zero-area", "NURBS surface whose control points all coincide",
         _design(SURF.replace("points = [[[0,0,0],[0,0,100]],[[100,0,0],[100,0,100]]]",
                              "points = [[[5,5,5],[5,5,5]],[[5,5,5],[5,5,5]]]")), "form"),
    Case("surface-line", "NURBS surface collapsed to a line (zero area)",
         _design(SURF.replace("points = [[[0,0,0],[0,0,100]],[[100,0,0],[100,0,100]]]",
                              "points = [[[0,0,0],[0,0,100]],[[0,0,0],[0,0,100]]]")), "form"),
    Case("nurbs-weight-negative", "a NURBS weight below 0",
         _design(SURF.replace("[0,0,100]],[[100", "[0,0,100,-1]],[[100").replace("[[0,0,0],", "[[0,0,0,1],")
                 .replace("[[100,0,0],[100,0,100]]", "[[100,0,0,1],[100,0,100,1]]")), "form.points"),
    Case("nurbs-weight-nan", "a NURBS weight that is NaN",
         _design(SURF.replace("[0,0,100]],[[100", "[0,0,100,nan]],[[100").replace("[[0,0,0],", "[[0,0,0,1],")
                 .replace("[[100,0,0],[100,0,100]]", "[[100,0,0,1],[100,0,100,1]]")), "form.points"),
    Case("nurbs-knots-empty-domain", "knot vector with an empty domain",
         _design(SURF.replace("knots_u = [0,0,1,1]", "knots_u = [1,1,1,1]")), "form.knots_u"),
    Case("rhino-corrupt", "a .3dm file that is not a Rhino file", _corrupt, "form.file"),
    Case("rhino-no-surface", "a .3dm file holding only a curve", _rhino(lambda r: [(_circle(r), "c")]), "form.file"),
    Case("rhino-trimmed", "a .3dm file whose surface is trimmed (a disc)",
         _rhino(lambda r: [(_disc(r), "disc")]), "form.file"),
    Case("rhino-object-missing", "`object` naming no object of the .3dm file",
         _rhino(lambda r: [(_plane(r), "wall")], extra='object = "roof"'), "form.object"),
    Case("rhino-two-surfaces", "a .3dm file with two surfaces and no `object`/`layer`",
         _rhino(lambda r: [(_plane(r), "a"), (_plane(r, 100.0), "b")]), "form.file"),
    Case("thickness-beyond-curvature", "ring offset inwards by more than its radius allows",
         _design(RING_INWARD), "unit.thickness"),
    Case("thickness-beyond-cylinder-radius", "thickness 25 mm inside a cylinder of radius 20 mm",
         _design(SMALL_CYLINDER), "unit.thickness"),
    Case("tolerance-below-print", "a clearance too small to print or verify (0.001 mm)",
         _example("standard-wall", "--rows", "1", "--columns", "2", "--tolerance", "0.00004"),
         "connectors.tolerance"),
    Case("tabs-too-short", "cells too small for tabs (60 columns of the thesis wall)",
         _example("standard-wall", "--columns", "60"), "grid"),
    Case("label-cannot-fit", "labels at least 40 mm tall on 25 mm units",
         _design(RECT.replace("thickness = 1", "thickness = 1\nlabel_min_height = 1.6")), "unit"),
    Case("label-text-unknown-field", "`label_text = \"{name}\"` (fields: id, row, column)",
         _design(RECT.replace("thickness = 1", 'thickness = 1\nlabel_text = "{name}"')), "unit.label_text"),
    Case("label-text-not-text", "`label_text = 3`",
         _design(RECT.replace("thickness = 1", "thickness = 1\nlabel_text = 3")), "unit.label_text"),
    Case("too-many-units", "more units than the limit (1000 x 1000)",
         _example("standard-wall", "--rows", "1000", "--columns", "1000"), "grid"),
    Case("too-long", "a job estimated longer than --max-seconds",
         _example("standard-wall", "--max-seconds", "0.01"), "max_seconds"),
    Case("output-is-a-file", "`-o` naming a file", _a_file, "taken", out="taken"),
    Case("output-under-a-file", "`-o` inside a path whose parent is a file", _under_a_file, "plain",
         out="plain/out"),
    Case("output-unwritable", "`-o` in a folder that cannot be written (/proc)",
         _example("standard-wall", "--rows", "1", "--columns", "2"), "/proc/brickwork-out",
         out="/proc/brickwork-out"),
]


def render(rows: list[tuple[str, str, str, int]]) -> str:
    """docs/bad-inputs.md from (id, input, message, exit code) rows."""
    def cell(text):
        return text.replace("|", "\\|").replace("\n", " ")

    lines = [
        "# What brickwork refuses: the bad-input table",
        "",
        "Every row is a test (`tests/cli/test_bad_inputs.py`, cases in `tests/cli/bad_inputs.py`): the",
        "input is run through `brickwork build` in-process, and the test asserts exit code 2, exactly",
        "one line on stderr naming the key or the file, no traceback, nothing written and an existing",
        "output folder left byte for byte as it was. The messages below are the exact lines printed",
        "(`DIR/` is the folder the test works in). The table is generated from the cases:",
        "`BRICKWORK_WRITE_DOCS=1 .venv/bin/python -m pytest tests/cli/test_bad_inputs.py` rewrites it, and",
        "the test fails when it no longer matches.",
        "",
        f"{len(rows)} inputs.",
        "",
        "| # | case | input | error (stderr) | exit |",
        "|---|---|---|---|---|",
    ]
    for i, (cid, what, message, code) in enumerate(rows, 1):
        lines.append(f"| {i} | `{cid}` | {cell(what)} | `{cell(message)}` | {code} |")
    return "\n".join(lines) + "\n"
