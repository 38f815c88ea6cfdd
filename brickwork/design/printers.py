"""Printer profiles: build volume, technology, clearances, walls and material.

``PRINTERS[name]`` is a :class:`~brickwork.design.model.PrinterSpec` (mm).
The tolerance is the clearance per side that a tab needs in its notch on that
printer; it is the default of ``[connectors] tolerance``. ``min_wall`` is the
default of ``[unit] min_wall``. Each profile's ``source`` says where its
numbers come from; figures that are brickwork's own estimates say so.

A user profile is a TOML file with the same keys (``load_profile``)::

    name = "my printer"          # default: the file name
    units = "mm"                 # length unit of this file: mm, cm, m, in
    technology = "fdm"           # powder | fdm | resin | concrete
    bed = [220, 220, 250]        # build volume x, y, z
    tolerance = 0.2              # clearance per side
    joint_gap = 0                # gap between neighbouring units' interface faces
    min_wall = 1.2
    density = 1.24               # g/cm^3
    spacing = 5                  # between parts on a plate
    source = "measured on our machine"
"""

from __future__ import annotations

import difflib
import math
import tomllib
from pathlib import Path

from brickwork.design.model import PrinterSpec
from brickwork.errors import DesignError
from brickwork.lengths import FACTORS, IN

DEFAULT_PRINTER = "zprinter-400"

TECHNOLOGIES = ("powder", "fdm", "resin", "concrete")
PROFILE_KEYS = ("name", "units", "technology", "bed", "tolerance", "joint_gap", "min_wall", "density",
                "spacing", "source")
REQUIRED_KEYS = ("technology", "bed", "tolerance")

# defaults of a user profile's optional keys, by technology (mm, g/cm^3)
TECHNOLOGY_DEFAULTS = {
    "powder": {"min_wall": 1.5, "density": 1.3, "spacing": 3.0, "joint_gap": 0.0},
    "fdm": {"min_wall": 1.2, "density": 1.24, "spacing": 5.0, "joint_gap": 0.0},
    "resin": {"min_wall": 1.0, "density": 1.15, "spacing": 3.0, "joint_gap": 0.0},
    "concrete": {"min_wall": 30.0, "density": 2.2, "spacing": 100.0, "joint_gap": 10.0},
}
MAX_JOINT_GAP_FRACTION = 0.5  # of the bed's smallest side: anything larger is a typo

_ZCORP_DENSITY = ("density 1.3 g/cm^3 is brickwork's estimate for infiltrated plaster-based powder "
                  "parts, not a measured figure: weigh a printed unit to refine it")

