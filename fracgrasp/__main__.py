"""Command line: ``python -m fracgrasp reproduce`` (and further subcommands)."""

from __future__ import annotations

import argparse
import sys


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="fracgrasp", description=__doc__)
    sub = parser.add_subparsers(dest="command", required=True)
    sub.add_parser("reproduce", help="run every numbered notebook with papermill; figures into figures/")
    args = parser.parse_args(argv)
    if args.command == "reproduce":
        from .batch import reproduce

        reproduce()
        return 0
    parser.error(f"unknown command {args.command!r}")
    return 2


if __name__ == "__main__":
    sys.exit(main())
