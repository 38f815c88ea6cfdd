"""Plates of real builds: 3MF files read back with lib3mf, the manifest's records, bed-fit errors, fit = "bed"."""

from __future__ import annotations

import json
import sys
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

from brickwork.design import PRINTERS, load_design
from brickwork.errors import DesignError
from brickwork.export.manifest import read_manifest
from brickwork.export.stl import read_stl
from brickwork.job.packing import lower_bound
from brickwork.job.plates import orient_units, pack
from brickwork.lengths import factor
from brickwork.model import Model
from brickwork.pipeline import build

sys.path.insert(0, str(Path(__file__).resolve().parent))
from job_lib3mf import read_plate  # noqa: E402

EXAMPLES = Path(__file__).resolve().parents[2] / "examples"
NAMES = [None] + sorted(p.stem for p in EXAMPLES.glob("*.toml"))
UNIT_3MF = {"mm": "millimeter", "cm": "centimeter", "m": "meter", "in": "inch"}


def check_plates(out: Path) -> dict:
    """Every fact a plate must hold, from the files; returns the manifest."""
    m = read_manifest(out / "manifest.json")
    unit = m["length_unit"]
    f = factor(unit)
    plates = m["plates"]
    printer = m["design"]["printer"]
    bed = np.asarray(printer["bed"]) / f
    spacing = printer["spacing"] / f
    assert plates["count"] == len(plates["files"]) == len(list((out / "plates").glob("*.3mf")))
    by_id = {u["id"]: u for u in m["units"]}
    seen = []
    for k, entry in enumerate(plates["files"], start=1):
        r = read_plate(out / entry["file"])
        assert r["warnings"] == 0 and r["unit"] == UNIT_3MF[unit]
        names = [o["name"] for o in r["objects"]]
        assert names == entry["ids"] and len(names) == entry["units"]
        seen += names
        boxes = []
        for o in r["objects"]:
            u = by_id[o["name"]]
            V, F = read_stl(out / u["file"])
            assert len(o["V"]) == len(V) and len(o["F"]) == len(F) and o["manifold"]
            # the same mesh as the STL, vertex for vertex
            assert np.array_equal(np.sort(o["V"].astype(np.float32), axis=0), np.sort(V.astype(np.float32), axis=0))
            pr = u["print"]
            assert pr["plate"] == k and pr["plate_file"] == entry["file"]
            T = np.asarray(pr["transform"])
            # lib3mf keeps transforms in float32
            assert np.allclose(o["M"][:3], T[:, :3].T, rtol=0, atol=2e-7)
            assert np.allclose(o["M"][3], T[:, 3], rtol=0, atol=1e-6 * bed.max())
            assert abs(np.linalg.det(T[:, :3]) - 1) < 1e-6             # a rotation, no mirror
            P = o["placed"]
            eps = 1e-6 * bed.max()
            assert (P.min(0) >= -eps).all() and (P.max(0) <= bed + eps).all(), o["name"]
            assert np.allclose(P.min(0), pr["position"], atol=eps)
            assert np.allclose(P.max(0) - P.min(0), pr["size"], atol=eps)
            assert pr["bed_margin"] >= 0
            assert pr["bed_margin"] == pytest.approx(float(np.min(bed - np.asarray(pr["size"]))), abs=eps)
            boxes.append((P.min(0), P.max(0)))
        axes = 3 if plates["technology"] == "powder" else 2
        for i in range(len(boxes)):
            for j in range(i + 1, len(boxes)):
                (la, ha), (lb, hb) = boxes[i], boxes[j]
                gap = max(max(lb[a] - ha[a], la[a] - hb[a]) for a in range(axes))
                assert gap >= spacing - 1e-6 * bed.max(), (names[i], names[j], gap)
    assert sorted(seen) == sorted(by_id)                       # every unit on exactly one plate
    assert plates["count"] >= plates["lower_bound"] >= 1
    return m


