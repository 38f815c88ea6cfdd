"""``OUT/assembly.html``: the assembly guide, from the output folder alone.

One HTML page with inline SVG, no script, no network: a summary (parts count,
size, printer, total volume and a mass estimate from the profile's material
density), the legend of the nine typologies with their counts, numbered
assembly instructions, the unrolled elevation of the grid on one or more
landscape sheets (every unit in its typology colour with its id, placement step,
plate when the manifest records one, and an arrow for its insertion direction),
an overview of the sheets for large grids, and per-row lists of the ids in
placement order. See :mod:`brickwork.guide.layout` for how the surface is
unrolled and :mod:`brickwork.guide.sheets` for the pagination.
"""

from __future__ import annotations

from pathlib import Path

from brickwork.errors import DesignError, OutputError
from brickwork.export import folder
from brickwork.lengths import factor

FILE_NAME = "assembly.html"

# g/cm^3, used only when the printer profile has no density (manifests from
# before profiles had one); typical values of the usual material per technology
DEFAULT_DENSITY = {
    "powder": 1.3,     # gypsum-based powder print, infiltrated (ZPrinter class parts)
    "fdm": 1.24,       # PLA, the common filament (datasheet value)
    "resin": 1.15,     # standard photopolymer resin, cured
    "concrete": 2.3,   # normal-weight printed mortar/concrete, about 2300 kg/m^3
}
FALLBACK_DENSITY = 1.24


def density_of(printer) -> tuple[float, str]:
    """(g/cm^3, where the number comes from) for a printer profile."""
    d = getattr(printer, "density", None)
    if d is not None and d > 0:
        return float(d), f"printer profile {printer.name}"
    tech = getattr(printer, "technology", "")
    if tech in DEFAULT_DENSITY:
        return DEFAULT_DENSITY[tech], (f"brickwork's default for {tech} printing: the profile {printer.name} "
                                       "gives no density")
    return FALLBACK_DENSITY, f"brickwork's default (PLA): the profile {printer.name} gives no density"


def _length(x_mm: float, unit: str) -> str:
    return f"{x_mm / factor(unit):.4g} {unit}"


def _mass(grams: float) -> str:
    return f"{grams / 1000:.3g} kg" if grams >= 1000 else f"{grams:.3g} g"


def write_guide(out, model=None, design=None) -> Path:
    """Write ``OUT/assembly.html`` from ``OUT/manifest.json`` (and the model, rebuilt when not given)."""
    import numpy as np

    from brickwork.guide.layout import insertion_in_plane, schematic, unrolled
    from brickwork.guide.page import Guide, write_page
    from brickwork.guide.sheets import overview, plan

    out = Path(out)
    manifest = folder.load(out)
    design = folder.design_of(manifest, design)
    units = folder.unit_entries(manifest)
    grid = manifest["grid"]
    rows, columns, closed = int(grid["rows"]), int(grid["columns"]), bool(grid.get("closed_u", False))
    at = {(e["row"], e["column"]): e for e in units}
    if len(at) != rows * columns or len(units) != rows * columns:
        raise OutputError(f"manifest.json lists {len(units)} units for a {rows} x {columns} grid")
    notes = []
    try:
        model = folder.model_of(manifest, model)
        elevation = unrolled(model)
        arrows = insertion_in_plane(model, units)
    except DesignError as exc:   # the recorded design cannot be rebuilt (e.g. its Rhino file moved)
        elevation = schematic(rows, columns)
        arrows = None
        notes.append(f"The design surface could not be rebuilt ({exc}); the elevation is drawn as a schematic "
                     "grid of equal cells and without insertion arrows: see each unit's insertion_direction "
                     "in manifest.json.")

    unit = design.units
    lu = manifest["length_unit"]
    k3 = (factor(lu) / 10.0) ** 3                          # manifest volume unit -> cm^3
    volume_cm3 = float(manifest["totals"]["volume"]) * k3
    density, source = density_of(design.printer)
    plates = sorted({str(folder.plate_of(e)) for e in units if folder.plate_of(e) is not None})
    unlabelled = [e["id"] for e in units if not e.get("labelled", True)]
    facts = [
        ("Design", design.name),
        ("Parts", f"{len(units)} ({rows} rows x {columns} columns{', a closed ring' if closed else ''})"),
    ]
    if elevation.exact:
        width = float(np.max(elevation.x[:, -1] - elevation.x[:, 0]))
        height = float(np.max(elevation.y[-1] - elevation.y[0]))
        facts.append(("Size, unrolled", f"{_length(width, unit)} x {_length(height, unit)}"))
    facts += [
        ("Printer", f"{design.printer.name} ({design.printer.technology})"),
        ("Connector clearance", f"{_length(design.connectors.tolerance, unit)} per side"),
    ]
    if plates:
        facts.append(("Plates", f"{len(plates)}"))
    facts += [
        ("Total volume", f"{volume_cm3:.4g} cm\u00b3"),
        ("Material density", f"{density:g} g/cm\u00b3 ({source})"),
        ("Estimated mass", _mass(volume_cm3 * density)),
        ("Units of the files", f"design in {unit}, unit files in {lu}"),
    ]
    if unlabelled:
        notes.append(f"{len(unlabelled)} part(s) carry no engraved id (too small for a label): "
                     + ", ".join(unlabelled[:50]) + (" ..." if len(unlabelled) > 50 else ""))
    sheets = plan(elevation)
    guide = Guide(
        title=design.name, version=str(manifest.get("brickwork_version", "")),
        rows=rows, columns=columns, closed_u=closed,
        ring_closure=(manifest.get("assembly") or {}).get("ring_closure"), units=units, at=at,
        elevation=elevation, arrows=arrows, sheets=sheets,
        overview=overview(elevation) if len(sheets) > 1 else None, facts=facts, notes=notes,
        view_side="front" if design.unit.flip else "back",
        labelled=design.unit.label != "none" and not unlabelled, plates=bool(plates),
    )
    final = out / FILE_NAME
    with folder.replacing(final) as tmp:
        with open(tmp, "w", encoding="utf-8", newline="\n") as fh:
            write_page(fh, guide)
    return final


__all__ = ["write_guide", "density_of", "DEFAULT_DENSITY", "FILE_NAME"]
