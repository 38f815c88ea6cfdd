"""Design-file parsing and validation (brickwork.design)."""

from __future__ import annotations

import json
import math
from pathlib import Path

import pytest

from brickwork.design import (
    MAX_UNITS,
    PRINTERS,
    Design,
    design_from_dict,
    design_to_dict,
    load_design,
    slugify,
)
from brickwork.errors import DesignError
from brickwork.lengths import IN

EXAMPLES = Path(__file__).resolve().parents[2] / "examples"

RECT = """
name = "wall"
units = "in"
[form]
kind = "rectangle"
length = 16
height = 8
[grid]
rows = 8
columns = 8
[unit]
thickness = 1
"""

CURVES = """
name = "curved wall"
units = "in"
[form]
kind = "two-curves"
bottom = [[0,0,0],[4,2,0],[8,0,0],[12,-2,0],[16,0,0]]
top    = [[0,1,30],[4,3,30],[8,1,30],[12,-1,30],[16,1,30]]
[grid]
rows = 10
columns = 16
[unit]
thickness = 1.0
[connectors]
tolerance = 0.0154
[printer]
profile = "zprinter-400"
"""

SURF = """
units = "mm"
[form]
kind = "surface"
degree_u = 1
degree_v = 1
points = [[[0,0,0],[0,0,100]],[[100,0,0],[100,0,100]]]
knots_u = [0,0,1,1]
knots_v = [0,0,1,1]
[grid]
rows = 2
columns = 2
[unit]
thickness = 10
"""


def write(tmp_path: Path, text: str, name: str = "design.toml") -> Path:
    path = tmp_path / name
    path.write_text(text, encoding="utf-8")
    return path


def rect_with(**sections) -> str:
    """RECT with extra lines appended to sections: rect_with(grid='spacing = 1')."""
    text = RECT
    for section, extra in sections.items():
        if section == "top":
            text = extra + "\n" + text
        else:
            text = text.replace(f"[{section}]\n", f"[{section}]\n{extra}\n", 1) if f"[{section}]" in text \
                else text + f"\n[{section}]\n{extra}\n"
    return text


def replace(base: str, old: str, new: str) -> str:
    assert old in base, old
    return base.replace(old, new, 1)


