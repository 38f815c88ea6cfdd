"""``brickwork coupon --printer NAME [--tolerances 0.1,0.15,0.2,0.3] [-o OUT]``: a fit-test coupon.

One mating pair (a tab unit and a notch unit) per tolerance, each piece
engraved with its tolerance, all on one plate ``OUT/coupon.3mf``; print it to
find the clearance a printer and material need (see :mod:`brickwork.job.coupon`).
"""

from __future__ import annotations

import argparse

from brickwork.lengths import FACTORS

HELP = "write a fit-test coupon: a tab and notch pair per tolerance, engraved with it, on one plate"


def add_parser(sub) -> argparse.ArgumentParser:
    p = sub.add_parser("coupon", help=HELP, description=HELP.capitalize() + ".")
    p.add_argument("--printer", required=True, metavar="NAME",
                   help="printer profile name (see 'brickwork printers') or a .toml profile file")
    p.add_argument("--tolerances", default="0.1,0.15,0.2,0.3", metavar="LIST",
                   help="comma-separated clearances per side (default 0.1,0.15,0.2,0.3, in --units)")
    p.add_argument("--units", default="mm", metavar="U",
                   help="length unit of --tolerances: " + ", ".join(FACTORS) + " (default mm)")
    p.add_argument("-o", "--output", metavar="OUT", help="output folder (default: out/coupon-<printer>)")
    p.set_defaults(run=run)
    return p


def run(args) -> int:
    from pathlib import Path

    from brickwork.job.coupon import COUPON_FILE, parse_tolerances, write_coupon

    tolerances = parse_tolerances(args.tolerances, args.units)
    out = Path(args.output) if args.output else Path("out") / f"coupon-{Path(args.printer).stem}"
    doc = write_coupon(out, args.printer, tolerances, args.units)
    for t in doc["tolerances"]:
        print(f"{t['label']} {args.units}: {', '.join(t['files'])}")
    print(f"wrote {out / COUPON_FILE} ({len(doc['tolerances']) * 2} pieces on one plate of {doc['printer']})")
    return 0
