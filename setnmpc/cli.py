"""The ``setnmpc`` command line."""

from __future__ import annotations

import argparse
import sys
from collections.abc import Sequence


def _cmd_demo(args: argparse.Namespace) -> int:
    from .demo import run_demo

    run_demo(args.out)
    return 0


def build_parser() -> argparse.ArgumentParser:
    """The argument parser of ``setnmpc``."""
    parser = argparse.ArgumentParser(
        prog="setnmpc", description="NMPC with sets of densities")
    sub = parser.add_subparsers(dest="command", required=True)
    demo = sub.add_parser("demo", help="predict a set of densities and save a figure")
    demo.add_argument("--out", default="out/demo.png", help="figure path")
    demo.set_defaults(func=_cmd_demo)
    run = sub.add_parser("run", help="the main job (currently the prediction demo)")
    run.add_argument("--out", default="out/demo.png", help="figure path")
    run.set_defaults(func=_cmd_demo)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of the ``setnmpc`` console script."""
    args = build_parser().parse_args(argv)
    return int(args.func(args))


if __name__ == "__main__":
    sys.exit(main())
