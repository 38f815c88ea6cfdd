"""Design files (TOML) -> validated :class:`~brickwork.design.model.Design`.

Every problem raises :class:`~brickwork.errors.DesignError` with the dotted
key (``"grid.rows"``) and a one-line message saying what would be accepted.
Lengths are converted to millimetres with the file's ``units``; weights
(the 4th coordinate of a NURBS point), knots and directions are not scaled.
"""

from __future__ import annotations

import dataclasses

import difflib
import math
import re
import tomllib
from importlib import resources
from pathlib import Path
from typing import Any

from brickwork.design.model import (
    DEFAULT_CHORD_TOLERANCE_MM,
    DEFAULT_LABEL_DEPTH_MM,
    DEFAULT_LABEL_MIN_HEIGHT_MM, DEFAULT_LABEL_TEXT,
    DEFAULT_TAB_DEPTH,
    DEFAULT_TAB_PROTRUSION,
    DEFAULT_TAB_SPAN,
    DEFAULT_VOID_DEPTH,
    DEFAULT_VOID_RATIO,
    MAX_UNITS,
    ConnectorSpec,
    Design,
    FormSpec,
    GridSpec,
    PrinterSpec,
    UnitSpec,
)
from brickwork.design.printers import DEFAULT_PRINTER, load_profile
from brickwork.errors import DesignError
from brickwork.lengths import FACTORS

MAX_ROWS_OR_COLUMNS = 10_000
MAX_DEGREE = 11
DEFAULT_CURVE_DEGREE = 3
DEFAULT_SURFACE_DEGREE = 3
EDGE_MATCH_MM = 1e-3          # quad edges must meet at the corners within this

UNIT_WORDS = {"mm": "millimetres", "cm": "centimetres", "m": "metres", "in": "inches"}
FORM_KINDS = ("rectangle", "quad", "two-curves", "surface")
SPACINGS = ("arc-length", "parameter")
LABELS = ("back", "none")
EDGE_NAMES = ("bottom", "right", "top", "left")

_TOP_KEYS = ("name", "units", "output_units", "form", "grid", "unit", "connectors", "printer")
_SECTIONS = ("form", "grid", "unit", "connectors", "printer")
_FORM_COMMON = ("kind", "swap_uv", "reverse_u", "reverse_v")
_FORM_KIND_KEYS = {
    "rectangle": ("length", "height", "origin", "direction"),
    "quad": ("corners", "edges", "degree"),
    "two-curves": ("bottom", "top", "degree"),
    "surface": ("degree_u", "degree_v", "points", "knots_u", "knots_v", "file", "object", "layer"),
}
_SECTION_KEYS = {
    "grid": ("rows", "columns", "spacing", "fit"),
    "unit": ("thickness", "flip", "void", "void_ratio", "void_depth", "label", "label_depth",
             "label_min_height", "allow_unlabelled", "min_wall", "chord_tolerance", "label_text"),
    "connectors": ("tolerance", "protrusion", "span", "depth"),
    "printer": ("profile",),
}
OVERRIDE_KEYS = ("rows", "columns", "thickness", "tolerance", "output_units", "max_units", "fit")
GRID_FITS = ("none", "bed")

DEFAULT_DESIGN_FILE = "default.toml"


# ---------------------------------------------------------------------------
# small helpers
# ---------------------------------------------------------------------------

def slugify(name: str) -> str:
    """A folder-friendly name: lower case, ``a-z0-9`` and dashes ("curved wall" -> "curved-wall")."""
    slug = re.sub(r"[^a-z0-9]+", "-", str(name).lower()).strip("-")
    return slug or "design"


def _quote_list(items) -> str:
    items = [f"'{i}'" for i in items]
    if len(items) <= 1:
        return "".join(items)
    return ", ".join(items[:-1]) + " or " + items[-1]


def _describe(value: Any) -> str:
    if isinstance(value, bool):
        return f"{str(value).lower()} (a boolean)"
    if isinstance(value, str):
        shown = value if len(value) <= 30 else value[:27] + "..."
        return f"the string {shown!r}"
    if isinstance(value, int):
        return f"the integer {value}"
    if isinstance(value, float):
        return f"the number {value:g}"
    if isinstance(value, dict):
        return "a table"
    if isinstance(value, list):
        return "an array"
    return f"a {type(value).__name__}"