# (id, toml text, expected key, substring expected in the message)
BAD = [
    ("toml-syntax", "name = \n[form]", "design file", "line"),
    ("toml-unclosed", RECT + "\n[grid\n", "design file", "column"),
    ("unknown-top", rect_with(top="nmae = 'x'"), "nmae", "did you mean 'name'"),
    ("unknown-grid-typo", replace(RECT, "rows = 8", "rwos = 8"), "grid.rwos", "did you mean 'rows'"),
    ("unknown-unit-far", rect_with(unit="zzz = 1"), "unit.zzz", "thickness"),
    ("unknown-section", RECT + "\n[colour]\nred = 1\n", "colour", "accepted keys"),
    ("other-kind-key", rect_with(form="bottom = [[0,0,0],[1,0,0]]"), "form.bottom", "two-curves"),
    ("other-kind-surface-key", rect_with(form="knots_u = [0,1]"), "form.knots_u", "surface"),
    ("missing-form", "[grid]\nrows = 1\ncolumns = 1\n[unit]\nthickness = 1\n", "form", "kind"),
    ("missing-kind", replace(RECT, 'kind = "rectangle"', ""), "form.kind", "rectangle"),
    ("unknown-kind", replace(RECT, 'kind = "rectangle"', 'kind = "circle"'), "form.kind", "two-curves"),
    ("missing-length", replace(RECT, "length = 16", ""), "form.length", "length"),
    ("missing-rows", replace(RECT, "rows = 8", ""), "grid.rows", "missing"),
    ("missing-thickness", replace(RECT, "thickness = 1", "flip = true"), "unit.thickness", "missing"),
    ("rows-zero", replace(RECT, "rows = 8", "rows = 0"), "grid.rows", "at least 1"),
    ("rows-float", replace(RECT, "rows = 8", "rows = 2.5"), "grid.rows", "whole number"),
    ("columns-string", replace(RECT, "columns = 8", 'columns = "8"'), "grid.columns", "whole number"),
    ("rows-bool", replace(RECT, "rows = 8", "rows = true"), "grid.rows", "whole number"),
    ("rows-huge", replace(RECT, "rows = 8", "rows = 10001"), "grid.rows", "10000"),
    ("too-many-units", replace(replace(RECT, "rows = 8", "rows = 1000"), "columns = 8", "columns = 1000"),
     "grid", "--max-units"),
    ("thickness-zero", replace(RECT, "thickness = 1", "thickness = 0"), "unit.thickness", "greater than 0"),
    ("thickness-negative", replace(RECT, "thickness = 1", "thickness = -1"), "unit.thickness", "greater than 0"),
    ("thickness-bool", replace(RECT, "thickness = 1", "thickness = true"), "unit.thickness", "length"),
    ("thickness-nan", replace(RECT, "thickness = 1", "thickness = nan"), "unit.thickness", "finite"),
    ("length-inf", replace(RECT, "length = 16", "length = inf"), "form.length", "finite"),
    ("tolerance-negative", rect_with(connectors="tolerance = -0.01"), "connectors.tolerance", "0 or more"),
    ("tolerance-too-big", rect_with(connectors="tolerance = 0.2"), "connectors.tolerance", "must be below"),
    ("joint-gap-negative", rect_with(connectors="joint_gap = -0.1"), "connectors.joint_gap", "0 or more"),
    ("joint-gap-too-wide", rect_with(connectors="joint_gap = 0.5"), "connectors.joint_gap", "min_wall"),
    ("thin-for-connectors", replace(RECT, "thickness = 1", "thickness = 0.1"), "unit.thickness", "min_wall"),
    ("fraction-one", rect_with(connectors="depth = 1.0"), "connectors.depth", "between 0 and 1"),
    ("fraction-zero", rect_with(connectors="span = 0"), "connectors.span", "between 0 and 1"),
    ("void-ratio-half", rect_with(unit="void_ratio = 0.5"), "unit.void_ratio", "between 0 and 0.5"),
    ("fraction-string", rect_with(unit="void_depth = 'half'"), "unit.void_depth", "fraction"),
    ("bool-as-int", rect_with(unit="flip = 1"), "unit.flip", "true or false"),
    ("units-unknown", replace(RECT, 'units = "in"', 'units = "ft"'), "units", "'mm', 'cm', 'm' or 'in'"),
    ("output-units-unknown", rect_with(top='output_units = "yd"'), "output_units", "'in'"),
    ("spacing-unknown", rect_with(grid='spacing = "even"'), "grid.spacing", "arc-length"),
    ("label-unknown", rect_with(unit='label = "front"'), "unit.label", "'back' or 'none'"),
    ("printer-unknown", RECT + '\n[printer]\nprofile = "ender-3"\n', "printer.profile", "prusa-mk4"),
    ("printer-key", RECT + '\n[printer]\nbed = 3\n', "printer.bed", "profile"),
    ("section-not-table", "grid = 3\n" + replace(RECT, "[grid]\nrows = 8\ncolumns = 8\n", ""), "grid", "table"),
    ("origin-2d", rect_with(form="origin = [0, 0]"), "form.origin", "3 numbers"),
    ("origin-string", rect_with(form="origin = [0, 'a', 0]"), "form.origin", "numbers"),
    ("direction-zero", rect_with(form="direction = [0, 0, 0]"), "form.direction", "zero"),
    ("curve-one-point", replace(CURVES, "bottom = [[0,0,0],[4,2,0],[8,0,0],[12,-2,0],[16,0,0]]",
                                "bottom = [[0,0,0]]"), "form.bottom", "at least 2 points"),
    ("curve-bad-point", replace(CURVES, "[4,2,0]", "[4,2]"), "form.bottom", "3 numbers"),
    ("curve-missing-top", replace(CURVES, "top    = [[0,1,30],[4,3,30],[8,1,30],[12,-1,30],[16,1,30]]", ""),
     "form.top", "missing"),
    ("curve-degree-zero", replace(CURVES, 'kind = "two-curves"', 'kind = "two-curves"\ndegree = 0'),
     "form.degree", "at least 1"),
    ("quad-3-corners", replace(RECT, 'kind = "rectangle"\nlength = 16\nheight = 8',
                               'kind = "quad"\ncorners = [[0,0,0],[1,0,0],[1,0,1]]'), "form.corners", "4 points"),
    ("quad-nothing", replace(RECT, 'kind = "rectangle"\nlength = 16\nheight = 8', 'kind = "quad"'),
     "form.corners", "edges"),
    ("quad-edges-gap", replace(RECT, 'kind = "rectangle"\nlength = 16\nheight = 8',
                               'kind = "quad"\nedges = [[[0,0,0],[16,0,0]],[[16,0,0],[16,0,8]],'
                               '[[16,0,8],[0,0,8]],[[0,0,9],[0,0,0]]]'), "form.edges", "must start"),
    ("quad-length-key", replace(RECT, 'kind = "rectangle"', 'kind = "quad"'), "form.length", "rectangle"),
    ("nurbs-5d-point", replace(SURF, "[0,0,100]],[[100", "[0,0,100,1,1]],[[100"), "form.points", "4 numbers"),
    ("nurbs-weight-zero", replace(SURF, "[0,0,100]],[[100", "[0,0,100,0]],[[100"), "form.points", "weight"),
    ("nurbs-ragged", replace(SURF, "[[100,0,0],[100,0,100]]", "[[100,0,0]]"), "form.points", "same length"),
    ("nurbs-knots-count", replace(SURF, "knots_u = [0,0,1,1]", "knots_u = [0,0,0,1,1]"), "form.knots_u",
     "knots"),
    ("nurbs-knots-decreasing", replace(SURF, "knots_v = [0,0,1,1]", "knots_v = [0,1,0,1]"), "form.knots_v",
     "decrease"),
    ("nurbs-degree-high", replace(SURF, "degree_u = 1", "degree_u = 2"), "form.degree_u", "at least 3"),
    ("surface-file-missing", replace(SURF, 'kind = "surface"\ndegree_u = 1\ndegree_v = 1\n'
                                     'points = [[[0,0,0],[0,0,100]],[[100,0,0],[100,0,100]]]\n'
                                     'knots_u = [0,0,1,1]\nknots_v = [0,0,1,1]',
                                     'kind = "surface"\nfile = "nope.3dm"'), "form.file", "not found"),
    ("surface-empty", replace(SURF, 'degree_u = 1\ndegree_v = 1\n'
                              'points = [[[0,0,0],[0,0,100]],[[100,0,0],[100,0,100]]]\n'
                              'knots_u = [0,0,1,1]\nknots_v = [0,0,1,1]', ''), "form.points", "file"),
    ("name-not-string", rect_with(top="name2 = 1").replace("name2", "name", 1).replace('name = "wall"\n', ""),
     "name", "string"),
    ("label-depth-too-deep", rect_with(unit="label_depth = 0.95"), "unit.label_depth", "thickness"),
]


