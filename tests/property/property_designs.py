"""Hypothesis strategies for random but sensible brickwork designs, and helpers to build/check them.

Every strategy returns a raw design table (what ``tomllib`` would return for a design
file), with lengths already in the design's ``units``. Geometry is generated in mm and
converted at the end, so an "in" design describes the same object as its "mm" twin.

Sizes are kept so that one unit stays well under ~150 mm (both printer profiles used
have beds of 200 mm or more), so a failing ``bed`` family is a real finding.
"""

from __future__ import annotations

import math
import tempfile
from collections import Counter
from pathlib import Path

from hypothesis import strategies as st

IN_MM = 25.4
MAX_CELL_MM = 130.0        # nominal cell edge limit (curvature/perturbation may add a little)
MIN_CELL_MM = 25.0

# counters shown at the end of the session (see conftest.pytest_terminal_summary)
STATS: Counter = Counter()


# ---------------------------------------------------------------------------
# TOML writing (no tomli_w in the venv; designs only use tables, lists, numbers, strings, bools)
# ---------------------------------------------------------------------------

def _toml_value(v) -> str:
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, int):
        return str(v)
    if isinstance(v, float):
        if not math.isfinite(v):
            raise ValueError(f"non-finite number {v!r} in a design")
        return repr(v)
    if isinstance(v, str):
        return '"' + v.replace("\\", "\\\\").replace('"', '\\"') + '"'
    if isinstance(v, (list, tuple)):
        return "[" + ", ".join(_toml_value(x) for x in v) + "]"
    raise TypeError(f"cannot write {type(v).__name__} to TOML")


def to_toml(raw: dict, comment: str = "") -> str:
    lines = [f"# {line}" for line in comment.splitlines()] if comment else []
    for k, v in raw.items():
        if not isinstance(v, dict):
            lines.append(f"{k} = {_toml_value(v)}")
    for k, v in raw.items():
        if isinstance(v, dict):
            lines.append("")
            lines.append(f"[{k}]")
            for kk, vv in v.items():
                if isinstance(vv, list) and vv and isinstance(vv[0], list) and len(str(vv)) > 100:
                    lines.append(f"{kk} = [")
                    for item in vv:
                        lines.append(f"  {_toml_value(item)},")
                    lines.append("]")
                else:
                    lines.append(f"{kk} = {_toml_value(vv)}")
    return "\n".join(lines) + "\n"


# ---------------------------------------------------------------------------
# geometry helpers (mm)
# ---------------------------------------------------------------------------

def _r(x: float, nd: int = 3) -> float:
    x = round(float(x), nd)
    return 0.0 if x == 0 else x       # no "-0.0"


def _place(local, theta: float, origin):
    """Wall-local (s along, y out of plane, t up) -> world [x, y, z], rotated by theta in plan."""
    s, y, t = local
    c, sn = math.cos(theta), math.sin(theta)
    return [s * c - y * sn + origin[0], s * sn + y * c + origin[1], t + origin[2]]


def _convex_ccw(pts2d) -> bool:
    """All turns of the closed polygon strictly left, with margin (no bow-tie, no near-degenerate corner)."""
    n = len(pts2d)
    for i in range(n):
        a, b, c = pts2d[i], pts2d[(i + 1) % n], pts2d[(i + 2) % n]
        e1 = (b[0] - a[0], b[1] - a[1])
        e2 = (c[0] - b[0], c[1] - b[1])
        cross = e1[0] * e2[1] - e1[1] * e2[0]
        if cross <= 0.2 * math.hypot(*e1) * math.hypot(*e2):   # turn of at least ~11.5 degrees
            return False
    return True


def _tiny_count(draw, label):
    """1-3 rows or columns, mostly 1 or 2 (the bulk suite: per-design overhead dominates)."""
    return draw(st.sampled_from([1, 1, 2, 2, 2, 3]), label=label)


