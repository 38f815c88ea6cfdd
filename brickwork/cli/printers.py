"""``brickwork printers``: the built-in printer profiles."""

from __future__ import annotations

import argparse
import json

HELP = "list the built-in printer profiles (bed, technology, tolerance, walls, material)"


def add_parser(sub) -> argparse.ArgumentParser:
    p = sub.add_parser("printers", help=HELP, description=HELP.capitalize() + ".")
    p.add_argument("--json", action="store_true", help="print the profiles as JSON (mm, g/cm^3)")
    p.add_argument("--sources", action="store_true", help="also print where each number comes from")
    p.set_defaults(run=run)
    return p


def table_lines(rows: list[dict], sources: bool = False) -> list[str]:
    """The plain-text table of :func:`brickwork.design.printers.profile_row` dicts."""
    head = ("profile", "technology", "bed x y z (mm)", "tolerance", "joint gap", "min wall", "density",
            "spacing")
    body = []
    for r in rows:
        body.append((r["name"], r["technology"], " x ".join(f"{b:g}" for b in r["bed_mm"]),
                     f"{r['tolerance_mm']:.4g} mm", f"{r['joint_gap_mm']:g} mm", f"{r['min_wall_mm']:g} mm",
                     f"{r['density_g_cm3']:g} g/cm3", f"{r['spacing_mm']:g} mm"))
    widths = [max(len(str(x[i])) for x in [head] + body) for i in range(len(head))]
    fmt = "  ".join(f"{{:<{w}}}" for w in widths)
    lines = [fmt.format(*head).rstrip(), fmt.format(*("-" * w for w in widths))]
    for r, cells in zip(rows, body):
        lines.append(fmt.format(*cells).rstrip())
        if sources:
            lines.append(f"    source: {r['source']}")
    return lines


def run(args) -> int:
    from brickwork.design.printers import PRINTERS, profile_row

    rows = [profile_row(p) for p in PRINTERS.values()]
    if args.json:
        print(json.dumps(rows, indent=1, sort_keys=True))
    else:
        for line in table_lines(rows, args.sources):
            print(line)
        print('a design picks one with [printer] profile = "NAME", or a TOML file of its own with the same '
              'keys: profile = "./myprinter.toml"')
    return 0
