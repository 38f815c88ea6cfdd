"""``brickwork check OUT``: re-read a built folder and verify it."""

from __future__ import annotations

import argparse
import importlib
import json
import sys
from pathlib import Path

HELP = "check a built output folder (files, fit, totals)"


def add_parser(sub) -> argparse.ArgumentParser:
    p = sub.add_parser("check", help=HELP, description=HELP.capitalize() + ".")
    p.add_argument("out", metavar="OUT", help="output folder written by 'brickwork build'")
    p.add_argument("--json", action="store_true", help="print the report as JSON")
    p.add_argument("--no-progress", action="store_true", help="no progress bar")
    p.set_defaults(run=run)
    return p


def run_check(out_dir: Path, progress: bool = False):
    """Call ``brickwork.verify.check.run_check`` (imported here, lazily)."""
    module = importlib.import_module("brickwork.verify.check")
    return module.run_check(out_dir, progress=progress)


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


def run(args) -> int:
    progress = not getattr(args, "no_progress", False) and sys.stderr.isatty()
    report = run_check(Path(args.out), progress=progress)
    figures = dict(report.figures or {})
    failures = list(report.failures or [])
    if args.json:
        print(json.dumps({"ok": bool(report.ok), "figures": _plain(figures), "failures": _plain(failures)},
                         indent=1, sort_keys=True))
    else:
        for name, value in figures.items():
            print(f"{name}: {_fmt(_plain(value))}")
        for failure in failures:
            print(f"FAIL: {failure}")
        print("check passed" if report.ok else f"check FAILED ({len(failures)} problem(s))")
    return 0 if report.ok else 1