@pytest.mark.parametrize("text,key,expect", [b[1:] for b in BAD], ids=[b[0] for b in BAD])
def test_bad_designs(tmp_path, text, key, expect):
    path = write(tmp_path, text)
    with pytest.raises(DesignError) as info:
        load_design(path)
    err = info.value
    assert err.key == key, str(err)
    assert expect.lower() in err.message.lower(), err.message
    assert "\n" not in str(err)
    assert len(str(err)) < 400


def test_enough_bad_designs():
    assert len(BAD) >= 30
    assert len({b[0] for b in BAD}) == len(BAD)


def test_rectangle_in_inches(tmp_path):
    d = load_design(write(tmp_path, RECT))
    assert isinstance(d, Design)
    assert d.units == "in" and d.output_units == "mm"
    assert d.form.kind == "rectangle"
    assert d.form.params["length"] == pytest.approx(406.4)
    assert d.form.params["height"] == pytest.approx(203.2)
    assert d.form.params["origin"] == (0.0, 0.0, 0.0)
    assert d.form.params["direction"] == (1.0, 0.0, 0.0)
    assert d.unit.thickness == pytest.approx(25.4)
    assert d.grid.rows * d.grid.columns == 64
    assert d.grid.spacing == "arc-length"
    assert d.printer == PRINTERS["zprinter-400"]
    assert d.connectors.tolerance == pytest.approx(0.0154 * IN)   # from the printer profile
    assert d.source == (tmp_path / "design.toml").resolve()
    assert d.name == "wall"


