"""`tensegrity-base`: the base station's command line.

Each subcommand lives in its own module under `tensegrity_base.commands` and exposes
`register(subparsers)`, which adds its parser and sets `func` (a callable taking the parsed
arguments and returning an exit status). New commands need no change here.
"""
from __future__ import annotations

import argparse
import importlib
import pkgutil
import sys

from tensegrity_base import commands
from tensegrity_base.errors import InputError


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="tensegrity-base",
        description="Base station of the 3-bar tensegrity robot: pose estimation, planning, dispatch.",
    )
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")
    sub.required = True
    for info in sorted(pkgutil.iter_modules(commands.__path__), key=lambda m: m.name):
        module = importlib.import_module(f"{commands.__name__}.{info.name}")
        module.register(sub)
    return parser


def run_command(parser: argparse.ArgumentParser, argv: list[str] | None = None) -> int:
    """Parse argv, run the chosen subcommand's `func`, and turn an InputError into a plain message
    (prefixed with the program and command names) and exit status 2. Shared with `tensegrity-sim`."""
    args = parser.parse_args(argv)
    try:
        return int(args.func(args) or 0)
    except InputError as exc:
        print(f"{parser.prog} {args.command}: {exc}", file=sys.stderr)
        return 2


def main(argv: list[str] | None = None) -> int:
    return run_command(build_parser(), argv)


if __name__ == "__main__":
    sys.exit(main())