def _grid_and_cells(draw, max_rows=4, max_cols=5, tiny=False):
    if tiny:
        rows, cols = _tiny_count(draw, "rows"), _tiny_count(draw, "columns")
    else:
        rows = draw(st.integers(1, max_rows), label="rows")
        cols = draw(st.integers(1, max_cols), label="columns")
    cw = draw(st.floats(MIN_CELL_MM, MAX_CELL_MM), label="cell width mm")
    ch = draw(st.floats(MIN_CELL_MM, MAX_CELL_MM), label="cell height mm")
    return rows, cols, cw, ch


def _plan(draw):
    theta = draw(st.sampled_from([0.0, 0.0, math.pi / 6, -math.pi / 3, math.pi / 2, 2.5]), label="plan angle")
    origin = draw(st.sampled_from([(0.0, 0.0, 0.0), (-40.0, 25.0, 10.0), (500.0, -300.0, 0.0)]),
                  label="origin")
    return theta, origin


# ---------------------------------------------------------------------------
# form strategies: each returns (form table in mm, grid (rows, cols), short description)
# ---------------------------------------------------------------------------

@st.composite
def _quad_local_corners(draw, W, H, inplane, outplane):
    m = min(W, H)
    base = [(0.0, 0.0), (W, 0.0), (W, H), (0.0, H)]
    pts = []
    for (s, t) in base:
        ds = draw(st.floats(-inplane, inplane)) * m
        dt = draw(st.floats(-inplane, inplane)) * m
        dy = draw(st.floats(-outplane, outplane)) * m
        pts.append((s + ds, dy, t + dt))
    return pts


@st.composite
def quad_corners_form(draw, tiny=False):
    rows, cols, cw, ch = _grid_and_cells(draw, tiny=tiny)
    W, H = cw * cols, ch * rows
    theta, origin = _plan(draw)
    outplane = draw(st.sampled_from([0.0, 0.08, 0.2]), label="out-of-plane")
    local = draw(_quad_local_corners(W, H, 0.2, outplane).filter(
        lambda p: _convex_ccw([(q[0], q[2]) for q in p])), label="corners")
    corners = [[_r(x) for x in _place(p, theta, origin)] for p in local]
    return {"kind": "quad", "corners": corners}, (rows, cols), "quad-corners"


def _bulged_edge(a, b, n_inner, amp_in, amp_out):
    """Points from a to b (wall-local (s, y, t)), inner points bulged by sin(pi f)."""
    ds, dt = b[0] - a[0], b[2] - a[2]
    L = math.hypot(ds, dt)
    ps, pt = -dt / L, ds / L               # in-plane perpendicular (left of a->b)
    pts = [a]
    for k in range(1, n_inner + 1):
        f = k / (n_inner + 1)
        w = math.sin(math.pi * f)
        pts.append((a[0] + f * ds + amp_in * L * w * ps,
                    a[1] + f * (b[1] - a[1]) + amp_out * L * w,
                    a[2] + f * dt + amp_in * L * w * pt))
    pts.append(b)
    return pts


@st.composite
def quad_edges_form(draw, tiny=False):
    rows, cols, cw, ch = _grid_and_cells(draw, tiny=tiny)
    W, H = cw * cols, ch * rows
    theta, origin = _plan(draw)
    local = draw(_quad_local_corners(W, H, 0.1, 0.1).filter(
        lambda p: _convex_ccw([(q[0], q[2]) for q in p])), label="corners")
    degree = draw(st.sampled_from([1, 2, 3]), label="degree")
    edges = []
    for i in range(4):
        a, b = local[i], local[(i + 1) % 4]
        n_inner = draw(st.integers(0, 3), label=f"edge {i} inner points")
        amp_in = draw(st.floats(-0.08, 0.08), label=f"edge {i} bulge in plane")
        amp_out = draw(st.floats(-0.08, 0.08), label=f"edge {i} bulge out of plane")
        pts = _bulged_edge(a, b, n_inner, amp_in, amp_out)
        edges.append([[_r(x) for x in _place(p, theta, origin)] for p in pts])
    # exact corner matches after rounding: each edge starts where the previous one ends
    for i in range(4):
        edges[(i + 1) % 4][0] = list(edges[i][-1])
    return {"kind": "quad", "edges": edges, "degree": degree}, (rows, cols), "quad-edges"


