"""``brickwork build [DESIGN]``: design file -> folder of printable units."""

from __future__ import annotations

import argparse
import importlib
import sys
from pathlib import Path

from brickwork.cli.args import positive_int
from brickwork.lengths import FACTORS

TYPOLOGY_ORDER = ("TLE", "TIB", "TRE", "MLE", "IB", "MRE", "BLE", "BIB", "BRE")

HELP = "build the units of a design (default: the built-in shell)"


def _number(text: str) -> float:
    try:
        return float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a number, got {text!r}") from None


def _seconds(text: str) -> float:
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a number of seconds, got {text!r}") from None
    if not value >= 0 or value == float("inf"):
        raise argparse.ArgumentTypeError(f"must be 0 (no limit) or a positive number of seconds, got {text}")
    return value


def _int(text: str) -> int:
    try:
        return int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a whole number, got {text!r}") from None


def add_parser(sub) -> argparse.ArgumentParser:
    p = sub.add_parser("build", help=HELP, description=HELP.capitalize() + ".")
    p.add_argument("design", nargs="?", metavar="DESIGN",
                   help="design file (.toml); omit for the built-in semi-enclosed shell")
    p.add_argument("-o", "--output", metavar="OUT",
                   help="output folder (default: out/<design name> in the current folder)")
    p.add_argument("--rows", type=_int, metavar="N", help="override grid.rows")
    p.add_argument("--columns", type=_int, metavar="N", help="override grid.columns")
    p.add_argument("--thickness", type=_number, metavar="X",
                   help="override unit.thickness (in the design file's units)")
    p.add_argument("--tolerance", type=_number, metavar="X",
                   help="override connectors.tolerance, clearance per side (design file's units)")
    p.add_argument("--output-units", metavar="U", help="length unit of written files: " + ", ".join(FACTORS))
    p.add_argument("--fit-bed", action="store_true",
                   help="choose rows and columns: the fewest units that all fit the printer's bed "
                        "(grid.fit = \"bed\"; --rows and --columns are then ignored)")
    p.add_argument("--workers", type=positive_int, metavar="N",
                   help="worker processes (default: one per CPU)")
    p.add_argument("--max-units", type=positive_int, metavar="N",
                   help="raise the limit on rows x columns")
    p.add_argument("--no-progress", action="store_true", help="no progress bar")
    p.add_argument("--max-seconds", type=_seconds, metavar="S",
                   help="longest build allowed (default 3600; 0: no limit); longer jobs are refused or stopped")
    p.add_argument("--no-verify", action="store_true",
                   help="do not run 'brickwork check' on the units before putting them in place")
    p.add_argument("--scheduler", metavar="ADDRESS",
                   help="build the units on a Dask cluster: tcp://HOST:PORT of its scheduler, or 'local' "
                        "for a LocalCluster of --workers processes (needs: pip install brickwork[dask])")
    p.set_defaults(run=run)
    return p


def overrides_from(args) -> dict:
    keys = ("rows", "columns", "thickness", "tolerance", "output_units", "max_units")
    out = {k: getattr(args, k) for k in keys if getattr(args, k) is not None}
    if getattr(args, "fit_bed", False):
        out["fit"] = "bed"
    return out


def default_out_dir(design) -> Path:
    from brickwork.design import slugify

    return Path("out") / slugify(design.name)


def pipeline_build(design, out_dir: Path, workers, progress: bool, verify: bool = False,
                   max_seconds: float | None = None, scheduler: str | None = None):
    """Call ``brickwork.pipeline.build`` (imported here, lazily; tests patch this or the module)."""
    pipeline = importlib.import_module("brickwork.pipeline")
    extra = {"verify": True} if verify else {}
    if max_seconds is not None:
        extra["max_seconds"] = max_seconds
    if scheduler is not None:
        extra["scheduler"] = scheduler
    return pipeline.build(design, out_dir, workers=workers, progress=progress, **extra)


def check_line(out_dir: Path) -> str | None:
    """One line from ``OUT/check.json`` after a verified build, None without one."""
    import json

    try:
        doc = json.loads((Path(out_dir) / "check.json").read_text(encoding="utf-8"))
        f = doc["figures"]
        a, fit = f["assembly"], f["fit"]
        return (f"check: passed ({a['units_insertable']}/{a['units_checked']} units insertable, "
                f"{fit['joints_measured']} joints, side clearances {fit['min_side_clearance']:.4g}.."
                f"{fit['max_side_clearance']:.4g} mm; check.json)")
    except (OSError, ValueError, KeyError, TypeError):
        return None


def _fmt_volume(value: float) -> str:
    return f"{value:,.4g}" if abs(value) < 1000 else f"{value:,.0f}"


def summary(design, report) -> list[str]:
    """The lines printed after a build."""
    counts = dict(getattr(report, "typology_counts", {}) or {})
    order = [t for t in TYPOLOGY_ORDER if t in counts] + sorted(t for t in counts if t not in TYPOLOGY_ORDER)
    volume_mm3 = float(report.volume)
    rows, columns = getattr(report, "grid", None) or (design.grid.rows, design.grid.columns)
    lines = [f"built {report.units} units of '{design.name}' ({rows} rows x {columns} columns)"]
    if order:
        lines.append("  typologies: " + "  ".join(f"{t} {counts[t]}" for t in order))
    if design.units == "mm":
        lines.append(f"  volume: {_fmt_volume(volume_mm3)} mm^3")
    else:
        v = volume_mm3 / FACTORS[design.units] ** 3
        lines.append(f"  volume: {_fmt_volume(v)} {design.units}^3 ({_fmt_volume(volume_mm3)} mm^3)")
    lines.append(f"  time: {float(report.seconds):.1f} s")
    lines.append(f"  output: {report.out_dir}")
    for note in getattr(report, "notes", None) or ():
        lines.append(f"  note: {note}")
    return lines


def run(args) -> int:
    from brickwork.design import load_design

    design = load_design(args.design, overrides_from(args))     # DesignError before anything is written
    out_dir = Path(args.output) if args.output else default_out_dir(design)
    progress = (not args.no_progress) and sys.stderr.isatty()
    verify = not getattr(args, "no_verify", False)
    report = pipeline_build(design, out_dir, workers=args.workers, progress=progress, verify=verify,
                            max_seconds=getattr(args, "max_seconds", None),
                            scheduler=getattr(args, "scheduler", None))
    for line in summary(design, report):
        print(line)
    if verify:
        line = check_line(out_dir)
        if line:
            print(f"  {line}")
    return 0
