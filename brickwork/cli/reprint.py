"""``brickwork reprint OUT ID [ID ...]``: rebuild chosen units of a built folder.

Only those units are rebuilt, from the design recorded in ``OUT/manifest.json``,
byte-identical to the build's STL files; they get a plate of their own in
``OUT/reprint/`` (see :mod:`brickwork.job.reprint`).
"""

from __future__ import annotations

import argparse

HELP = "rebuild chosen units of a built folder (STL files and a plate of their own)"


def add_parser(sub) -> argparse.ArgumentParser:
    p = sub.add_parser("reprint", help=HELP, description=HELP.capitalize() + ".")
    p.add_argument("out", metavar="OUT", help="output folder written by 'brickwork build'")
    p.add_argument("ids", metavar="ID", nargs="+", help="unit ids to rebuild, e.g. A1 C12")
    p.set_defaults(run=run)
    return p


def run(args) -> int:
    from brickwork.job.reprint import reprint

    result = reprint(args.out, args.ids)
    for path in result["files"]:
        print(f"wrote {path} ({path.stat().st_size} bytes)")
    for path in result["plates"]:
        print(f"wrote {path} ({path.stat().st_size} bytes)")
    return 0
