"""brickwork reprint: chosen units rebuilt byte-identical from the recorded design, on a plate of their own."""

from __future__ import annotations

import json
import sys
from pathlib import Path

import numpy as np
import pytest

from brickwork.cli.main import main
from brickwork.design import load_design
from brickwork.export.stl import read_stl
from brickwork.pipeline import build

sys.path.insert(0, str(Path(__file__).resolve().parent))
from job_lib3mf import read_plate  # noqa: E402

EXAMPLES = Path(__file__).resolve().parents[2] / "examples"


def snapshot(folder: Path) -> dict:
    return {str(p.relative_to(folder)): p.read_bytes() for p in sorted(folder.rglob("*")) if p.is_file()}


@pytest.fixture(scope="module")
def wall(tmp_path_factory):
    out = tmp_path_factory.mktemp("reprint") / "wall"
    build(load_design(EXAMPLES / "standard-wall.toml", {"rows": 2, "columns": 3}), out, workers=2)
    return out


def test_bad_id_exits_2_and_changes_nothing(wall, capsys):
    before = snapshot(wall)
    assert main(["reprint", str(wall), "A1", "a9", "Q2"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "ids" in err[0] and "'a9'" in err[0] and "'Q2'" in err[0]
    assert "A1" in err[0].split("'a9'")[1]            # a close id is offered for a9
    assert snapshot(wall) == before
    assert not (wall / "reprint").exists()


def test_reprint_is_byte_identical_and_touches_only_those_units(wall, capsys):
    before = snapshot(wall)
    units = wall / "units"
    (units / "A2.stl").unlink()
    (units / "B1.stl").write_bytes(b"broken")
    others = {p.name: p.stat().st_mtime_ns for p in units.glob("*.stl") if p.stem not in ("A2", "B1")}
    assert main(["reprint", str(wall), "B1", "A2"]) == 0
    after = snapshot(wall)
    for name in ("units/A2.stl", "units/B1.stl"):
        assert after[name] == before[name]
    # every file the build wrote is as it was (the manifest included); the reprint folder is new
    assert {k: v for k, v in after.items() if not k.startswith("reprint/")} == before
    assert {p.name: p.stat().st_mtime_ns for p in units.glob("*.stl") if p.stem not in ("A2", "B1")} == others
    assert sorted(k for k in after if k.startswith("reprint/")) == ["reprint/plate-01.3mf", "reprint/reprint.json"]

    plate = read_plate(wall / "reprint" / "plate-01.3mf")
    unit = json.loads((wall / "manifest.json").read_text())["length_unit"]
    assert plate["unit"] == {"mm": "millimeter", "in": "inch"}[unit] and plate["warnings"] == 0
    assert [o["name"] for o in plate["objects"]] == ["B1", "A2"]
    for o in plate["objects"]:
        V, F = read_stl(units / f"{o['name']}.stl")
        assert o["manifold"]
        np.testing.assert_array_equal(o["F"], F)
        np.testing.assert_allclose(o["V"], V, rtol=0, atol=1e-6)
        assert o["placed"][:, 2].min() == pytest.approx(0.0, abs=1e-4)   # on the bed
    a, b = (o["placed"] for o in plate["objects"])
    # the two footprints do not overlap on the plate
    assert (a[:, 0].max() <= b[:, 0].min() or b[:, 0].max() <= a[:, 0].min()
            or a[:, 1].max() <= b[:, 1].min() or b[:, 1].max() <= a[:, 1].min())


def test_reprint_not_a_folder(tmp_path, capsys):
    assert main(["reprint", str(tmp_path), "A1"]) == 2
    assert "no manifest.json" in capsys.readouterr().err