@st.composite
def two_curves_form(draw, tiny=False):
    rows, cols, cw, ch = _grid_and_cells(draw, tiny=tiny)
    L, H = cw * cols, ch * rows
    theta, origin = _plan(draw)
    degree = draw(st.sampled_from([1, 3]), label="degree")
    nb = draw(st.integers(3, 6), label="bottom points")
    nt = draw(st.integers(3, 6), label="top points")
    waves = draw(st.sampled_from([0.5, 1.0]), label="waves")           # 0.5: a bow, 1: an S
    amp_b = draw(st.floats(0.0, 0.1), label="bottom amplitude") * L
    amp_t = draw(st.floats(0.0, 0.1), label="top amplitude") * L
    phase_t = draw(st.floats(-0.5, 0.5), label="top phase")
    lean = draw(st.floats(-0.3, 0.3), label="top lean") * H            # top curve offset in plan
    shift = draw(st.floats(-0.1, 0.1), label="top shift along") * L
    stretch = draw(st.floats(0.85, 1.15), label="top stretch")
    dz = draw(st.floats(0.0, 0.05), label="top height wobble") * H

    def wave(f, amp, phase):
        return amp * math.sin(2 * math.pi * waves * f + phase)

    bottom = [(L * i / (nb - 1), wave(i / (nb - 1), amp_b, 0.0), 0.0) for i in range(nb)]
    top = []
    for i in range(nt):
        f = i / (nt - 1)
        top.append((shift + stretch * L * f, lean + wave(f, amp_t, phase_t), H + dz * math.sin(3 * math.pi * f)))
    form = {"kind": "two-curves",
            "bottom": [[_r(x) for x in _place(p, theta, origin)] for p in bottom],
            "top": [[_r(x) for x in _place(p, theta, origin)] for p in top],
            "degree": degree}
    return form, (rows, cols), "two-curves"


def _bezier_square(n):
    """Control abscissae on [-1, 1] and control values of x^2 for a degree-(n-1) Bezier (n = 3 or 4)."""
    if n == 3:
        return [-1.0, 0.0, 1.0], [1.0, -1.0, 1.0]
    return [-1.0, -1 / 3, 1 / 3, 1.0], [1.0, -1 / 3, -1 / 3, 1.0]


def _surface_grid(draw, a, b, top=None):
    """Rows/columns so that cells stay under MAX_CELL_MM for a 2a x 2b patch (at most ``top`` each)."""
    cmin = max(1, math.ceil(2 * a / MAX_CELL_MM))
    rmin = max(1, math.ceil(2 * b / MAX_CELL_MM))
    cols = draw(st.integers(cmin, max(cmin, top or 5)), label="columns")
    rows = draw(st.integers(rmin, max(rmin, top or 4)), label="rows")
    return rows, cols


@st.composite
def nurbs_quadric_form(draw, tiny=False):
    """Saddle z = k(x^2 - y^2) or dome z = -k(x^2 + y^2), exact as a Bezier patch, 150-400 mm
    (tiny: 100-260 mm on 1-2 rows and columns, cells under MAX_CELL_MM)."""
    shape = draw(st.sampled_from(["saddle", "dome"]), label="shape")
    lo, hi = (50.0, MAX_CELL_MM) if tiny else (75.0, 200.0)
    a = draw(st.floats(lo, hi), label="half length x")
    b = draw(st.floats(lo, hi), label="half length y")
    rel = draw(st.floats(0.03, 0.2), label="rise / size")
    k = rel * 2 * min(a, b) / max(a, b) ** 2          # max |z| ~ rel x 2 min(a, b)
    n = draw(st.sampled_from([3, 4]), label="control points per side")
    xs, sq = _bezier_square(n)
    sign = 1.0 if shape == "saddle" else -1.0
    theta = draw(st.sampled_from([0.0, 0.4, -1.2]), label="plan angle")
    c, s = math.cos(theta), math.sin(theta)
    weighted = draw(st.booleans(), label="weights")
    w_mid = draw(st.floats(0.8, 1.25), label="middle weight") if weighted else 1.0
    points = []
    for i in range(n):
        row = []
        for j in range(n):
            x, y = a * xs[i], b * xs[j]
            # control values of x^2 on [-a, a] are a^2 sq[i] (and likewise in y)
            z = k * (a * a * sq[i] - sign * b * b * sq[j]) if shape == "saddle" \
                else -k * (a * a * sq[i] + b * b * sq[j])
            p = [_r(x * c - y * s), _r(x * s + y * c), _r(z)]
            if weighted:
                inner = 0 < i < n - 1 and 0 < j < n - 1
                p.append(_r(w_mid if inner else 1.0, 4))
            row.append(p)
        points.append(row)
    deg = n - 1
    form = {"kind": "surface", "degree_u": deg, "degree_v": deg, "points": points}
    if draw(st.booleans(), label="explicit knots"):
        form["knots_u"] = [0] * n + [1] * n
        form["knots_v"] = [0] * n + [1] * n
    rows, cols = _surface_grid(draw, a, b, top=2 if tiny else None)
    return form, (rows, cols), f"surface-{shape}"


