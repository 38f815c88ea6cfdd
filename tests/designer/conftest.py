"""Small built folders shared by the tests of the designer's files (.3dm, .glb, guide)."""

from __future__ import annotations

import shutil
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
EXAMPLES = ROOT / "examples"

INCH_WALL = """
name = "inch wall"
units = "in"
[form]
kind = "rectangle"
length = 6
height = 2
[grid]
rows = 2
columns = 3
[unit]
thickness = 1
"""

# a flat trapezoid in the plane y = 0: its unrolled elevation must be its true shape
TRAPEZOID = """
name = "trapezoid"
units = "mm"
[form]
kind = "quad"
corners = [[0, 0, 0], [300, 0, 0], [250, 0, 200], [50, 0, 200]]
[grid]
rows = 2
columns = 3
[unit]
thickness = 15
"""


@pytest.fixture(scope="session")
def folders(tmp_path_factory):
    """folders(name) -> a built output folder: "inch-wall", "trapezoid", "ring" (2 x 6) or "saddle" (2 x 2)."""
    from brickwork.design import load_design
    from brickwork.pipeline import build

    base = tmp_path_factory.mktemp("designer")
    cache = {}

    def get(name):
        if name not in cache:
            if name == "inch-wall":
                path = base / "inch-wall.toml"
                path.write_text(INCH_WALL)
                design = load_design(path, {})
            elif name == "trapezoid":
                path = base / "trapezoid.toml"
                path.write_text(TRAPEZOID)
                design = load_design(path, {})
            elif name == "ring":
                design = load_design(EXAMPLES / "ring-wall.toml", {"rows": 2, "columns": 6})
            elif name == "saddle":
                design = load_design(EXAMPLES / "shell.toml", {"rows": 2, "columns": 2})
            else:
                raise KeyError(name)
            out = base / name
            build(design, out, workers=1)
            cache[name] = out
        return cache[name]

    return get


def _with_plates(src: Path, dst: Path, per_plate: int | None = 4) -> Path:
    """A copy of the folder ``src`` whose manifest records plates as the plate writer does
    (``print.plate``): unit ``order // per_plate + 1``; ``per_plate=None`` removes every plate."""
    from brickwork.export.manifest import read_manifest, write_manifest

    shutil.copytree(src, dst)
    m = read_manifest(dst / "manifest.json")
    for e in m["units"]:
        e.pop("plate", None)
        info = e.setdefault("print", {})
        if per_plate is None:
            info.pop("plate", None)
        else:
            info["plate"] = 1 + e["order"] // per_plate
    write_manifest(dst / "manifest.json", m)
    return dst


@pytest.fixture
def with_plates():
    """with_plates(src, dst, per_plate=4): see :func:`_with_plates`."""
    return _with_plates
