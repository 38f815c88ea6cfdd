"""``brickwork`` entry point: argument parsing, dispatch and exit codes.

Exit codes: 0 success; 1 a check failed; 2 bad design, unreadable/unwritable
output folder or usage error; 3 a unit could not be built (GeometryError).
Heavy modules (pipeline, verify) are imported inside the subcommands so that
``brickwork --help`` stays quick.
"""

from __future__ import annotations

import argparse
import sys

from brickwork import __version__
from brickwork.cli import build, check, coupon, guide, printers, reprint
from brickwork.errors import BrickworkError, DesignError, GeometryError, OutputError

PROG = "brickwork"
SUBCOMMANDS = (build, check, printers, guide, reprint, coupon)


def make_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog=PROG,
        description="Turn a wall or shell design into unique, interlocking, labelled 3D-printable units.",
    )
    parser.add_argument("--version", action="version", version=f"{PROG} {__version__}")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")
    sub.required = True
    for module in SUBCOMMANDS:
        module.add_parser(sub)
    return parser


def error(message: str) -> None:
    """One line on stderr: ``brickwork: error: <message>``."""
    message = " ".join(str(message).split())
    print(f"{PROG}: error: {message}", file=sys.stderr)


def main(argv: list[str] | None = None) -> int:
    parser = make_parser()
    try:
        args = parser.parse_args(argv)
    except SystemExit as exc:           # --help, --version (0) or usage errors (2)
        return int(exc.code) if isinstance(exc.code, int) else (0 if exc.code is None else 2)
    from brickwork.cpus import single_cpu

    try:
        with single_cpu():    # the command forks workers: no thread pools here (brickwork.cpus)
            return int(args.run(args))
    except (DesignError, OutputError) as exc:
        error(str(exc))
        return 2
    except GeometryError as exc:
        error(str(exc))
        return 3
    except BrickworkError as exc:
        error(str(exc))
        return exc.exit_code
    except KeyboardInterrupt:
        print(f"{PROG}: interrupted", file=sys.stderr)
        return 130


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
