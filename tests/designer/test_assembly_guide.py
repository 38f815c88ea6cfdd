"""OUT/assembly.html parsed back with the standard library (xml.etree): elevation, legend, lists, facts."""

from __future__ import annotations

import re
import xml.etree.ElementTree as ET
from collections import Counter
from pathlib import Path

import numpy as np
import pytest

from brickwork.design import design_to_dict, load_design
from brickwork.export.colours import TYPOLOGY_COLOURS, hex_colour
from brickwork.export.manifest import read_manifest, write_manifest
from brickwork.guide import write_guide
from brickwork.guide.layout import unrolled
from brickwork.guide.sheets import BOX_H, BOX_W
from brickwork.lengths import factor
from brickwork.model import Model
from brickwork.typology import TYPOLOGIES, typology, unit_id

H = "{http://www.w3.org/1999/xhtml}"
S = "{http://www.w3.org/2000/svg}"


def _page(out):
    return ET.parse(out / "assembly.html").getroot()


def _units(root):
    return [g for g in root.iter(f"{S}g") if g.get("class") == "unit"]


def _facts(root):
    table = next(t for t in root.iter(f"{H}table") if t.get("class") == "facts")
    return {tr.find(f"{H}th").text: tr.find(f"{H}td").text for tr in table.iter(f"{H}tr")}


def _number(text):
    return float(re.match(r"[0-9.eE+-]+", text).group(0))


@pytest.mark.parametrize("name", ["inch-wall", "ring"])
def test_every_unit_once_in_the_elevation_with_colour_and_order(folders, name):
    out = folders(name)
    m = read_manifest(out / "manifest.json")
    by_id = {e["id"]: e for e in m["units"]}
    groups = _units(_page(out))
    ids = [g.get("data-id") for g in groups]
    assert sorted(ids) == sorted(by_id) and len(ids) == len(set(ids))
    assert sorted(int(g.get("data-order")) for g in groups) == list(range(len(by_id)))
    for g in groups:
        e = by_id[g.get("data-id")]
        assert g.get("data-typology") == e["typology"] and int(g.get("data-order")) == e["order"]
        assert g.find(f"{S}polygon").get("fill") == hex_colour(TYPOLOGY_COLOURS[e["typology"]])
        texts = {t.get("class"): t.text for t in g.iter(f"{S}text")}
        assert texts["id"] == e["id"] and texts["step"] == f"#{e['order'] + 1}"


@pytest.mark.parametrize("name", ["inch-wall", "ring"])
def test_legend_counts_and_row_lists_follow_the_manifest(folders, name):
    out = folders(name)
    m = read_manifest(out / "manifest.json")
    root = _page(out)
    want = Counter(e["typology"] for e in m["units"])
    legend = next(t for t in root.iter(f"{H}table") if t.get("class") == "legend")
    rows = {tr.get("data-typology"): tr for tr in legend.iter(f"{H}tr") if tr.get("data-typology")}
    assert list(rows) == list(TYPOLOGIES)
    for t, tr in rows.items():
        cells = list(tr.iter(f"{H}td"))
        assert int(cells[-1].text) == want.get(t, 0)
        swatch = cells[0].find(f"{H}span").get("style")
        assert hex_colour(TYPOLOGY_COLOURS[t]) in swatch
    total = next(td for td in legend.iter(f"{H}td") if td.get("class") == "n total")
    assert int(total.text) == len(m["units"])
    lists = [p for p in root.iter(f"{H}p") if p.get("class") == "row"]
    assert [int(p.get("data-row")) for p in lists] == list(range(m["grid"]["rows"]))
    for p in lists:
        r = int(p.get("data-row"))
        row = sorted((e for e in m["units"] if e["row"] == r), key=lambda e: e["order"])
        assert [s.get("data-id") for s in p.iter(f"{H}span")] == [e["id"] for e in row]


def test_facts_parts_and_mass_from_volume_and_density(folders):
    out = folders("inch-wall")
    m = read_manifest(out / "manifest.json")
    facts = _facts(_page(out))
    assert facts["Parts"].startswith(f"{len(m['units'])} (2 rows x 3 columns")
    density = m["design"]["printer"]["density"]
    assert _number(facts["Material density"]) == pytest.approx(density)
    volume_cm3 = m["totals"]["volume"] * (factor(m["length_unit"]) / 10.0) ** 3
    grams = volume_cm3 * density
    shown = _number(facts["Estimated mass"]) * (1000.0 if facts["Estimated mass"].endswith("kg") else 1.0)
    assert shown == pytest.approx(grams, rel=5e-3)             # printed to 3 significant digits
    assert _number(facts["Total volume"]) == pytest.approx(volume_cm3, rel=5e-4)
    # the rectangle is 6 x 2 in: the unrolled size is its true size
    w, h = re.findall(r"([0-9.]+) in", facts["Size, unrolled"])
    assert (float(w), float(h)) == (pytest.approx(6.0, abs=1e-3), pytest.approx(2.0, abs=1e-3))


def test_plates_shown_when_recorded_and_left_out_otherwise(folders, tmp_path, with_plates):
    plated = with_plates(folders("inch-wall"), tmp_path / "plated", per_plate=4)
    write_guide(plated)
    root = _page(plated)
    for g in _units(root):
        want = 1 + int(g.get("data-order")) // 4
        assert g.get("data-plate") == str(want)
        assert {t.get("class"): t.text for t in g.iter(f"{S}text")}["plate"] == f"plate {want}"
    assert _facts(root)["Plates"] == "2"
    bare = with_plates(folders("inch-wall"), tmp_path / "bare", per_plate=None)
    write_guide(bare)
    root = _page(bare)
    assert all(g.get("data-plate") is None for g in _units(root))
    assert "Plates" not in _facts(root)
    assert not [t for g in _units(root) for t in g.iter(f"{S}text") if t.get("class") == "plate"]