def _fmt(value_mm: float, unit: str) -> str:
    """A length in mm shown in ``unit``."""
    return f"{value_mm / FACTORS[unit]:.4g} {unit}"


def _is_number(value: Any) -> bool:
    return isinstance(value, (int, float)) and not isinstance(value, bool)


def _number(value: Any, key: str, what: str = "a number") -> float:
    if not _is_number(value):
        raise DesignError(key, f"expected {what}, got {_describe(value)}")
    value = float(value)
    if not math.isfinite(value):
        raise DesignError(key, f"expected a finite number, got {value}")
    return value


def _integer(value: Any, key: str, lo: int | None = None, hi: int | None = None,
             hint: str = "") -> int:
    if isinstance(value, bool) or not isinstance(value, int):
        raise DesignError(key, f"expected a whole number{hint}, got {_describe(value)}")
    if lo is not None and value < lo:
        raise DesignError(key, f"must be at least {lo}, got {value}")
    if hi is not None and value > hi:
        raise DesignError(key, f"must be at most {hi}, got {value}")
    return value


def _bool(value: Any, key: str) -> bool:
    if not isinstance(value, bool):
        raise DesignError(key, f"expected true or false, got {_describe(value)}")
    return value


def _string(value: Any, key: str) -> str:
    if not isinstance(value, str):
        raise DesignError(key, f"expected a string, got {_describe(value)}")
    return value


def _choice(value: Any, key: str, choices, what: str = "") -> str:
    if not isinstance(value, str) or value not in choices:
        shown = repr(value) if isinstance(value, str) else _describe(value)
        lead = f"unknown {what} {shown}" if what else f"got {shown}"
        raise DesignError(key, f"{lead}; accepted: {_quote_list(choices)}")
    return value


LABEL_FIELDS = ("id", "row", "column")


def _label_text(value: Any, key: str = "unit.label_text") -> str:
    """A label template: str.format text with the fields {id}, {row}, {column} only; never empty."""
    import string

    text = _string(value, key)
    try:
        parts = list(string.Formatter().parse(text))
    except ValueError as exc:
        raise DesignError(key, f"not a valid template {text!r} ({exc}); write {{id}}, {{row}}, {{column}}, "
                               "and {{ }} for literal braces") from None
    for _, field_name, spec, conv in parts:
        if field_name is None:
            continue
        if field_name not in LABEL_FIELDS or spec or conv:
            shown = "{" + field_name + ("!" + conv if conv else "") + (":" + spec if spec else "") + "}"
            raise DesignError(key, f"unknown field {shown} in {text!r}; accepted: {{id}}, {{row}}, {{column}} "
                                   "(no format spec or conversion)")
    if not text.format(id="A1", row=1, column=1).strip():
        raise DesignError(key, f"{text!r} engraves nothing; give some text, e.g. \"{{id}}\"")
    return text


def _fraction(value: Any, key: str, hi: float = 1.0) -> float:
    x = _number(value, key, "a fraction (a number between 0 and 1)")
    if not 0.0 < x < hi:
        raise DesignError(key, f"must be a fraction strictly between 0 and {hi:g}, got {x:g}")
    return x


def _check_keys(table: dict, accepted, prefix: str, others: dict[str, tuple] | None = None,
                current: str | None = None) -> None:
    """Unknown keys -> DesignError with a suggestion (``others``: keys of other form kinds)."""
    for key in table:
        if key in accepted:
            continue
        dotted = f"{prefix}.{key}" if prefix else key
        if others:
            owners = [kind for kind, keys in others.items() if key in keys]
            if owners:
                kinds = " and ".join(f"'{k}'" for k in owners)
                noun = "kinds" if len(owners) > 1 else "kind"
                own = [k for k in accepted if k not in _FORM_COMMON]
                raise DesignError(
                    dotted,
                    f"'{key}' belongs to form {noun} {kinds}, not '{current}'; "
                    f"a '{current}' form takes {', '.join(own)}")
        close = difflib.get_close_matches(str(key), list(accepted), n=1, cutoff=0.6)
        where = f"in [{prefix}]" if prefix else "at the top level"
        if close:
            raise DesignError(dotted, f"unknown key {where}; did you mean '{close[0]}'?")
        raise DesignError(dotted, f"unknown key {where}; accepted keys: {', '.join(accepted)}")