def test_direction_not_scaled_and_weights_not_scaled(tmp_path):
    d = load_design(write(tmp_path, rect_with(form="direction = [0, 2, 0]\norigin = [1, 2, 3]")))
    assert d.form.params["direction"] == (0.0, 2.0, 0.0)
    assert d.form.params["origin"] == pytest.approx((25.4, 50.8, 76.2))
    text = replace(SURF, 'units = "mm"', 'units = "cm"').replace("[0,0,100]],[[100", "[0,0,100,2]],[[100")
    text = text.replace("[[0,0,0],", "[[0,0,0,1],").replace("[[100,0,0],[100,0,100]]", "[[100,0,0,1],[100,0,100,1]]")
    s = load_design(write(tmp_path, text, "s.toml"))
    assert s.form.params["points"][0][1] == (0.0, 0.0, 1000.0, 2.0)
    assert s.form.params["knots_u"] == (0.0, 0.0, 1.0, 1.0)


def test_curves_cm_and_m(tmp_path):
    d = load_design(write(tmp_path, replace(CURVES, 'units = "in"', 'units = "cm"')))
    assert d.form.params["bottom"][1] == (40.0, 20.0, 0.0)
    assert d.form.params["degree"] == 3
    assert d.connectors.tolerance == pytest.approx(0.154)


def test_default_name_is_file_stem(tmp_path):
    d = load_design(write(tmp_path, RECT.replace('name = "wall"\n', ""), "my wall.toml"))
    assert d.name == "my wall"
    assert slugify(d.name) == "my-wall"


def test_overrides(tmp_path):
    path = write(tmp_path, RECT)
    d = load_design(path, {"rows": 4, "columns": 2, "thickness": 2, "tolerance": 0.01, "output_units": "in"})
    assert (d.grid.rows, d.grid.columns) == (4, 2)
    assert d.unit.thickness == pytest.approx(50.8)
    assert d.connectors.tolerance == pytest.approx(0.254)
    assert d.output_units == "in"
    # None values are ignored
    assert load_design(path, {"rows": None}).grid.rows == 8
    with pytest.raises(DesignError) as info:
        load_design(path, {"rows": 0})
    assert info.value.key == "grid.rows"
    with pytest.raises(DesignError) as info:
        load_design(path, {"colour": 1})
    assert "rows" in info.value.message


def test_max_units_override(tmp_path):
    path = write(tmp_path, RECT)
    big = int(math.isqrt(MAX_UNITS)) + 1
    with pytest.raises(DesignError) as info:
        load_design(path, {"rows": big, "columns": big})
    assert info.value.key == "grid" and "--max-units" in info.value.message
    d = load_design(path, {"rows": big, "columns": big, "max_units": big * big})
    assert d.grid.rows == big
    with pytest.raises(DesignError):
        load_design(path, {"rows": 3, "columns": 3, "max_units": 8})


