"""``brickwork check OUT``: re-read a built folder and verify it.

Writes the report to ``OUT/check.json`` (``--json`` prints the same document, plus
the time taken) and exits 0 when every check holds, 1 when one fails.
"""

from __future__ import annotations

import argparse
import importlib
import json
import sys
from pathlib import Path

from brickwork.cli.args import positive_int

HELP = "check a built output folder (files, fit, totals)"


def add_parser(sub) -> argparse.ArgumentParser:
    p = sub.add_parser("check", help=HELP, description=HELP.capitalize() + ".")
    p.add_argument("out", metavar="OUT", help="output folder written by 'brickwork build'")
    p.add_argument("--json", action="store_true", help="print the report as JSON")
    p.add_argument("--no-progress", action="store_true", help="no progress bar")
    p.add_argument("--workers", type=positive_int, metavar="N",
                   help="worker processes (default: one per CPU); the report is the same for any number")
    p.set_defaults(run=run)
    return p


def run_check(out_dir: Path, progress: bool = False, workers: int | None = None):
    """Call ``brickwork.verify.check.run_check`` (imported here, lazily) on ``workers`` processes
    (None: one per CPU)."""
    module = importlib.import_module("brickwork.verify.check")
    if workers is None:
        from brickwork.verify.tasks import default_workers

        workers = default_workers()
    return module.run_check(out_dir, progress=progress, workers=workers)


def _plain(value):
    """JSON-able copy (numpy scalars/arrays, tuples, Paths)."""
    if isinstance(value, dict):
        return {str(k): _plain(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_plain(v) for v in value]
    if isinstance(value, (str, int, float, bool)) or value is None:
        return value
    if hasattr(value, "tolist"):
        return _plain(value.tolist())
    if hasattr(value, "item"):
        return value.item()
    return str(value)


def _fmt(value) -> str:
    if isinstance(value, float):
        return f"{value:.6g}"
    return str(value)


# figures printed as one line each (the per-joint table is in check.json and --json)
SUMMARY = (
    ("units checked", "assembly", "units_checked"),
    ("units insertable", "assembly", "units_insertable"),
    ("worst penetration depth (mm)", "assembly", "worst_intersection_depth"),
    ("worst penetration", "assembly", "worst_intersection"),
    ("joints measured", "fit", "joints_measured"),
    ("min side clearance (mm)", "fit", "min_side_clearance"),
    ("max side clearance (mm)", "fit", "max_side_clearance"),
    ("expected clearance (mm)", "fit", "expected_clearance"),
    ("min joint clearance (mm)", "tabs", "min_clearance"),
    ("max joint clearance (mm)", "tabs", "max_clearance"),
    ("units resting when placed", "stability", "resting"),
    ("units on the ground", "stability", "on_ground"),
    ("units hanging", "stability", "hanging"),
    ("worst surface deviation (mm)", "surface", "worst_deviation"),
)


def summary_lines(figures: dict) -> list[str]:
    """The headline figures, one ``name: value`` line each (those present)."""
    lines = []
    for label, family, key in SUMMARY:
        fam = figures.get(family)
        if isinstance(fam, dict) and key in fam:
            lines.append(f"{label}: {_fmt(_plain(fam[key]))}")
    return lines


def _write(out: Path, report) -> None:
    """Write OUT/check.json; a folder that cannot take it gets a warning, not an error."""
    module = importlib.import_module("brickwork.verify.check")
    writer = getattr(module, "write_report", None)
    if writer is None:
        return
    from brickwork.errors import OutputError

    try:
        writer(out, report)
    except OutputError as exc:
        print(f"brickwork: warning: {exc}", file=sys.stderr)


def run(args) -> int:
    progress = not getattr(args, "no_progress", False) and sys.stderr.isatty()
    out = Path(args.out)
    report = run_check(out, progress=progress, workers=getattr(args, "workers", None))
    figures = dict(report.figures or {})
    failures = list(report.failures or [])
    warnings = list(getattr(report, "warnings", None) or [])
    _write(out, report)
    if args.json:
        seconds = figures.pop("seconds", None)
        doc = {"ok": bool(report.ok), "figures": _plain(figures), "failures": _plain(failures),
               "warnings": _plain(warnings)}
        if seconds is not None:
            doc["seconds"] = seconds
        print(json.dumps(doc, indent=1, sort_keys=True))
    else:
        for name, value in figures.items():
            if isinstance(value, dict):
                value = {k: v for k, v in value.items() if k != "joints"}
            print(f"{name}: {_fmt(_plain(value))}")
        for line in summary_lines(figures):
            print(line)
        for failure in failures:
            print(f"FAIL: {failure}")
        for warning in warnings:
            print(f"WARN: {warning}")
        print("check passed" if report.ok else f"check FAILED ({len(failures)} problem(s))")
    return 0 if report.ok else 1