class _Lengths:
    """Converts length values of one design file to millimetres."""

    def __init__(self, unit: str):
        self.unit = unit
        self.factor = FACTORS[unit]

    def length(self, value: Any, key: str) -> float:
        return _number(value, key, f"a length (a number, in {UNIT_WORDS.get(self.unit, self.unit)})") * self.factor

    def positive(self, value: Any, key: str) -> float:
        x = self.length(value, key)
        if x <= 0:
            raise DesignError(key, f"must be greater than 0, got {x / self.factor:g} {self.unit}")
        return x

    def point(self, value: Any, key: str, where: str = "", weighted: bool = False) -> tuple:
        dims = "3 numbers [x, y, z] or 4 numbers [x, y, z, w]" if weighted else "3 numbers [x, y, z]"
        if not isinstance(value, list) or len(value) not in ((3, 4) if weighted else (3,)):
            got = f"{len(value)} values" if isinstance(value, list) else _describe(value)
            raise DesignError(key, f"{where}expected a point of {dims}, got {got}")
        for x in value:
            if not _is_number(x):
                raise DesignError(key, f"{where}point coordinates must be numbers, got {_describe(x)}")
            if not math.isfinite(float(x)):
                raise DesignError(key, f"{where}point coordinates must be finite, got {float(x)}")
        xyz = tuple(float(x) * self.factor for x in value[:3])
        if len(value) == 4:
            w = float(value[3])
            if w <= 0:
                raise DesignError(key, f"{where}weight (4th coordinate) must be greater than 0, got {w:g}")
            return xyz + (w,)
        return xyz

    def curve(self, value: Any, key: str, where: str = "") -> tuple:
        if not isinstance(value, list):
            raise DesignError(key, f"{where}expected a list of points [[x, y, z], ...], got {_describe(value)}")
        if len(value) < 2:
            raise DesignError(key, f"{where}a curve needs at least 2 points, got {len(value)}")
        return tuple(self.point(p, key, f"{where}point {i + 1}: ") for i, p in enumerate(value))


def _section(raw: dict, name: str) -> dict:
    value = raw.get(name, {})
    if not isinstance(value, dict):
        raise DesignError(name, f"expected a [{name}] table, got {_describe(value)}")
    return value


# ---------------------------------------------------------------------------
# form kinds
# ---------------------------------------------------------------------------

def _degree(value: Any, key: str) -> int:
    return _integer(value, key, 1, MAX_DEGREE, hint=f" from 1 to {MAX_DEGREE}")


def _require(table: dict, key: str, prefix: str, why: str) -> Any:
    if key not in table:
        raise DesignError(f"{prefix}.{key}", f"missing; {why}")
    return table[key]


def _form_rectangle(form: dict, L: _Lengths) -> dict:
    why = "a 'rectangle' form needs length and height"
    length = L.positive(_require(form, "length", "form", why), "form.length")
    height = L.positive(_require(form, "height", "form", why), "form.height")
    origin = L.point(form["origin"], "form.origin") if "origin" in form else (0.0, 0.0, 0.0)
    direction = (1.0, 0.0, 0.0)
    if "direction" in form:
        d = form["direction"]
        if not isinstance(d, list) or len(d) != 3:
            got = f"{len(d)} values" if isinstance(d, list) else _describe(d)
            raise DesignError("form.direction", f"expected a vector of 3 numbers [dx, dy, dz], got {got}")
        direction = tuple(_number(x, "form.direction") for x in d)
        if math.hypot(*direction) == 0.0:
            raise DesignError("form.direction", "must not be the zero vector")
    return {"length": length, "height": height, "origin": origin, "direction": direction}


