"""Subcommands of `tensegrity-base`, one module each (see tensegrity_base.cli)."""