@st.composite
def nurbs_bulged_wall_form(draw, tiny=False):
    """A vertical wall patch with a bulge out of its plane (and optionally a bow in plan)."""
    rows, cols, cw, ch = _grid_and_cells(draw, tiny=tiny)
    L, H = cw * cols, ch * rows
    theta, origin = _plan(draw)
    nu = draw(st.integers(4, 6), label="points along")
    nv = draw(st.integers(3, 5), label="points up")
    du = draw(st.sampled_from([2, 3]), label="degree_u")
    dv = draw(st.sampled_from([1, 2, 3]).filter(lambda d: d < nv), label="degree_v")
    bulge = draw(st.floats(-0.15, 0.15), label="bulge") * min(L, H)
    bow = draw(st.floats(-0.15, 0.15), label="plan bow") * L
    points = []
    for i in range(nu):
        f = i / (nu - 1)
        row = []
        for j in range(nv):
            g = j / (nv - 1)
            y = bulge * math.sin(math.pi * f) * math.sin(math.pi * g) + bow * (4 * f * (1 - f))
            row.append([_r(x) for x in _place((L * f, y, H * g), theta, origin)])
        points.append(row)
    form = {"kind": "surface", "degree_u": du, "degree_v": dv, "points": points}
    return form, (rows, cols), "surface-bulged-wall"