def _form_quad(form: dict, L: _Lengths) -> dict:
    if "corners" in form and "edges" in form:
        raise DesignError("form.corners", "give either corners (4 points) or edges (4 curves), not both")
    if "corners" in form:
        if "degree" in form:
            raise DesignError("form.degree", "degree applies to quad edges only, not to corners")
        corners = form["corners"]
        if not isinstance(corners, list) or len(corners) != 4:
            got = f"{len(corners)} entries" if isinstance(corners, list) else _describe(corners)
            raise DesignError("form.corners", "expected 4 points (bottom-left, bottom-right, top-right, "
                                              f"top-left), got {got}")
        return {"corners": tuple(L.point(p, "form.corners", f"corner {i + 1}: ")
                                 for i, p in enumerate(corners))}
    if "edges" in form:
        edges = form["edges"]
        if not isinstance(edges, list) or len(edges) != 4:
            got = f"{len(edges)} entries" if isinstance(edges, list) else _describe(edges)
            raise DesignError("form.edges", "expected 4 point lists (bottom L->R, right B->T, top R->L, "
                                            f"left T->B), got {got}")
        curves = tuple(L.curve(e, "form.edges", f"edge {i + 1} ({EDGE_NAMES[i]}): ")
                       for i, e in enumerate(edges))
        for i in range(4):
            a, b = curves[i][-1], curves[(i + 1) % 4][0]
            gap = math.dist(a, b)
            if gap > EDGE_MATCH_MM:
                raise DesignError(
                    "form.edges",
                    f"the {EDGE_NAMES[i]} edge ends at {_fmt_point(a, L.unit)} but the "
                    f"{EDGE_NAMES[(i + 1) % 4]} edge starts at {_fmt_point(b, L.unit)}; "
                    "each edge must start where the previous one ends")
        degree = _degree(form["degree"], "form.degree") if "degree" in form else DEFAULT_CURVE_DEGREE
        return {"edges": curves, "degree": degree}
    raise DesignError("form.corners", "missing; a 'quad' form needs corners (4 points) or edges (4 curves)")


def _fmt_point(p, unit: str) -> str:
    f = FACTORS[unit]
    return "[" + ", ".join(f"{x / f:.6g}" for x in p[:3]) + "]"


def _form_two_curves(form: dict, L: _Lengths) -> dict:
    why = "a 'two-curves' form needs bottom and top point lists"
    bottom = L.curve(_require(form, "bottom", "form", why), "form.bottom")
    top = L.curve(_require(form, "top", "form", why), "form.top")
    degree = _degree(form["degree"], "form.degree") if "degree" in form else DEFAULT_CURVE_DEGREE
    return {"bottom": bottom, "top": top, "degree": degree}


def _knots(value: Any, key: str, n: int, p: int) -> tuple:
    full, short = n + p + 1, n + p - 1
    if not isinstance(value, list):
        raise DesignError(key, f"expected a list of {full} knots, got {_describe(value)}")
    knots = [_number(k, key, "knots to be numbers") for k in value]
    if len(knots) == short:               # Rhino/openNURBS style: no outer repeats
        knots = [knots[0]] + knots + [knots[-1]]
    if len(knots) != full:
        raise DesignError(key, f"expected {full} knots (points + degree + 1) or {short} "
                               f"(Rhino style) for {n} points of degree {p}, got {len(value)}")
    if any(b < a for a, b in zip(knots, knots[1:])):
        raise DesignError(key, "knots must not decrease")
    if not knots[p] < knots[n]:
        raise DesignError(key, "knots give an empty parameter domain (all the inner knots are equal)")
    return tuple(knots)


def _clamped_uniform(n: int, p: int) -> tuple:
    inner = n - p - 1
    return tuple([0.0] * (p + 1) + [(i + 1) / (inner + 1) for i in range(inner)] + [1.0] * (p + 1))