@pytest.mark.parametrize("name", NAMES, ids=[n or "default" for n in NAMES])
def test_example_plates(built, name):
    out = built(name)
    m = check_plates(out)
    plates = m["plates"]
    assert plates["count"] <= plates["lower_bound"] + 1
    for u in m["units"]:
        o = u["print"]["orientation"]
        assert o["method"] in ("min-box", "resting-face") and o["why"]


# resin is left out: its units stand on their smallest face, and footprints of ~35 x 25 mm on a
# 143 x 89 mm plate quantise badly (standard wall: 7 plates for an area bound of 5); the
# packing's validity on resin is checked on a real build below
@pytest.mark.parametrize("printer", ["prusa-mk4", "bambu-x1c"])
@pytest.mark.parametrize("name", [None, "standard-wall", "curved-wall", "ring-wall"],
                         ids=["default", "standard-wall", "curved-wall", "ring-wall"])
def test_example_plates_on_other_printers(built, name, printer):
    """The same units planned for an FDM printer: within the lower bound + 1."""
    out = built(name)
    m = read_manifest(out / "manifest.json")
    p = PRINTERS[printer]
    prints = orient_units(out, m["units"], p, factor(m["length_unit"]), Model.from_manifest(m))
    assert all(q.orientation.fits for q in prints)
    placements, _, three_d = pack(prints, p)
    sizes = [q.orientation.extents for q in prints]
    n = 1 + max(pl.plate for pl in placements)
    assert not three_d and n <= lower_bound(sizes, p.bed, False, p.spacing) + 1


RECT = """name = "small wall"
units = "{units}"
output_units = "{out_units}"
[form]
kind = "rectangle"
length = {length}
height = {height}
[grid]
rows = 2
columns = 3
[unit]
thickness = {thickness}
[printer]
profile = "{profile}"
"""


def small(tmp_path, units="mm", out_units="mm", profile="prusa-mk4", length=150, height=80, thickness=10,
          name="d.toml"):
    path = tmp_path / name
    path.write_text(RECT.format(units=units, out_units=out_units, profile=profile, length=length,
                                height=height, thickness=thickness))
    return load_design(path)


@pytest.mark.parametrize("profile, out_units", [("prusa-mk4", "in"), ("generic-resin", "mm"),
                                                ("zprinter-400", "cm")])
def test_small_build_plates(tmp_path, profile, out_units):
    d = small(tmp_path, units="in" if out_units == "in" else "mm", out_units=out_units, profile=profile,
              length=6 if out_units == "in" else 150, height=3 if out_units == "in" else 80,
              thickness=0.4 if out_units == "in" else 10)
    out = tmp_path / "out"
    build(d, out, workers=1)
    m = check_plates(out)
    assert m["length_unit"] == out_units
    if PRINTERS[profile].technology == "fdm":
        assert {u["print"]["orientation"]["face"] for u in m["units"]} == {"front"}


def test_plates_are_deterministic(tmp_path):
    d = small(tmp_path, profile="generic-fdm")
    a, b = tmp_path / "a", tmp_path / "b"
    build(d, a, workers=1)
    build(d, b, workers=2)
    files = sorted(p.relative_to(a) for p in (a / "plates").glob("*.3mf")) + [Path("manifest.json")]
    for rel in files:
        assert (a / rel).read_bytes() == (b / rel).read_bytes(), rel


def test_unit_larger_than_the_bed_is_refused_before_building(tmp_path):
    (tmp_path / "tiny.toml").write_text('technology = "fdm"\nbed = [40, 40, 40]\ntolerance = 0.2\n')
    d = small(tmp_path, profile="./tiny.toml")            # cells 50 x 40 x 10 mm
    out = tmp_path / "out"
    with pytest.raises(DesignError) as exc:
        build(d, out, workers=1)
    assert exc.value.key == "grid" and "A1" in exc.value.message
    assert "rows x" in exc.value.message and 'fit = "bed"' in exc.value.message
    assert not out.exists() and not list(tmp_path.glob(".brickwork-tmp-*"))