def test_tolerance_limit_in_file_units(tmp_path):
    with pytest.raises(DesignError) as info:
        load_design(write(tmp_path, rect_with(connectors="tolerance = 0.2")))
    assert " in" in info.value.message and "0.2 in" in info.value.message
    # just below the limit is accepted: skin = 1 x 0.5 / 2 = 0.25 in, limit = min(0.25 - 1.5 mm, 0.25/4)
    limit = min(0.25 - 1.5 / 25.4, 0.25 / 4)
    load_design(write(tmp_path, rect_with(connectors=f"tolerance = {limit * 0.999}")))


def test_round_trip_all_kinds(tmp_path):
    texts = [RECT, CURVES, SURF, rect_with(form="direction = [0, 1, 0]")]
    designs = [load_design(write(tmp_path, t, f"d{i}.toml")) for i, t in enumerate(texts)]
    designs += [load_design(p) for p in sorted(EXAMPLES.glob("*.toml"))]
    designs.append(load_design(None))
    for d in designs:
        data = design_to_dict(d)
        text = json.dumps(data, sort_keys=True)
        back = design_from_dict(json.loads(text))
        assert back == d, d.name
        assert design_to_dict(back) == data


def test_surface_file_path_is_absolute(tmp_path):
    (tmp_path / "sub").mkdir()
    (tmp_path / "sub" / "wall.3dm").write_bytes(b"x")
    text = SURF.split("[form]")[0] + '[form]\nkind = "surface"\nfile = "sub/wall.3dm"\nlayer = "walls"\n' \
        + "[grid]" + SURF.split("[grid]")[1]
    d = load_design(write(tmp_path, text))
    assert d.form.params["file"] == (tmp_path / "sub" / "wall.3dm").resolve()
    assert d.form.params["file"].is_absolute()
    assert d.form.params["layer"] == "walls"
    data = design_to_dict(d)
    assert isinstance(data["form"]["params"]["file"], str)
    assert design_from_dict(json.loads(json.dumps(data))) == d


def test_rhino_style_knots_are_padded(tmp_path):
    d = load_design(write(tmp_path, replace(SURF, "knots_u = [0,0,1,1]", "knots_u = [0,1]")))
    assert d.form.params["knots_u"] == (0.0, 0.0, 1.0, 1.0)


def test_default_knots_and_degree(tmp_path):
    text = SURF.replace("knots_u = [0,0,1,1]\n", "").replace("degree_u = 1\n", "")
    d = load_design(write(tmp_path, text))
    assert d.form.params["degree_u"] == 1       # min(3, points - 1)
    assert d.form.params["knots_u"] == (0.0, 0.0, 1.0, 1.0)


def test_quad_kinds(tmp_path):
    d = load_design(EXAMPLES / "coons-wall.toml")
    assert len(d.form.params["edges"]) == 4 and d.form.params["degree"] == 3
    n = load_design(EXAMPLES / "non-standard-wall.toml")
    assert len(n.form.params["corners"]) == 4 and "degree" not in n.form.params


def test_flags(tmp_path):
    d = load_design(write(tmp_path, rect_with(form="swap_uv = true\nreverse_v = true")))
    assert d.form.swap_uv and d.form.reverse_v and not d.form.reverse_u


