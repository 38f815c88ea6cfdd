"""``brickwork guide OUT``: (re)write the designer's files of a built folder.

Writes ``OUT/model.3dm``, ``OUT/preview.glb`` and ``OUT/assembly.html`` from
``OUT/manifest.json`` and ``OUT/units/*.stl`` alone, e.g. for a folder built
before these files existed, or after its manifest gained plates. Each file is
written under a temporary name and moved into place (``os.replace``): a reader
sees the old file or the new one, never half of one. A folder's files come out
byte-identical to the ones its build wrote.
"""

from __future__ import annotations

import argparse
import importlib
from pathlib import Path

from brickwork.errors import OutputError

HELP = "rewrite the Rhino model, GLB preview and assembly guide of a built folder"
FILES = ("rhino", "glb", "guide")  # names in brickwork.deliverables.WRITERS


def add_parser(sub) -> argparse.ArgumentParser:
    p = sub.add_parser("guide", help=HELP, description=HELP.capitalize() + ".")
    p.add_argument("out", metavar="OUT", help="output folder written by 'brickwork build'")
    p.add_argument("--only", metavar="NAMES", type=_selected, default=list(FILES),
                   help="comma-separated subset of " + ", ".join(FILES) + " (default: all three)")
    p.set_defaults(run=run)
    return p


def _selected(text: str) -> list[str]:
    names = [n.strip() for n in text.split(",") if n.strip()]
    if not names or any(n not in FILES for n in names):
        raise argparse.ArgumentTypeError(f"expected names among {', '.join(FILES)}, got {text!r}")
    return [n for n in FILES if n in names]


def run(args) -> int:
    from brickwork.deliverables import WRITERS

    names = args.only
    out = Path(args.out)
    if not (out / "manifest.json").is_file():
        raise OutputError(f"{out} is not a brickwork output folder (no manifest.json)")
    targets = dict(WRITERS)
    for name in names:
        module, fn = targets[name].split(":")
        path = getattr(importlib.import_module(module), fn)(out, None, None)
        print(f"wrote {path} ({path.stat().st_size} bytes)")
    return 0
