"""Build hook: put a copy of the single message table (../messages.json) into built wheels.

A checkout reads protocol/messages.json directly (tensegrity_protocol.table); only a wheel built
from this folder needs its own copy, made here at build time so the source tree never holds a
second one. tests/python/foundation/test_packaging.py builds a wheel and checks the copy is identical.
"""
import shutil
from pathlib import Path

from setuptools import setup
from setuptools.command.build_py import build_py

TABLE = Path(__file__).resolve().parent.parent / "messages.json"


class BuildPyWithTable(build_py):
    """build_py that also copies protocol/messages.json into the package of the build."""

    def run(self) -> None:
        super().run()
        if not self.editable_mode and TABLE.is_file():
            target = Path(self.build_lib) / "tensegrity_protocol" / "messages.json"
            target.parent.mkdir(parents=True, exist_ok=True)
            shutil.copyfile(TABLE, target)


setup(cmdclass={"build_py": BuildPyWithTable})
