"""Printer profiles: the built-in table, user profiles from TOML files, `brickwork printers`."""

from __future__ import annotations

import json
from dataclasses import fields

import pytest

from brickwork.cli.main import main
from brickwork.design import PRINTERS, design_from_dict, design_to_dict, load_design
from brickwork.design.model import PrinterSpec
from brickwork.design.printers import PROFILE_KEYS, TECHNOLOGIES, profile_row
from brickwork.errors import DesignError

DESKTOP = ("zprinter-400", "zprinter-z510", "prusa-mk4", "bambu-x1c", "generic-fdm", "generic-resin")

RECT = """name = "t"
units = "mm"
[form]
kind = "rectangle"
length = 100
height = 50
[grid]
rows = 1
columns = 2
[unit]
thickness = 10
[printer]
profile = "{profile}"
"""

PROFILE = """name = "shop printer"
units = "in"
technology = "fdm"
bed = [10, 8, 9]
tolerance = 0.01
min_wall = 0.05
density = 1.27
"""


@pytest.mark.parametrize("name", sorted(PRINTERS))
def test_every_profile_is_complete(name):
    p = PRINTERS[name]
    assert p.name == name and p.technology in TECHNOLOGIES
    assert len(p.bed) == 3 and min(p.bed) > 0
    assert 0 < p.tolerance < min(p.bed) / 100
    assert p.min_wall > 0 and p.density > 0 and p.spacing >= 0 and p.joint_gap >= 0
    assert len(p.source) > 40                     # says where the numbers come from


def test_named_profiles_match_their_specification():
    assert set(DESKTOP) < set(PRINTERS)
    z = PRINTERS["zprinter-400"]
    assert z.bed == pytest.approx((8 * 25.4, 10 * 25.4, 8 * 25.4)) and z.tolerance == pytest.approx(0.0154 * 25.4)
    assert PRINTERS["zprinter-z510"].bed == pytest.approx((10 * 25.4, 14 * 25.4, 8 * 25.4))
    assert PRINTERS["prusa-mk4"].bed == (250.0, 210.0, 220.0)
    assert PRINTERS["bambu-x1c"].bed == (256.0, 256.0, 256.0)
    for name in DESKTOP:
        assert PRINTERS[name].joint_gap == 0.0
    concrete = [p for p in PRINTERS.values() if p.technology == "concrete"]
    assert len(concrete) >= 1
    for p in concrete:
        assert min(p.bed) >= 1000.0 and 5.0 <= p.joint_gap <= 15.0


def test_profile_feeds_min_wall_and_tolerance(tmp_path):
    path = tmp_path / "d.toml"
    path.write_text(RECT.format(profile="prusa-mk4"))
    d = load_design(path)
    assert d.unit.min_wall == PRINTERS["prusa-mk4"].min_wall
    assert d.connectors.tolerance == PRINTERS["prusa-mk4"].tolerance
    assert d.min_wall == max(d.unit.min_wall, 3 * d.connectors.tolerance)
    # an explicit [unit] min_wall still wins
    path.write_text(RECT.format(profile="prusa-mk4").replace("thickness = 10", "thickness = 10\nmin_wall = 2"))
    assert load_design(path).unit.min_wall == 2.0


def test_user_profile_relative_to_the_design(tmp_path):
    (tmp_path / "printers").mkdir()
    (tmp_path / "printers" / "shop.toml").write_text(PROFILE)
    path = tmp_path / "d.toml"
    path.write_text(RECT.format(profile="./printers/shop.toml"))
    d = load_design(path)
    p = d.printer
    assert p.name == "shop printer" and p.technology == "fdm"
    assert p.bed == pytest.approx((254.0, 203.2, 228.6))            # inches -> mm
    assert p.tolerance == pytest.approx(0.254) and p.min_wall == pytest.approx(1.27)
    assert p.density == 1.27 and p.joint_gap == 0.0 and "shop.toml" in p.source
    assert d.unit.min_wall == pytest.approx(1.27)
    # the manifest's dict keeps every profile value
    assert design_from_dict(json.loads(json.dumps(design_to_dict(d)))).printer == p