def _form_surface(form: dict, L: _Lengths, base_dir: Path | None) -> dict:
    inline = [k for k in ("degree_u", "degree_v", "points", "knots_u", "knots_v") if k in form]
    if "file" in form:
        if inline:
            raise DesignError(f"form.{inline[0]}", "give either file or inline points, not both")
        name = _string(form["file"], "form.file")
        path = Path(name).expanduser()
        if not path.is_absolute():
            path = (base_dir or Path.cwd()) / path
        path = path.resolve()
        if not path.is_file():
            raise DesignError("form.file", f"file not found: {path}")
        params: dict[str, Any] = {"file": path}
        if "object" in form and "layer" in form:
            raise DesignError("form.object", "give either object or layer, not both")
        if "object" in form:
            params["object"] = _string(form["object"], "form.object")
        if "layer" in form:
            params["layer"] = _string(form["layer"], "form.layer")
        return params
    for k in ("object", "layer"):
        if k in form:
            raise DesignError(f"form.{k}", f"{k} applies only to a surface read from a file")
    grid = _require(form, "points", "form",
                    "a 'surface' form needs inline points (with degree_u, degree_v, knots_u, knots_v) or a file")
    if not isinstance(grid, list) or len(grid) < 2 or not all(isinstance(r, list) for r in grid):
        raise DesignError("form.points", "expected a grid of points: a list of at least 2 rows "
                                         "points[i] (along u), each a list of [x, y, z] or [x, y, z, w]")
    n_v = len(grid[0])
    if n_v < 2:
        raise DesignError("form.points", f"each row of points needs at least 2 points, got {n_v}")
    points = []
    dims = None
    for i, row in enumerate(grid):
        if len(row) != n_v:
            raise DesignError("form.points", f"all rows of points must have the same length: "
                                             f"row 1 has {n_v} points, row {i + 1} has {len(row)}")
        out = []
        for j, p in enumerate(row):
            q = L.point(p, "form.points", f"point [{i}][{j}]: ", weighted=True)
            if dims is None:
                dims = len(q)
            elif len(q) != dims:
                raise DesignError("form.points", f"point [{i}][{j}]: give all points with weights "
                                                 "[x, y, z, w] or none")
            out.append(q)
        points.append(tuple(out))
    n_u = len(points)
    du = _degree(form["degree_u"], "form.degree_u") if "degree_u" in form else min(DEFAULT_SURFACE_DEGREE, n_u - 1)
    dv = _degree(form["degree_v"], "form.degree_v") if "degree_v" in form else min(DEFAULT_SURFACE_DEGREE, n_v - 1)
    if n_u <= du:
        raise DesignError("form.degree_u", f"degree {du} needs at least {du + 1} rows of points, got {n_u}")
    if n_v <= dv:
        raise DesignError("form.degree_v", f"degree {dv} needs at least {dv + 1} points per row, got {n_v}")
    ku = _knots(form["knots_u"], "form.knots_u", n_u, du) if "knots_u" in form else _clamped_uniform(n_u, du)
    kv = _knots(form["knots_v"], "form.knots_v", n_v, dv) if "knots_v" in form else _clamped_uniform(n_v, dv)
    return {"degree_u": du, "degree_v": dv, "points": tuple(points), "knots_u": ku, "knots_v": kv}


def _form(form: dict, L: _Lengths, base_dir: Path | None) -> FormSpec:
    if not form:
        raise DesignError("form", f"missing [form] section; it needs kind = {_quote_list(FORM_KINDS)}")
    if "kind" not in form:
        raise DesignError("form.kind", f"missing; choose {_quote_list(FORM_KINDS)}")
    kind = _choice(form["kind"], "form.kind", FORM_KINDS, "form kind")
    others = {k: v for k, v in _FORM_KIND_KEYS.items() if k != kind}
    _check_keys(form, _FORM_COMMON + _FORM_KIND_KEYS[kind], "form", others, kind)
    flags = {k: _bool(form[k], f"form.{k}") for k in ("swap_uv", "reverse_u", "reverse_v") if k in form}
    if kind == "rectangle":
        params = _form_rectangle(form, L)
    elif kind == "quad":
        params = _form_quad(form, L)
    elif kind == "two-curves":
        params = _form_two_curves(form, L)
    else:
        params = _form_surface(form, L, base_dir)
    return FormSpec(kind=kind, params=params, **flags)


# ---------------------------------------------------------------------------
# the whole design
# ---------------------------------------------------------------------------

def _read_toml(path: Path) -> dict:
    try:
        text = path.read_bytes().decode("utf-8")
    except FileNotFoundError:
        raise DesignError("design file", f"{path}: no such file") from None
    except IsADirectoryError:
        raise DesignError("design file", f"{path}: is a folder, expected a .toml design file") from None
    except UnicodeDecodeError:
        raise DesignError("design file", f"{path}: not UTF-8 text") from None
    except OSError as exc:
        raise DesignError("design file", f"{path}: cannot read ({exc.strerror or exc})") from None
    try:
        return tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        msg = " ".join(str(exc).split())
        raise DesignError("design file", f"{path}: not valid TOML: {msg}") from None


def _apply_overrides(raw: dict, overrides: dict) -> int:
    """Put CLI overrides into the raw tables (file units); returns the unit-count limit."""
    max_units = MAX_UNITS
    for key, value in overrides.items():
        if value is None:
            continue
        if key not in OVERRIDE_KEYS:
            raise DesignError(f"overrides.{key}", f"unknown override; accepted: {', '.join(OVERRIDE_KEYS)}")
        if key in ("rows", "columns", "fit"):
            raw.setdefault("grid", {})[key] = value
        elif key == "thickness":
            raw.setdefault("unit", {})[key] = value
        elif key == "tolerance":
            raw.setdefault("connectors", {})[key] = value
        elif key == "output_units":
            raw[key] = value
        elif key == "max_units":
            max_units = _integer(value, "max_units", 1)
    return max_units