PRINTERS: dict[str, PrinterSpec] = {
    "zprinter-400": PrinterSpec(
        name="zprinter-400",
        bed=(8 * IN, 10 * IN, 8 * IN),
        tolerance=0.0154 * IN,
        technology="powder",
        joint_gap=0.0,
        min_wall=1.5,
        density=1.3,
        spacing=3.0,
        source=("Z Corporation ZPrinter 310/400 class powder printer used in Griffith's thesis (2006, "
                "section 3.3.7): build volume 8 x 10 x 8 in (Z Corp specification sheet); clearance "
                "0.0154 in per side from the thesis's fit tests; min_wall 1.5 mm and spacing 3 mm are "
                "brickwork defaults (thin powder walls break when depowdered); " + _ZCORP_DENSITY),
    ),
    "zprinter-z510": PrinterSpec(
        name="zprinter-z510",
        bed=(10 * IN, 14 * IN, 8 * IN),
        tolerance=0.0077 * IN,
        technology="powder",
        joint_gap=0.0,
        min_wall=1.5,
        density=1.3,
        spacing=3.0,
        source=("Z Corp Z510: build volume 10 x 14 x 8 in (Z Corp specification sheet); its finer "
                "600 x 540 dpi resolution (thesis 3.3.7) halves the clearance to 0.0077 in per side "
                "(brickwork's scaling of the ZPrinter 400 figure); min_wall and spacing as for the "
                "zprinter-400; " + _ZCORP_DENSITY),
    ),
    "prusa-mk4": PrinterSpec(
        name="prusa-mk4",
        bed=(250.0, 210.0, 220.0),
        tolerance=0.20,
        technology="fdm",
        joint_gap=0.0,
        min_wall=1.2,
        density=1.24,
        spacing=5.0,
        source=("Prusa MK4: build volume 250 x 210 x 220 mm (Prusa Research specification); 0.20 mm "
                "per side is the usual clearance for slip fits with a 0.4 mm nozzle; min_wall 1.2 mm "
                "= three 0.4 mm perimeters; density 1.24 g/cm^3 is PLA's (filament data sheets), "
                "the part's is lower with sparse infill"),
    ),
    "bambu-x1c": PrinterSpec(
        name="bambu-x1c",
        bed=(256.0, 256.0, 256.0),
        tolerance=0.15,
        technology="fdm",
        joint_gap=0.0,
        min_wall=1.2,
        density=1.24,
        spacing=5.0,
        source=("Bambu Lab X1 Carbon: build volume 256 x 256 x 256 mm (Bambu Lab specification); "
                "0.15 mm per side (brickwork's choice: its dimensional accuracy is a little better "
                "than typical FDM); min_wall 1.2 mm = three 0.4 mm perimeters; PLA 1.24 g/cm^3"),
    ),
    "generic-fdm": PrinterSpec(
        name="generic-fdm",
        bed=(200.0, 200.0, 200.0),
        tolerance=0.25,
        technology="fdm",
        joint_gap=0.0,
        min_wall=1.6,
        density=1.24,
        spacing=5.0,
        source=("a cautious profile for an unknown FDM printer (brickwork's choice): a 200 mm cube "
                "fits most desktop machines; 0.25 mm per side; min_wall 1.6 mm = four 0.4 mm "
                "perimeters; PLA 1.24 g/cm^3"),
    ),
    "generic-resin": PrinterSpec(
        name="generic-resin",
        bed=(143.0, 89.0, 175.0),
        tolerance=0.10,
        technology="resin",
        joint_gap=0.0,
        min_wall=1.0,
        density=1.15,
        spacing=3.0,
        source=("a cautious profile for a mid-size MSLA resin printer (the 143 x 89 x 175 mm class of "
                "6-inch-screen machines); 0.10 mm per side; min_wall 1.0 mm and density 1.15 g/cm^3 "
                "(cured standard resin, resin data sheets give 1.1-1.2) are brickwork's estimates"),
    ),
    "concrete-gantry": PrinterSpec(
        name="concrete-gantry",
        bed=(3000.0, 3000.0, 2000.0),
        tolerance=5.0,
        technology="concrete",
        joint_gap=10.0,
        min_wall=30.0,
        density=2.2,
        spacing=100.0,
        source=("a life-size gantry printer extruding mortar (brickwork's representative figures, not "
                "one machine): a 3 x 3 x 2 m cell; 5 mm per side, as an extruded bead of about 30 mm "
                "wide and 10 mm high deviates by several mm; joint_gap 10 mm, the usual masonry "
                "mortar joint (3/8 in); min_wall 30 mm, one bead; density 2.2 g/cm^3 of hardened "
                "printable mortar; 100 mm between parts for the nozzle and handling"),
    ),
}


def is_profile_path(value: str) -> bool:
    """A ``[printer] profile`` value names a file when it ends in .toml or holds a path separator."""
    return value.lower().endswith(".toml") or "/" in value or "\\" in value


def _num(value, key: str, where: str, what: str) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise DesignError(key, f"{where}expected {what}, got {value!r}")
    x = float(value)
    if not math.isfinite(x):
        raise DesignError(key, f"{where}expected a finite number, got {x}")
    return x