def test_unit_whose_tab_overhangs_the_bed_fails_after_building(tmp_path):
    # the cells (50 x 40 x 10) fit a 52 mm bed, the left units with their 3.75 mm tab do not
    (tmp_path / "snug.toml").write_text('technology = "powder"\nbed = [52, 52, 52]\ntolerance = 0.2\n')
    d = small(tmp_path, profile="./snug.toml")
    out = tmp_path / "out"
    with pytest.raises(DesignError) as exc:
        build(d, out, workers=1)
    msg = exc.value.message
    assert exc.value.key == "grid" and "A1" in msg and "A3" not in msg.split(";")[0].split(":")[1]
    assert "rows x" in msg and not out.exists()


@pytest.mark.parametrize("name", NAMES, ids=[n or "default" for n in NAMES])
def test_fit_bed_on_every_example(tmp_path, name):
    from brickwork.job.bedfit import CellEstimator, safety_margin
    from brickwork.surfaces import make_surface

    d = load_design(None if name is None else EXAMPLES / f"{name}.toml", {"fit": "bed"})
    out = tmp_path / "out"
    report = build(d, out, workers=1)
    m = check_plates(out)
    rows, cols = m["grid"]["rows"], m["grid"]["columns"]
    assert report.grid == (rows, cols) and m["design"]["grid"]["fit"] == "bed"
    assert any(f"{rows} rows x {cols} columns" in n for n in report.notes)
    assert all(u["print"]["bed_margin"] >= 0 for u in m["units"])
    # no grid of fewer units passes the estimate the choice was made with
    est = CellEstimator(d, make_surface(d.form))
    bed = d.printer.bed
    margin = safety_margin(d.printer)
    assert est.worst_margin(rows, cols, bed) >= margin
    closed = bool(m["grid"]["closed_u"])
    for r in range(1, rows * cols):
        for c in range(3 if closed else 1, rows * cols // r + 1):
            if r * c < rows * cols:
                assert est.worst_margin(r, c, bed) < margin, (r, c)


def test_fit_bed_from_the_command_line(tmp_path, capsys):
    from brickwork.cli.main import main

    path = tmp_path / "d.toml"
    path.write_text(RECT.format(units="mm", out_units="mm", profile="generic-resin", length=300, height=200,
                                thickness=10))
    assert main(["build", str(path), "--fit-bed", "-o", str(tmp_path / "out"), "--no-progress",
                 "--workers", "1"]) == 0
    text = capsys.readouterr().out
    m = json.loads((tmp_path / "out" / "manifest.json").read_text())
    g = m["grid"]
    assert f"({g['rows']} rows x {g['columns']} columns)" in text and "grid chosen to fit the bed" in text
    assert (g["rows"], g["columns"]) != (2, 3)


def test_check_catches_a_unit_moved_off_its_plate(tmp_path):
    import shutil

    from brickwork.export.manifest import write_manifest
    from brickwork.verify.check import run_check

    d = small(tmp_path, profile="prusa-mk4")
    out = tmp_path / "out"
    build(d, out, workers=1)
    rep = run_check(out)
    assert rep.figures["bed"]["ok"] and rep.figures["plates"]["ok"] and rep.figures["plates"]["units_placed"] == 6
    bad = tmp_path / "bad"
    shutil.copytree(out, bad)
    m = read_manifest(bad / "manifest.json")
    u, v = m["units"][0], m["units"][1]
    u["print"]["transform"][0][3] += 1000.0                   # off the bed
    v["print"]["position"] = list(m["units"][2]["print"]["position"])   # on top of another unit
    v["print"]["plate"] = m["units"][2]["print"]["plate"]
    m["plates"]["files"][0]["ids"] = m["plates"]["files"][0]["ids"][::-1] + ["Z9"]
    write_manifest(bad / "manifest.json", m)
    rep = run_check(bad)
    fails = "\n".join(rep.failures)
    assert f"bed: {u['id']}: in its recorded print orientation" in fails
    assert f"{v['id']} and {m['units'][2]['id']}" in fails or f"{m['units'][2]['id']} and {v['id']}" in fails
    assert "plates: plates/plate-01.3mf holds" in fails