def test_default_design():
    d = load_design(None)
    assert d.source is None
    assert d.units == "mm"
    assert d.form.kind == "surface"
    assert (d.grid.rows, d.grid.columns) == (5, 10)
    assert d.unit.thickness == 8.0 and d.unit.void and d.unit.label == "back"
    assert d.printer.name == "zprinter-400"
    p = d.form.params
    assert p["degree_u"] == 3 and p["degree_v"] == 3
    assert len(p["points"]) == 7 and all(len(r) == 4 for r in p["points"])
    # no pole: no edge row of control points collapses to one point
    pts = p["points"]
    for edge in (pts[0], pts[-1], [r[0] for r in pts], [r[-1] for r in pts]):
        xs = [q[0] for q in edge]
        ys = [q[1] for q in edge]
        zs = [q[2] for q in edge]
        assert max(xs) - min(xs) + max(ys) - min(ys) + max(zs) - min(zs) > 10.0
    d2 = load_design(None, {"rows": 2, "thickness": 10})
    assert d2.grid.rows == 2 and d2.unit.thickness == 10.0


def test_default_design_curvature():
    """Curvature radii of the default shell stay well above 40 mm (thickness 8)."""
    np = pytest.importorskip("numpy")
    from scipy.interpolate import BSpline

    p = load_design(None).form.params
    pts = np.array(p["points"], dtype=float)
    ku, kv = np.array(p["knots_u"]), np.array(p["knots_v"])

    def basis(k, deg, x, der):
        m = len(k) - deg - 1
        out = np.empty((len(x), m))
        for i in range(m):
            c = np.zeros(m)
            c[i] = 1.0
            b = BSpline(k, c, deg)
            out[:, i] = b.derivative(der)(x) if der else b(x)
        return out

    x = np.linspace(0.0, 1.0, 60)
    bu = [basis(ku, 3, x, i) for i in range(3)]
    bv = [basis(kv, 3, x, i) for i in range(3)]

    def s(a, b):
        return np.einsum("ui,vj,ijk->uvk", bu[a], bv[b], pts)

    su, sv, suu, suv, svv = s(1, 0), s(0, 1), s(2, 0), s(1, 1), s(0, 2)
    n = np.cross(su, sv)
    assert np.linalg.norm(n, axis=-1).min() > 1.0              # regular everywhere (no pole)
    n /= np.linalg.norm(n, axis=-1, keepdims=True)
    E, F, G = (su * su).sum(-1), (su * sv).sum(-1), (sv * sv).sum(-1)
    L, M, N = (suu * n).sum(-1), (suv * n).sum(-1), (svv * n).sum(-1)
    K = (L * N - M * M) / (E * G - F * F)
    H = (E * N - 2 * F * M + G * L) / (2 * (E * G - F * F))
    kmax = np.abs(H) + np.sqrt(np.maximum(H * H - K, 0.0))
    assert 1.0 / kmax.max() > 40.0
    assert K.min() > 0                                          # synclastic


def test_examples_load():
    names = {p.name for p in EXAMPLES.glob("*.toml")}
    assert {"standard-wall.toml", "non-standard-wall.toml", "coons-wall.toml", "curved-wall.toml",
            "shell.toml"} <= names
    std = load_design(EXAMPLES / "standard-wall.toml")
    assert std.form.params["length"] == pytest.approx(406.4)
    assert std.grid.rows * std.grid.columns == 64
    assert std.units == "in" and std.printer.name == "zprinter-400"
    curved = load_design(EXAMPLES / "curved-wall.toml")
    assert (curved.grid.rows, curved.grid.columns) == (10, 16)
    shell = load_design(EXAMPLES / "shell.toml")
    assert shell.form.kind == "surface" and (shell.grid.rows, shell.grid.columns) == (5, 6)


def test_printers():
    z = PRINTERS["zprinter-400"]
    assert z.bed == pytest.approx((203.2, 254.0, 203.2))
    assert z.tolerance == pytest.approx(0.0154 * 25.4) and z.technology == "powder"
    assert PRINTERS["zprinter-z510"].tolerance == pytest.approx(0.0077 * 25.4)
    for name in ("prusa-mk4", "bambu-x1c", "generic-fdm", "generic-resin"):
        assert name in PRINTERS and PRINTERS[name].name == name


def test_slugify():
    assert slugify("Curved Wall #2") == "curved-wall-2"
    assert slugify("***") == "design"