def design_from_raw(raw: dict, source: Path | None = None, overrides: dict | None = None,
                    default_name: str = "design") -> Design:
    """Validate a parsed design table (as ``tomllib`` returns it) into a Design."""
    raw = {k: (dict(v) if isinstance(v, dict) else v) for k, v in raw.items()}
    _check_keys(raw, _TOP_KEYS, "")
    for name in _SECTIONS:
        if name in raw:
            _section(raw, name)
    max_units = _apply_overrides(raw, dict(overrides or {}))

    name = _string(raw["name"], "name").strip() if "name" in raw else default_name
    if not name:
        raise DesignError("name", "must not be empty")
    units = _choice(raw.get("units", "mm"), "units", tuple(FACTORS), "length unit")
    output_units = _choice(raw.get("output_units", "mm"), "output_units", tuple(FACTORS), "length unit")
    L = _Lengths(units)
    f = L.factor

    base_dir = source.parent if source is not None else None
    form = _form(_section(raw, "form"), L, base_dir)

    # grid
    g = _section(raw, "grid")
    _check_keys(g, _SECTION_KEYS["grid"], "grid")
    fit = _choice(g.get("fit", "none"), "grid.fit", GRID_FITS, "grid fit")
    if fit == "bed":   # chosen at build time (brickwork.job.bedfit); any rows / columns given are ignored
        rows = columns = 1
    else:
        rows = _integer(_require(g, "rows", "grid", "give the number of rows of units (or fit = \"bed\")"),
                        "grid.rows", 1, MAX_ROWS_OR_COLUMNS, hint=" of rows (1 or more)")
        columns = _integer(_require(g, "columns", "grid", "give the number of columns of units "
                                                          "(or fit = \"bed\")"),
                           "grid.columns", 1, MAX_ROWS_OR_COLUMNS, hint=" of columns (1 or more)")
    if rows * columns > max_units:
        raise DesignError("grid", f"{rows} x {columns} = {rows * columns} units is more than the limit of "
                                  f"{max_units}; it can be raised with --max-units")
    spacing = _choice(g.get("spacing", "arc-length"), "grid.spacing", SPACINGS, "spacing")
    grid = GridSpec(rows=rows, columns=columns, spacing=spacing, fit=fit)

    # printer
    p = _section(raw, "printer")
    _check_keys(p, _SECTION_KEYS["printer"], "printer")
    printer = load_profile(_string(p.get("profile", DEFAULT_PRINTER), "printer.profile"), base_dir)

    # unit
    u = _section(raw, "unit")
    _check_keys(u, _SECTION_KEYS["unit"], "unit")
    thickness = L.positive(_require(u, "thickness", "unit", f"give the unit thickness (in {UNIT_WORDS.get(units, units)})"),
                           "unit.thickness")
    unit = UnitSpec(
        thickness=thickness,
        flip=_bool(u["flip"], "unit.flip") if "flip" in u else False,
        void=_bool(u["void"], "unit.void") if "void" in u else True,
        void_ratio=_fraction(u["void_ratio"], "unit.void_ratio", 0.5) if "void_ratio" in u else DEFAULT_VOID_RATIO,
        void_depth=_fraction(u["void_depth"], "unit.void_depth") if "void_depth" in u else DEFAULT_VOID_DEPTH,
        label=_choice(u.get("label", "back"), "unit.label", LABELS, "label placement"),
        label_depth=L.positive(u["label_depth"], "unit.label_depth") if "label_depth" in u
        else DEFAULT_LABEL_DEPTH_MM,
        label_min_height=L.positive(u["label_min_height"], "unit.label_min_height")
        if "label_min_height" in u else DEFAULT_LABEL_MIN_HEIGHT_MM,
        allow_unlabelled=_bool(u["allow_unlabelled"], "unit.allow_unlabelled") if "allow_unlabelled" in u
        else False,
        min_wall=L.positive(u["min_wall"], "unit.min_wall") if "min_wall" in u else printer.min_wall,
        chord_tolerance=L.positive(u["chord_tolerance"], "unit.chord_tolerance") if "chord_tolerance" in u
        else DEFAULT_CHORD_TOLERANCE_MM,
        label_text=_label_text(u["label_text"]) if "label_text" in u else DEFAULT_LABEL_TEXT,
    )

    # connectors
    c = _section(raw, "connectors")
    _check_keys(c, _SECTION_KEYS["connectors"] + ("joint_gap",), "connectors")   # joint_gap: into printer
    if "tolerance" in c:
        tolerance = L.length(c["tolerance"], "connectors.tolerance")
        if tolerance < 0:
            raise DesignError("connectors.tolerance", f"must be 0 or more, got {tolerance / f:g} {units}")
    else:
        tolerance = printer.tolerance
    if "joint_gap" in c:        # the design's own mortar joint, instead of the profile's
        gap = L.length(c["joint_gap"], "connectors.joint_gap")
        if gap < 0:
            raise DesignError("connectors.joint_gap", f"must be 0 or more, got {gap / f:g} {units}")
        printer = dataclasses.replace(printer, joint_gap=gap)
    connectors = ConnectorSpec(
        tolerance=tolerance,
        protrusion=_fraction(c["protrusion"], "connectors.protrusion") if "protrusion" in c
        else DEFAULT_TAB_PROTRUSION,
        span=_fraction(c["span"], "connectors.span") if "span" in c else DEFAULT_TAB_SPAN,
        depth=_fraction(c["depth"], "connectors.depth") if "depth" in c else DEFAULT_TAB_DEPTH,
    )

    design = Design(name=name, units=units, output_units=output_units, form=form, grid=grid, unit=unit,
                    connectors=connectors, printer=printer, source=source)
    _check_numbers(design, "connectors.joint_gap" if "joint_gap" in c else "printer.joint_gap")
    return design


