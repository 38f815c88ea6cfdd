"""brickwork coupon: a checked tab/notch pair per tolerance, engraved with it, on one plate; unit.label_text."""

from __future__ import annotations

import json
import sys
from pathlib import Path

import pytest

from brickwork.cli.main import main
from brickwork.design.schema import design_from_raw
from brickwork.errors import DesignError
from brickwork.export.manifest import read_manifest
from brickwork.export.stl import read_stl
from brickwork.job.coupon import parse_tolerances
from brickwork.pipeline import build
from brickwork.verify.check import run_check
from brickwork.verify.solids import edge_defects, signed_volume

sys.path.insert(0, str(Path(__file__).resolve().parent))
from job_lib3mf import read_plate  # noqa: E402

TOLERANCES = {"0.15": 0.15, "0.3": 0.3}


@pytest.fixture(scope="module")
def coupon(tmp_path_factory):
    out = tmp_path_factory.mktemp("coupon") / "c"
    assert main(["coupon", "--printer", "bambu-x1c", "--tolerances", ",".join(TOLERANCES), "-o", str(out)]) == 0
    return out


def test_four_closed_pieces_on_one_plate(coupon):
    stls = sorted(p.name for p in (coupon / "units").glob("*.stl"))
    assert stls == ["T0.15-A1.stl", "T0.15-A2.stl", "T0.3-A1.stl", "T0.3-A2.stl"]
    for name in stls:
        V, F = read_stl(coupon / "units" / name)
        assert edge_defects(F, len(V)) is None, name
        assert signed_volume(V.astype(float), F) > 0.5 * 40 * 20 * 10      # most of a 40 x 20 x 10 mm cell
    plate = read_plate(coupon / "coupon.3mf")
    assert plate["unit"] == "millimeter" and plate["warnings"] == 0
    assert sorted(o["name"] for o in plate["objects"]) == [s[:-4] for s in stls]
    assert all(o["manifold"] for o in plate["objects"])
    index = json.loads((coupon / "coupon.json").read_text())
    assert index["printer"] == "bambu-x1c"
    assert {t["label"]: t["files"] for t in index["tolerances"]} == {
        k: [f"units/T{k}-A1.stl", f"units/T{k}-A2.stl"] for k in TOLERANCES}


@pytest.mark.parametrize("label", list(TOLERANCES))
def test_each_pair_checks_with_its_own_clearance(coupon, label, capsys):
    folder = coupon / "pairs" / f"T{label}"
    assert main(["check", str(folder)]) == 0
    fit = run_check(folder).figures["fit"]
    tol = TOLERANCES[label]
    assert fit["joints_measured"] == 1
    assert fit["min_side_clearance"] == pytest.approx(tol, rel=0.03)
    assert fit["max_side_clearance"] == pytest.approx(tol, rel=0.03)
    m = read_manifest(folder / "manifest.json")
    assert m["design"]["unit"]["label_text"] == label
    a1, a2 = m["units"]
    assert a1["tabs"] and not a2["tabs"]                  # A1 the tab unit, A2 the notch unit
    assert a1["labelled"] and a2["labelled"] and a1["removed"]["label"] > 0 and a2["removed"]["label"] > 0


@pytest.mark.parametrize("bad", ["-0.1", "0.1,abc", "0.005", "", "0.1,,0.2", "nan", "0.1,0.1"])
def test_bad_tolerances_exit_2_with_one_line(tmp_path, bad, capsys):
    out = tmp_path / "c"
    assert main(["coupon", "--printer", "bambu-x1c", "--tolerances", bad, "-o", str(out)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "--tolerances" in err[0]
    assert not out.exists()


def test_tolerances_in_inches():
    assert parse_tolerances("0.006,0.01", "in") == [("0.006", pytest.approx(0.1524)), ("0.01", pytest.approx(0.254))]
    with pytest.raises(DesignError, match="--tolerances"):
        parse_tolerances("0.0002", "in")                   # 0.005 mm


def test_unknown_printer_names_the_option(tmp_path, capsys):
    assert main(["coupon", "--printer", "bambu-x1", "-o", str(tmp_path / "c")]) == 2
    assert "--printer" in capsys.readouterr().err


RAW = {"form": {"kind": "rectangle", "length": 80, "height": 20}, "grid": {"rows": 1, "columns": 2},
       "unit": {"thickness": 10, "void": False}, "printer": {"profile": "bambu-x1c"}}


def _label_volumes(tmp_path, name, label_text):
    raw = {**RAW, "unit": {**RAW["unit"], "label_text": label_text}}
    build(design_from_raw(raw), tmp_path / name, workers=1, skip=frozenset({"plates", "rhino", "glb", "guide"}))
    return [e["removed"]["label"] for e in read_manifest(tmp_path / name / "manifest.json")["units"]]


def test_label_text_template_engraves_its_fields(tmp_path):
    templ = _label_volumes(tmp_path, "t", "{row}-{column}")
    literal = _label_volumes(tmp_path, "l", "1-2")
    ids = _label_volumes(tmp_path, "i", "{id}")
    assert templ[1] == pytest.approx(literal[1], rel=1e-9)     # "{row}-{column}" on A2 is "1-2"
    assert templ[0] != pytest.approx(templ[1], rel=1e-6)        # "1-1" and "1-2" differ ...
    assert ids[0] != pytest.approx(templ[0], rel=1e-6)          # ... and neither is the id


@pytest.mark.parametrize("value, words", [("{name}", "unknown field {name}"), ("{id:>4}", "unknown field"),
                                          ("{", "not a valid template"), (3, "expected a string"),
                                          (" ", "engraves nothing")])
def test_label_text_bad_values(value, words):
    with pytest.raises(DesignError, match="unit.label_text") as exc:
        design_from_raw({**RAW, "unit": {**RAW["unit"], "label_text": value}})
    assert words in str(exc.value)
