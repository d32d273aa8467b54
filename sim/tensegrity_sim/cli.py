"""`tensegrity-sim`: the offline tool (primitives, validate, sysid, import-runs, rollout).

Bad user input raises InputError; the command line prints it plainly and exits 2.
"""
from __future__ import annotations

import argparse
import sys

from tensegrity_base.cli import run_command


def build_parser() -> argparse.ArgumentParser:
    from tensegrity_sim import cli_primitives, cli_rollout, cli_sysid

    parser = argparse.ArgumentParser(prog="tensegrity-sim", description=(
        "Offline tool of the 3-bar tensegrity robot: differentiable simulator, system identification, "
        "primitive-library generation. CPU by default; --device cuda when a GPU is present."))
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")
    sub.required = True
    cli_primitives.register(sub)
    cli_sysid.register(sub)
    cli_rollout.register(sub)
    return parser


def main(argv: list[str] | None = None) -> int:
    return run_command(build_parser(), argv)


if __name__ == "__main__":
    sys.exit(main())