@st.composite
def ring_form(draw, tiny=False):
    """A closed surface: two closed curves (first point = last point), so the grid wraps in u.

    Bottom: a circle or ellipse of radius R with an optional radial wave (an S-curve around the
    ring); top: the same shape scaled (a cone or a flare), shifted, turned, at height H.
    """
    cols_min = 3
    if tiny:
        R = draw(st.floats(45.0, 62.0), label="radius mm")
        rows = draw(st.sampled_from([1, 1, 2]), label="rows")
        cols = draw(st.sampled_from([3, 3, 4]), label="columns")
    else:
        R = draw(st.floats(45.0, 150.0), label="radius mm")
        cols_min = max(3, math.ceil(2 * math.pi * R / MAX_CELL_MM))
        cols_max = max(cols_min, math.floor(2 * math.pi * R / MIN_CELL_MM) // 2)
        rows = draw(st.integers(1, 4), label="rows")
        cols = draw(st.integers(cols_min, min(cols_max, cols_min + 6)), label="columns")
    ch = draw(st.floats(MIN_CELL_MM, MAX_CELL_MM * 0.8), label="cell height mm")
    H = ch * rows
    ecc = draw(st.floats(0.8, 1.0), label="ellipse ratio")
    wave_k = draw(st.sampled_from([0, 2, 3]), label="radial waves")
    wave_a = draw(st.floats(0.0, 0.06), label="radial wave amplitude")
    scale_t = draw(st.floats(0.8, 1.15), label="top scale")
    turn_t = draw(st.floats(-0.15, 0.15), label="top turn")
    off = (draw(st.floats(-0.08, 0.08), label="top shift x") * R,
           draw(st.floats(-0.08, 0.08), label="top shift y") * R)
    n = draw(st.integers(10, 16), label="points per curve")
    origin = draw(st.sampled_from([(0.0, 0.0, 0.0), (300.0, -200.0, 15.0)]), label="origin")

    def curve(scale, turn, z, dx, dy):
        pts = []
        for i in range(n):
            phi = 2 * math.pi * i / n
            r = R * scale * (1 + wave_a * math.sin(wave_k * phi))
            x, y = r * math.cos(phi), ecc * r * math.sin(phi)
            c, s = math.cos(turn), math.sin(turn)
            pts.append([_r(x * c - y * s + dx + origin[0]), _r(x * s + y * c + dy + origin[1]),
                        _r(z + origin[2])])
        pts.append(list(pts[0]))                       # closed: the last point is the first
        return pts

    form = {"kind": "two-curves", "bottom": curve(1.0, 0.0, 0.0, 0.0, 0.0),
            "top": curve(scale_t, turn_t, H, *off), "degree": 3}
    return form, (rows, cols), "ring"


FORMS = {
    "quad-corners": quad_corners_form,
    "quad-edges": quad_edges_form,
    "two-curves": two_curves_form,
    "surface-quadric": nurbs_quadric_form,
    "surface-bulged-wall": nurbs_bulged_wall_form,
    "ring": ring_form,
}

# every printer profile of brickwork.design.printers except the metre-scale one, which has
# its own strategy (designs(..., concrete=True): geometry scaled up, its tolerance and gap)
DESKTOP_PRINTERS = ("zprinter-400", "zprinter-z510", "prusa-mk4", "bambu-x1c", "generic-fdm",
                    "generic-resin")
CONCRETE_PRINTER = "concrete-gantry"
CONCRETE_SCALE = 12.0      # a 25-130 mm desktop cell becomes a 0.3-1.6 m concrete cell


# ---------------------------------------------------------------------------
# whole designs
# ---------------------------------------------------------------------------

def _scale_form(form: dict, k: float) -> dict:
    """Lengths of a form table divided by k (mm -> file units); weights and knots unchanged."""
    out = dict(form)
    for key in ("corners", "bottom", "top"):
        if key in out:
            out[key] = [[_r(x / k, 6) for x in p] for p in out[key]]
    if "edges" in out:
        out["edges"] = [[[_r(x / k, 6) for x in p] for p in e] for e in out["edges"]]
    if "points" in out:
        out["points"] = [[[_r(x / k, 6) for x in p[:3]] + list(p[3:]) for p in row] for row in out["points"]]
    return out


@st.composite
def designs(draw, form_strategy, tolerance=None, tiny=False, concrete=False, printers=None):
    """A whole raw design around a form; ``tolerance`` (mm) fixes the connector tolerance.

    ``tiny``: 1-3 rows and columns (the bulk suite). ``concrete``: the form scaled by
    CONCRETE_SCALE for the concrete-gantry profile (3 m bed, 5 mm tolerance, 10 mm joint gap,
    30 mm walls). ``printers``: profiles to sample (default: the two original ones).
    """
    form, (rows, cols), what = draw(form_strategy(tiny=tiny), label="form")
    S = CONCRETE_SCALE if concrete else 1.0
    if concrete:
        form = _scale_form(form, 1.0 / S)
        what = f"{what} concrete"
    units = draw(st.sampled_from(["m", "mm"] if concrete else ["mm", "in"]), label="units")
    k = {"in": IN_MM, "m": 1000.0}.get(units, 1.0)
    # thin (6 mm) to thick (25 mm) units; concrete: 72-300 mm
    thickness = draw(st.floats(6.0, 25.0), label="thickness mm") * S
    if tolerance is None:
        if concrete:
            # None: the profile's own 5 mm
            tolerance = draw(st.sampled_from([None, 2.0, 5.0, 8.0]), label="tolerance mm")
        elif printers is not None:
            tolerance = draw(st.one_of(st.none(), st.floats(0.01, 0.5)), label="tolerance mm")
        else:
            # 0.01 mm or more here (after rounding): tolerance = 0 has its own test (see test_property_build.py)
            tolerance = draw(st.floats(0.01, 0.5), label="tolerance mm")
    unit = {
        "thickness": _r(thickness / k, 6),
        "void": draw(st.booleans(), label="void"),
        "label": draw(st.sampled_from(["back", "none"]), label="label"),
        "allow_unlabelled": True,
    }
    if draw(st.integers(0, 4), label="flip?") == 0:
        unit["flip"] = True
    min_wall = draw(st.sampled_from([None, None, 1.0, 1.2]), label="min wall")
    if min_wall is not None:
        unit["min_wall"] = _r(min_wall * (25.0 if concrete else 1.0) / k, 6)
    grid = {"rows": rows, "columns": cols}
    if draw(st.integers(0, 3), label="spacing?") == 0:
        grid["spacing"] = "parameter"
    raw = {
        "name": f"property {what}",
        "units": units,
        "output_units": draw(st.sampled_from(["m", "mm"] if concrete else ["mm", "mm", "in"]),
                             label="output units"),
        "form": _scale_form(form, k),
        "grid": grid,
        "unit": unit,
        "connectors": {} if tolerance is None else {"tolerance": _r(tolerance / k, 6)},
        "printer": {"profile": CONCRETE_PRINTER if concrete else draw(
            st.sampled_from(list(printers or ("generic-fdm", "zprinter-400"))), label="printer")},
    }
    if not raw["connectors"]:
        del raw["connectors"]
    return raw


# ---------------------------------------------------------------------------
# build + check one design
# ---------------------------------------------------------------------------

class Outcome:
    """What happened to one design: "rejected" (DesignError), "ok", "failed" (check) or "crashed"."""

    def __init__(self, kind, toml, error=None, failures=(), figures=None, phase=None):
        self.kind, self.toml, self.error = kind, toml, error
        self.failures, self.figures, self.phase = list(failures), figures, phase

    def message(self) -> str:
        head = {"failed": "check failed", "crashed": f"crashed in {self.phase}: {self.error!r}"}.get(
            self.kind, self.kind)
        fails = "\n".join(f"  - {f}" for f in self.failures[:40])
        more = f"\n  ... {len(self.failures) - 40} more" if len(self.failures) > 40 else ""
        return f"{head}\n{fails}{more}\n--- design TOML ---\n{self.toml}"


def no_deliverables() -> frozenset:
    """Every deliverable writer's name (plates, rhino, glb, guide): the units and manifest only."""
    from brickwork.deliverables import WRITERS

    return frozenset(name for name, _ in WRITERS)


def build_and_check(raw: dict, workdir: Path | None = None, workers: int = 1,
                    skip: frozenset = frozenset()) -> Outcome:
    """Write raw as TOML, load, build, check. Never raises for brickwork errors; returns an Outcome.

    ``skip``: deliverables not to write (see no_deliverables); every check family of
    run_check runs all the same (none of them reads a deliverable)."""
    import traceback

    from brickwork.design import load_design
    from brickwork.errors import DesignError
    from brickwork.pipeline import build
    from brickwork.verify.check import run_check

    toml = to_toml(raw)
    own = workdir is None
    tmp = tempfile.TemporaryDirectory(prefix="bw-prop-") if own else None
    root = Path(tmp.name) if own else Path(workdir)
    try:
        path = root / "design.toml"
        path.write_text(toml, encoding="utf-8")
        phase = "load_design"
        try:
            design = load_design(path, {})
            phase = "build"
            build(design, root / "out", workers=workers, progress=False, skip=skip)
            phase = "run_check"
            report = run_check(root / "out")
        except DesignError as exc:
            return Outcome("rejected", toml, error=exc, phase=phase)
        except Exception as exc:  # noqa: BLE001 - every other exception is a finding
            tb = traceback.format_exc(limit=6)
            return Outcome("crashed", toml, error=exc, failures=tb.splitlines(), phase=phase)
        if report.ok:
            return Outcome("ok", toml, figures=report.figures)
        return Outcome("failed", toml, failures=report.failures, figures=report.figures, phase="run_check")
    finally:
        if tmp is not None:
            tmp.cleanup()