BAD_PROFILES = [
    ("unknown-key", PROFILE + "nozle = 0.4\n", "printer.nozle", "accepted keys"),
    ("close-key", PROFILE + "densty = 1\n", "printer.densty", "density"),
    ("missing-bed", PROFILE.replace("bed = [10, 8, 9]\n", ""), "printer.bed", "missing"),
    ("missing-tolerance", PROFILE.replace("tolerance = 0.01\n", ""), "printer.tolerance", "missing"),
    ("bed-two", PROFILE.replace("[10, 8, 9]", "[10, 8]"), "printer.bed", "3 lengths"),
    ("bed-zero", PROFILE.replace("[10, 8, 9]", "[10, 0, 9]"), "printer.bed", "greater than 0"),
    ("bed-text", PROFILE.replace("[10, 8, 9]", '[10, "8", 9]'), "printer.bed", "a length"),
    ("bed-nan", PROFILE.replace("[10, 8, 9]", "[10, nan, 9]"), "printer.bed", "finite"),
    ("technology", PROFILE.replace('"fdm"', '"laser"'), "printer.technology", "powder"),
    ("negative-tolerance", PROFILE.replace("0.01", "-0.01"), "printer.tolerance", "0 or more"),
    ("zero-min-wall", PROFILE.replace("min_wall = 0.05", "min_wall = 0"), "printer.min_wall", "greater than 0"),
    ("density-text", PROFILE.replace("1.27", '"heavy"'), "printer.density", "g/cm^3"),
    ("density-zero", PROFILE.replace("1.27", "0"), "printer.density", "greater than 0"),
    ("units", PROFILE.replace('units = "in"', 'units = "ft"'), "printer.units", "mm"),
    ("joint-gap", PROFILE + "joint_gap = -1\n", "printer.joint_gap", "0 or more"),
    ("name", PROFILE.replace('"shop printer"', '""'), "printer.name", "non-empty"),
    ("not-toml", "bed = [1, 2", "printer.profile", "not valid TOML"),
]


@pytest.mark.parametrize("case, text, key, words", BAD_PROFILES, ids=[c[0] for c in BAD_PROFILES])
def test_bad_user_profiles(tmp_path, case, text, key, words):
    (tmp_path / "p.toml").write_text(text)
    path = tmp_path / "d.toml"
    path.write_text(RECT.format(profile="p.toml"))
    with pytest.raises(DesignError) as exc:
        load_design(path)
    assert exc.value.key == key and words in exc.value.message
    if key != "printer.profile":
        assert "p.toml" in exc.value.message             # the file is named


def test_missing_or_unknown_profile(tmp_path):
    path = tmp_path / "d.toml"
    path.write_text(RECT.format(profile="./nowhere.toml"))
    with pytest.raises(DesignError, match="not found") as exc:
        load_design(path)
    assert exc.value.key == "printer.profile"
    path.write_text(RECT.format(profile="prusa-mk5"))
    with pytest.raises(DesignError, match="prusa-mk4") as exc:
        load_design(path)
    assert exc.value.key == "printer.profile"


def test_printers_command(capsys):
    assert main(["printers"]) == 0
    text = capsys.readouterr().out
    for name, p in PRINTERS.items():
        line = next(l for l in text.splitlines() if l.startswith(name + " "))
        assert p.technology in line and f"{p.density:g} g/cm3" in line
    assert main(["printers", "--json"]) == 0
    rows = json.loads(capsys.readouterr().out)
    assert rows == [json.loads(json.dumps(profile_row(p))) for p in PRINTERS.values()]
    assert main(["printers", "--sources"]) == 0
    assert PRINTERS["zprinter-400"].source in capsys.readouterr().out


def test_profile_keys_are_the_spec_fields():
    spec = {f.name for f in fields(PrinterSpec)}
    assert set(PROFILE_KEYS) - {"units"} == spec