def _check_numbers(d: Design, gap_key: str = "printer.joint_gap") -> None:
    """Thickness / tolerance / depth combinations that need no geometry (``gap_key``: where
    the joint gap was set, for the message)."""
    t, tol, units = d.unit.thickness, d.connectors.tolerance, d.units
    skin = t * (1.0 - d.connectors.depth) / 2.0       # material beside the tab, each side
    min_wall = d.unit.min_wall
    if skin - min_wall <= 0:
        need = 2.0 * min_wall / (1.0 - d.connectors.depth)
        raise DesignError("unit.thickness",
                          f"{_fmt(t, units)} is too thin for connectors of depth {d.connectors.depth:g}: "
                          f"the skin beside each notch would be thinner than min_wall {_fmt(min_wall, units)}; "
                          f"use a thickness above {_fmt(need, units)}")
    # the effective minimum wall is max(min_wall, 3 x tolerance), hence two limits
    if skin - min_wall <= skin / 4.0:
        limit, why = skin - min_wall, "thickness x (1 - depth) / 2 - min_wall"
    else:
        limit, why = skin / 4.0, "thickness x (1 - depth) / 8, as the wall must also be 3 x tolerance"
    if tol >= limit:
        raise DesignError("connectors.tolerance",
                          f"{_fmt(tol, units)} is too large for thickness {_fmt(t, units)}: the notch would cut "
                          f"through the skin; it must be below {_fmt(limit, units)} ({why})")
    gap = d.printer.joint_gap          # the notch reaches tolerance + gap / 2 beyond the design tab
    if gap > 0 and tol + 0.5 * gap >= skin - min_wall:
        raise DesignError(gap_key,
                          f"{_fmt(gap, units)} is too wide for thickness {_fmt(t, units)} with tolerance "
                          f"{_fmt(tol, units)}: the notch, grown by the tolerance and half the gap, would leave "
                          f"less than min_wall {_fmt(min_wall, units)} of skin; tolerance + joint_gap / 2 must be "
                          f"below {_fmt(skin - min_wall, units)} (thickness x (1 - depth) / 2 - min_wall)")
    wall = d.min_wall
    if d.unit.void and t * (1.0 - d.unit.void_depth) < wall:
        raise DesignError("unit.void_depth",
                          f"{d.unit.void_depth:g} leaves {_fmt(t * (1.0 - d.unit.void_depth), units)} of material "
                          f"under the void, less than the minimum wall {_fmt(wall, units)}; use a smaller fraction")
    if d.unit.label == "back" and d.unit.label_depth + wall >= t:
        raise DesignError("unit.label_depth",
                          f"{_fmt(d.unit.label_depth, units)} plus the minimum wall {_fmt(wall, units)} is not "
                          f"less than the thickness {_fmt(t, units)}; use a shallower label")