def profile_from_table(table: dict, path: Path | None = None, default_name: str = "custom") -> PrinterSpec:
    """Validate a user profile table (as ``tomllib`` reads it) into a PrinterSpec (mm).

    Every problem raises DesignError with key ``printer.<key>`` and a message
    naming the file.
    """
    where = f"in the printer profile {path}: " if path is not None else "in the printer profile: "
    for key in table:
        if key not in PROFILE_KEYS:
            close = difflib.get_close_matches(str(key), PROFILE_KEYS, n=1, cutoff=0.6)
            hint = f"did you mean '{close[0]}'?" if close else f"accepted keys: {', '.join(PROFILE_KEYS)}"
            raise DesignError(f"printer.{key}", f"{where}unknown key; {hint}")
    for key in REQUIRED_KEYS:
        if key not in table:
            raise DesignError(f"printer.{key}", f"{where}missing; a profile needs {', '.join(REQUIRED_KEYS)}")
    units = table.get("units", "mm")
    if not isinstance(units, str) or units not in FACTORS:
        raise DesignError("printer.units", f"{where}unknown length unit {units!r}; accepted: {', '.join(FACTORS)}")
    f = FACTORS[units]
    technology = table["technology"]
    if not isinstance(technology, str) or technology not in TECHNOLOGIES:
        raise DesignError("printer.technology",
                          f"{where}unknown technology {technology!r}; accepted: {', '.join(TECHNOLOGIES)}")
    name = table.get("name", default_name)
    if not isinstance(name, str) or not name.strip():
        raise DesignError("printer.name", f"{where}expected a non-empty string, got {name!r}")
    bed = table["bed"]
    if not isinstance(bed, list) or len(bed) != 3:
        raise DesignError("printer.bed", f"{where}expected 3 lengths [x, y, z] in {units}, got {bed!r}")
    bed_mm = tuple(_num(b, "printer.bed", where, f"a length in {units}") * f for b in bed)
    if min(bed_mm) <= 0:
        raise DesignError("printer.bed", f"{where}every side must be greater than 0, got {bed!r}")
    tolerance = _num(table["tolerance"], "printer.tolerance", where, f"a length in {units}") * f
    if tolerance < 0:
        raise DesignError("printer.tolerance", f"{where}must be 0 or more, got {table['tolerance']!r}")
    defaults = TECHNOLOGY_DEFAULTS[technology]
    values = {}
    for key in ("joint_gap", "min_wall", "spacing"):
        if key in table:
            x = _num(table[key], f"printer.{key}", where, f"a length in {units}") * f
            if x < 0 or (key == "min_wall" and x == 0):
                bound = "greater than 0" if key == "min_wall" else "0 or more"
                raise DesignError(f"printer.{key}", f"{where}must be {bound}, got {table[key]!r}")
        else:
            x = defaults[key]
        values[key] = x
    if values["joint_gap"] > MAX_JOINT_GAP_FRACTION * min(bed_mm):
        raise DesignError("printer.joint_gap", f"{where}{table['joint_gap']!r} {units} is more than half "
                                               "the bed's smallest side; give the gap in the file's units")
    density = _num(table["density"], "printer.density", where, "a density in g/cm^3") \
        if "density" in table else defaults["density"]
    if density <= 0:
        raise DesignError("printer.density", f"{where}must be greater than 0 (g/cm^3), got {density:g}")
    source = table.get("source", f"user profile {path.name}" if path is not None else "user profile")
    if not isinstance(source, str):
        raise DesignError("printer.source", f"{where}expected a string, got {source!r}")
    return PrinterSpec(name=name.strip(), bed=bed_mm, tolerance=tolerance, technology=technology,
                       joint_gap=values["joint_gap"], min_wall=values["min_wall"], density=density,
                       spacing=values["spacing"], source=source)


def load_profile(value: str, base_dir: Path | None = None) -> PrinterSpec:
    """A built-in profile by name, or a user profile file (path relative to ``base_dir``)."""
    if not is_profile_path(value):
        if value in PRINTERS:
            return PRINTERS[value]
        close = difflib.get_close_matches(value, list(PRINTERS), n=1, cutoff=0.6)
        hint = f"did you mean '{close[0]}'? " if close else ""
        raise DesignError("printer.profile",
                          f"unknown printer profile {value!r}; {hint}accepted: {', '.join(PRINTERS)}, "
                          "or the path of a .toml profile (`brickwork printers` lists them)")
    path = Path(value).expanduser()
    if not path.is_absolute():
        path = (base_dir or Path.cwd()) / path
    path = path.resolve()
    try:
        text = path.read_bytes().decode("utf-8")
    except FileNotFoundError:
        raise DesignError("printer.profile", f"printer profile file not found: {path}") from None
    except IsADirectoryError:
        raise DesignError("printer.profile", f"{path} is a folder, expected a .toml printer profile") from None
    except UnicodeDecodeError:
        raise DesignError("printer.profile", f"{path}: not UTF-8 text") from None
    except OSError as exc:
        raise DesignError("printer.profile", f"{path}: cannot read ({exc.strerror or exc})") from None
    try:
        table = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise DesignError("printer.profile", f"{path}: not valid TOML: {' '.join(str(exc).split())}") from None
    return profile_from_table(table, path, default_name=path.stem)


def profile_row(p: PrinterSpec) -> dict:
    """One profile as a JSON-able dict (mm, g/cm^3)."""
    return {"name": p.name, "technology": p.technology, "bed_mm": list(p.bed), "tolerance_mm": p.tolerance,
            "joint_gap_mm": p.joint_gap, "min_wall_mm": p.min_wall, "density_g_cm3": p.density,
            "spacing_mm": p.spacing, "source": p.source}
