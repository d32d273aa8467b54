"""`tensegrity-sim --help` answers without importing torch, and its command table matches the modules."""
import subprocess
import sys

from tensegrity_sim.cli import COMMANDS, build_light_parser, build_parser


def _choices(parser):
    sub = next(a for a in parser._actions if a.dest == "command")
    return {action.dest: action.help for action in sub._choices_actions}


def test_light_command_table_matches_what_the_modules_register():
    assert _choices(build_light_parser()) == _choices(build_parser())
    assert set(COMMANDS) == set(_choices(build_parser()))


def test_top_level_help_and_errors_do_not_import_torch():
    code = ("import sys\nfrom tensegrity_sim.cli import main\n"
            "for argv in (['--help'], [], ['no-such-command']):\n"
            "    try:\n        main(argv)\n    except SystemExit as e:\n        print('exit', e.code)\n"
            "print('torch loaded' if 'torch' in sys.modules else 'torch not loaded')\n")
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120)
    assert r.returncode == 0, r.stderr
    assert "torch not loaded" in r.stdout
    codes = [line.split()[1] for line in r.stdout.splitlines() if line.startswith("exit ")]
    assert codes == ["0", "2", "2"]
    for name in COMMANDS:
        assert name in r.stdout  # listed in the help
    assert "invalid choice: 'no-such-command'" in r.stderr