def load_design(path: str | Path | None = None, overrides: dict | None = None) -> Design:
    """Read and validate a design file; ``None`` loads the built-in default design.

    ``overrides`` (values in the file's length unit) may set ``rows``,
    ``columns``, ``thickness``, ``tolerance``, ``output_units`` and
    ``max_units`` (the limit on rows x columns).
    """
    if path is None:
        text = resources.files("brickwork.design").joinpath(DEFAULT_DESIGN_FILE).read_text("utf-8")
        raw = tomllib.loads(text)
        return design_from_raw(raw, None, overrides, default_name="default")
    source = Path(path).expanduser().resolve()
    raw = _read_toml(source)
    return design_from_raw(raw, source, overrides, default_name=source.stem)


# ---------------------------------------------------------------------------
# dict round trip (manifest)
# ---------------------------------------------------------------------------

def _to_json(value: Any) -> Any:
    if isinstance(value, Path):
        return str(value)
    if isinstance(value, (tuple, list)):
        return [_to_json(v) for v in value]
    if isinstance(value, dict):
        return {str(k): _to_json(v) for k, v in value.items()}
    return value


def _to_tuples(value: Any) -> Any:
    if isinstance(value, list):
        return tuple(_to_tuples(v) for v in value)
    return value


def design_to_dict(design: Design) -> dict:
    """JSON-able dict of the resolved design (every length in mm; ``units`` records the file's unit)."""
    return {
        "name": design.name,
        "units": design.units,
        "output_units": design.output_units,
        "form": {
            "kind": design.form.kind,
            "params": _to_json(design.form.params),
            "swap_uv": design.form.swap_uv,
            "reverse_u": design.form.reverse_u,
            "reverse_v": design.form.reverse_v,
        },
        "grid": {"rows": design.grid.rows, "columns": design.grid.columns, "spacing": design.grid.spacing,
                 "fit": design.grid.fit},
        "unit": {k: getattr(design.unit, k) for k in _SECTION_KEYS["unit"]},
        "connectors": {k: getattr(design.connectors, k) for k in _SECTION_KEYS["connectors"]},
        "printer": {
            "name": design.printer.name,
            "bed": list(design.printer.bed),
            "tolerance": design.printer.tolerance,
            "technology": design.printer.technology,
            "joint_gap": design.printer.joint_gap,
            "min_wall": design.printer.min_wall,
            "density": design.printer.density,
            "spacing": design.printer.spacing,
            "source": design.printer.source,
        },
        "source": str(design.source) if design.source is not None else None,
        "notes": list(design.notes),
    }


def _printer_extras(printer: dict) -> dict:
    """The profile keys added after the first manifests (their defaults when absent)."""
    base = PrinterSpec(name="", bed=(1.0, 1.0, 1.0), tolerance=0.0)
    out = {k: float(printer.get(k, getattr(base, k))) for k in ("joint_gap", "min_wall", "density", "spacing")}
    out["source"] = str(printer.get("source", base.source))
    return out


def design_from_dict(d: dict) -> Design:
    """Inverse of :func:`design_to_dict` (no re-validation; the dict came from a valid design)."""
    try:
        form = d["form"]
        params = {}
        for key, value in form["params"].items():
            if key == "file":
                params[key] = Path(value)
            elif isinstance(value, list):
                params[key] = _to_tuples(value)
            else:
                params[key] = value
        printer = d["printer"]
        return Design(
            name=d["name"],
            units=d["units"],
            output_units=d["output_units"],
            form=FormSpec(kind=form["kind"], params=params, swap_uv=bool(form.get("swap_uv", False)),
                          reverse_u=bool(form.get("reverse_u", False)),
                          reverse_v=bool(form.get("reverse_v", False))),
            grid=GridSpec(**d["grid"]),
            unit=UnitSpec(**d["unit"]),
            connectors=ConnectorSpec(**d["connectors"]),
            printer=PrinterSpec(name=printer["name"], bed=tuple(float(x) for x in printer["bed"]),
                                tolerance=float(printer["tolerance"]),
                                technology=printer.get("technology", "powder"),
                                **_printer_extras(printer)),
            source=Path(d["source"]) if d.get("source") else None,
            notes=tuple(d.get("notes", ())),
        )
    except (KeyError, TypeError, AttributeError) as exc:
        raise DesignError("design", f"the recorded design is incomplete or malformed ({exc!r})") from None
