"""`tensegrity-sim`: the offline tool (primitives, validate, sysid, import-runs, synth-runs, rollout, bench, twin).

Bad user input raises InputError; the command line prints it plainly and exits 2.

The sub-command modules import torch (a few seconds on a loaded machine), so they are imported only
when a sub-command is named: `tensegrity-sim --help` (or no or an unknown command) is answered from
the table below without them. tests/python/sim/test_cli.py checks the table against what the modules
register, so the two cannot drift apart.
"""
from __future__ import annotations

import argparse
import importlib
import sys

from tensegrity_base.cli import run_command

#: sub-command -> (module that registers it, its one-line help as that module gives it)
COMMANDS: dict[str, tuple[str, str]] = {
    "primitives": ("cli_primitives", "simulate every primitive and write a primitive library"),
    "validate": ("cli_primitives", "compare a library with the published one"),
    "sysid": ("cli_sysid", "identify contact (and tendon) parameters from recorded runs"),
    "import-runs": ("cli_sysid", "convert the authors' processed runs to our dataset format"),
    "synth-runs": ("cli_sysid", "write synthetic drop-test runs made with given (hidden) parameters"),
    "rollout": ("cli_rollout", "simulate one primitive from rest and report its SE(2) change"),
    "bench": ("cli_bench", "time the physics step (steps/s by wall clock and CPU time)"),
    "twin": ("cli_twin", "run the navigation daemon on the physics twin (real firmware, torch physics)"),
}
MODULES = ("cli_primitives", "cli_sysid", "cli_rollout", "cli_bench", "cli_twin")


def _parser() -> tuple[argparse.ArgumentParser, argparse._SubParsersAction]:
    parser = argparse.ArgumentParser(prog="tensegrity-sim", description=(
        "Offline tool of the 3-bar tensegrity robot: differentiable simulator, system identification, "
        "primitive-library generation. CPU by default; --device cuda when a GPU is present."))
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")
    sub.required = True
    return parser, sub


def build_parser(modules: tuple[str, ...] = MODULES) -> argparse.ArgumentParser:
    """The parser with the sub-commands of `modules` (default: every one, which imports torch)."""
    parser, sub = _parser()
    for name in modules:
        importlib.import_module(f"tensegrity_sim.{name}").register(sub)
    return parser


def build_light_parser() -> argparse.ArgumentParser:
    """Top-level parser that names the sub-commands without importing them (for --help and errors)."""
    parser, sub = _parser()
    for name, (_, text) in COMMANDS.items():
        sub.add_parser(name, help=text, add_help=False)
    return parser


def main(argv: list[str] | None = None) -> int:
    args = sys.argv[1:] if argv is None else argv
    named = next((a for a in args if not a.startswith("-")), None)
    if named == "twin":  # only its own module: the twin's daemon process stays free of torch
        return run_command(build_parser(("cli_twin",)), args)
    return run_command(build_parser() if named in COMMANDS else build_light_parser(), args)


if __name__ == "__main__":
    sys.exit(main())
