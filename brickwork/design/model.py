"""Validated, immutable design values (all lengths in millimetres).

``brickwork.design.load_design`` turns a TOML file (or the built-in default)
into a :class:`Design`; every later stage reads only these values.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

# Documented defaults (README "Design file reference" repeats them).
DEFAULT_CHORD_TOLERANCE_MM = 0.1      # max deviation of facets from the true surface
DEFAULT_TAB_PROTRUSION = 0.375        # tab length into the neighbour, fraction of thickness
DEFAULT_TAB_SPAN = 0.5                # tab covers the middle half of the edge (thesis fig. 3.9)
DEFAULT_TAB_DEPTH = 0.5               # ... and the middle half of the thickness
DEFAULT_VOID_RATIO = 0.25             # pocket inset from each edge: ratio x edge length (thesis L/4)
DEFAULT_VOID_DEPTH = 0.5              # pocket depth, fraction of thickness
DEFAULT_LABEL_DEPTH_MM = 0.8
DEFAULT_LABEL_MIN_HEIGHT_MM = 3.0
DEFAULT_LABEL_TEXT = "{id}"           # engraved text: str.format with {id}, {row}, {column}
DEFAULT_MIN_WALL_MM = 1.5             # min wall = max(this, 3 x tolerance)
MAX_UNITS = 250_000                   # rows x columns beyond this needs --max-units


@dataclass(frozen=True)
class FormSpec:
    """The design surface, as the design file gave it (lengths already in mm).

    ``kind`` is one of "rectangle", "quad", "two-curves", "surface". ``params``
    holds the kind's keys with point lists as tuples of float tuples, e.g.
    ``{"bottom": ((0,0,0), ...), "top": (...), "degree": 3}``; for "surface"
    with a file, ``params["file"]`` is an absolute Path. ``swap_uv``,
    ``reverse_u`` and ``reverse_v`` reorient the parameters.
    """

    kind: str
    params: dict[str, Any]
    swap_uv: bool = False
    reverse_u: bool = False
    reverse_v: bool = False


@dataclass(frozen=True)
class GridSpec:
    rows: int
    columns: int
    spacing: str = "arc-length"        # or "parameter"
    fit: str = "none"                  # "bed": rows and columns chosen to fit the printer's bed


@dataclass(frozen=True)
class UnitSpec:
    thickness: float                   # mm
    flip: bool = False
    void: bool = True
    void_ratio: float = DEFAULT_VOID_RATIO
    void_depth: float = DEFAULT_VOID_DEPTH
    label: str = "back"                # "back" | "none"
    label_depth: float = DEFAULT_LABEL_DEPTH_MM
    label_min_height: float = DEFAULT_LABEL_MIN_HEIGHT_MM
    allow_unlabelled: bool = False     # True: warn and skip labels that cannot fit
    min_wall: float = DEFAULT_MIN_WALL_MM
    chord_tolerance: float = DEFAULT_CHORD_TOLERANCE_MM
    label_text: str = DEFAULT_LABEL_TEXT   # template of the engraved text ({id}, {row}, {column})


@dataclass(frozen=True)
class ConnectorSpec:
    tolerance: float                   # mm, clearance per side
    protrusion: float = DEFAULT_TAB_PROTRUSION
    span: float = DEFAULT_TAB_SPAN
    depth: float = DEFAULT_TAB_DEPTH


@dataclass(frozen=True)
class PrinterSpec:
    """A printer profile (``brickwork/design/printers.py``, or a user's TOML file).

    ``bed`` is the build volume (x, y, z) in mm, z up. ``technology`` decides the
    print orientation and the plate packing: "powder" and "resin" rotate units
    freely, "fdm" and "concrete" (extrusion) rest each unit on a flat face.
    ``joint_gap`` (mm) is the gap between the interface faces of neighbouring
    units (a mortar joint); ``min_wall`` (mm) the default of ``[unit] min_wall``;
    ``density`` (g/cm^3) the printed material's, for a mass estimate;
    ``spacing`` (mm) the clearance between parts on a plate; ``source`` says
    where the numbers come from.
    """

    name: str
    bed: tuple[float, float, float]    # mm
    tolerance: float                   # mm, default connector tolerance
    technology: str = "powder"
    joint_gap: float = 0.0             # mm
    min_wall: float = DEFAULT_MIN_WALL_MM
    density: float = 1.0               # g/cm^3
    spacing: float = 5.0               # mm between parts on a plate
    source: str = ""


@dataclass(frozen=True)
class Design:
    name: str
    units: str                         # length unit of the design file ("mm", "cm", "m", "in")
    output_units: str                  # length unit of written files (default "mm")
    form: FormSpec
    grid: GridSpec
    unit: UnitSpec
    connectors: ConnectorSpec
    printer: PrinterSpec
    source: Path | None = None         # the design file, None for the built-in default
    notes: tuple[str, ...] = field(default=())  # things to tell the user (e.g. a .3dm unit system won)

    @property
    def min_wall(self) -> float:
        """Effective minimum wall: max(unit.min_wall, 3 x tolerance)."""
        return max(self.unit.min_wall, 3.0 * self.connectors.tolerance)