def test_ring_closure_is_explained_and_drawn(folders):
    m = read_manifest(folders("ring") / "manifest.json")
    root = _page(folders("ring"))
    steps = [li.text for li in root.iter(f"{H}li")]
    assert any(m["assembly"]["ring_closure"] in s for s in steps)
    seams = [x for x in root.iter(f"{S}line") if x.get("class") == "seam"]
    assert len(seams) == 2                                       # both ends of the one sheet
    wall = _page(folders("inch-wall"))
    assert not [x for x in wall.iter(f"{S}line") if x.get("class") == "seam"]
    assert not any("ring" in (li.text or "") for li in wall.iter(f"{H}li"))


def test_arrows_point_along_the_insertion_direction(folders):
    # the wall lies in the x-z plane, u along +x and v along +z: the elevation shows (dx, dz)
    out = folders("inch-wall")
    by_id = {e["id"]: e for e in read_manifest(out / "manifest.json")["units"]}
    for g in _units(_page(out)):
        d = np.array(by_id[g.get("data-id")]["insertion_direction"])
        path = next(x for x in g.iter(f"{S}path") if x.get("class") == "arrow")
        x0, y0 = (float(v) for v in re.match(r"M([-0-9.]+),([-0-9.]+)", path.get("d")).groups())
        head = next(x for x in g.iter(f"{S}polygon") if x.get("class") == "arrowhead")
        tip = np.array([float(v) for v in head.get("points").split()[0].split(",")])
        drawn = (tip - [x0, y0]) / np.linalg.norm(tip - [x0, y0])
        want = np.array([d[0], -d[2]]) / np.hypot(d[0], d[2])   # paper y points down
        assert drawn @ want > 0.999


def test_flat_trapezoid_unrolls_to_its_true_shape(folders):
    m = read_manifest(folders("trapezoid") / "manifest.json")
    model = Model.from_manifest(m)
    el = unrolled(model)
    g = model.grid
    P = model.surface.evaluate(np.asarray(g.u)[None, :], np.asarray(g.v)[:, None])   # (R+1, C+1, 3)
    assert np.allclose(P[..., 1], 0.0)                                              # the plane y = 0
    np.testing.assert_allclose(el.x, P[..., 0] - P[..., 0].min(), atol=1e-3)
    np.testing.assert_allclose(el.y, P[..., 2], atol=1e-3)


def _synthetic_folder(path, rows, columns):
    """A manifest-only folder (the guide reads no STL) for a rows x columns standard wall."""
    design = load_design(Path(__file__).resolve().parents[2] / "examples" / "standard-wall.toml",
                         {"rows": rows, "columns": columns})
    model = Model(design)
    units = [{"id": unit_id(r, c), "row": r, "column": c, "order": model.order(r, c),
              "typology": typology(r, c, rows, columns), "insertion_direction": [0.0, 0.0, -1.0],
              "file": f"units/{unit_id(r, c)}.stl", "labelled": True}
             for r in range(rows) for c in range(columns)]
    path.mkdir()
    write_manifest(path / "manifest.json", {
        "brickwork_version": "test", "length_unit": "mm", "design": design_to_dict(design),
        "grid": {"rows": rows, "columns": columns, "closed_u": False},
        "assembly": {"order": "bottom row first, left to right", "ring_closure": None},
        "totals": {"units": rows * columns, "volume": 1000.0 * rows * columns}, "units": units})
    return path


def test_large_grid_is_cut_into_legible_sheets(tmp_path):
    rows, columns = 30, 40
    out = _synthetic_folder(tmp_path / "big", rows, columns)
    write_guide(out)
    root = _page(out)
    sheets = [s for s in root.iter(f"{H}section") if s.get("class") == "sheet"]
    numbered = [s for s in sheets if s.get("data-sheet") != "0"]
    assert len(numbered) > 1
    ids = [g.get("data-id") for g in _units(root)]
    assert len(ids) == rows * columns == len(set(ids))
    overview = [s for s in sheets if s.get("data-sheet") == "0"]
    assert len(overview) == 1
    cells = [p for p in overview[0].iter(f"{S}polygon") if p.get("class") == "cell"]
    assert len(cells) == rows * columns and not _units(overview[0])
    for s in numbered:
        svg = s.find(f"{S}svg")
        assert float(svg.get("width").removesuffix("mm")) <= BOX_W + 1e-6
        assert float(svg.get("height").removesuffix("mm")) <= BOX_H + 1e-6
        sizes = [float(t.get("font-size")) for t in s.iter(f"{S}text") if t.get("class") == "id"]
        assert min(sizes) >= 2.0        # mm: about 6 pt, legible in print


def test_without_the_surface_the_guide_falls_back_to_a_schematic(folders, tmp_path, monkeypatch):
    import shutil

    from brickwork.errors import DesignError
    from brickwork.export import folder

    def gone(manifest, model=None):
        raise DesignError("form.file", "the Rhino file has gone")

    monkeypatch.setattr(folder, "model_of", gone)
    out = tmp_path / "copy"
    shutil.copytree(folders("ring"), out)
    write_guide(out)
    root = _page(out)
    ids = [g.get("data-id") for g in _units(root)]
    assert sorted(ids) == sorted(e["id"] for e in read_manifest(out / "manifest.json")["units"])
    assert not [x for x in root.iter(f"{S}path") if x.get("class") == "arrow"]
    notes = [p.text for p in root.iter(f"{H}p") if p.get("class") == "note"]
    assert any("schematic" in n and "the Rhino file has gone" in n for n in notes)
