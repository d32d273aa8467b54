"""Every shell command shown in a code block of docs/, hardware/ or the top README exists in this repository.

For each command in a ```bash (or sh, shell, console) block:
  * `tensegrity-base X`, `tensegrity-sim X`, `tensegrity-proto X`: the CLI is installed, X is a
    subcommand listed by its --help, and every --option the doc uses is in `X --help`;
  * `bash scripts/...` (or a script run directly): the script exists;
  * `pio ...`: platformio.ini exists and every `-e ENV` is one of its [env:ENV] sections;
  * `python path/to/script.py`: the script exists and accepts --help (exit 0), and the options the
    doc uses are in its help; `python -m module`: the module is importable;
  * anything else must be a plain shell tool on ALLOWED_TOOLS, so no command escapes checking.
A command that does not exist fails here, never skips: a planned command belongs in prose.
Code blocks must say their language, so a command cannot hide in an untagged block.
"""
from __future__ import annotations

import functools
import importlib.util
import re
import shlex
import subprocess
import sys
from dataclasses import dataclass
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[3]
DOC_FILES = sorted(p for p in {ROOT / "README.md", *ROOT.glob("docs/**/*.md"), *ROOT.glob("hardware/**/*.md")}
                   if p.is_file())
SHELL_LANGS = {"bash", "sh", "shell", "console"}
CLIS = {"tensegrity-base", "tensegrity-sim", "tensegrity-proto"}
ALLOWED_TOOLS = {"cd", "cp", "mv", "ls", "cat", "mkdir", "source", "export", "echo", "git", "apt-get"}
SEPARATORS = {"&&", "||", ";", "|", "&"}
REDIRECTS = {">", ">>", "<", "2>", "2>&1"}
FENCE = re.compile(r"^\s*```\s*([\w+-]*)\s*$")


@dataclass(frozen=True)
class DocCommand:
    """One command of a doc code block: where it is and its tokens (shell words)."""

    path: Path
    line: int
    tokens: tuple[str, ...]

    @property
    def where(self) -> str:
        return f"{self.path.relative_to(ROOT)}:{self.line}: `{' '.join(self.tokens)}`"


def code_blocks(path: Path) -> list[tuple[str, int, list[str]]]:
    """(language, first line number, lines) of every fenced block in a Markdown file."""
    blocks, lang, start, body = [], None, 0, []
    for n, line in enumerate(path.read_text().splitlines(), 1):
        m = FENCE.match(line)
        if lang is None and m:
            lang, start, body = m.group(1).lower(), n + 1, []
        elif lang is not None and line.strip() == "```":
            blocks.append((lang, start, body))
            lang = None
        elif lang is not None:
            body.append(line)
    return blocks


def split_commands(lang: str, start: int, lines: list[str], path: Path) -> list[DocCommand]:
    """Shell words of each command in a block (continuations joined, comments and redirects dropped)."""
    out: list[DocCommand] = []
    logical: list[tuple[int, str]] = []
    pending, first = "", 0
    for n, raw in enumerate(lines, start):
        text = raw.rstrip()
        if lang == "console":
            if not (pending or text.lstrip().startswith("$ ")):
                continue
            text = text.lstrip().removeprefix("$ ") if not pending else text
        if not pending:
            first = n
        if text.endswith("\\"):
            pending += text[:-1] + " "
            continue
        logical.append((first, pending + text))
        pending = ""
    for n, text in logical:
        lexer = shlex.shlex(text, posix=True, punctuation_chars=True)
        lexer.whitespace_split = True
        lexer.commenters = "#"
        try:
            words = list(lexer)
        except ValueError as exc:  # unbalanced quotes: report the line instead of crashing the collection
            out.append(DocCommand(path, n, (f"<unparseable shell: {exc}>", text)))
            continue
        current, skip_next = [], False
        for w in [*words, ";"]:
            if skip_next:
                skip_next = False
            elif w in SEPARATORS:
                if current:
                    out.append(DocCommand(path, n, tuple(current)))
                current = []
            elif w in REDIRECTS or w.startswith((">", "<")):
                skip_next = w in REDIRECTS and w != "2>&1"
            else:
                current.append(w)
    return out


def all_commands() -> list[DocCommand]:
    cmds = []
    for path in DOC_FILES:
        for lang, start, lines in code_blocks(path):
            if lang in SHELL_LANGS:
                cmds.extend(split_commands(lang, start, lines, path))
    return cmds


@functools.cache
def _help(argv: tuple[str, ...]) -> tuple[int, str]:
    r = subprocess.run(list(argv) + ["--help"], capture_output=True, text=True, cwd=ROOT, timeout=120)
    return r.returncode, r.stdout + r.stderr


def _venv_tool(name: str) -> Path:
    return Path(sys.executable).with_name(name)


def _subcommands(help_text: str) -> set[str]:
    names = set()
    for group in re.findall(r"\{([\w,-]+)\}", help_text):
        names.update(group.split(","))
    names.update(re.findall(r"^ {4}([a-z][\w-]*)", help_text, flags=re.M))
    return names


def _long_options(tokens: tuple[str, ...]) -> list[str]:
    return [t.split("=", 1)[0] for t in tokens if t.startswith("--") and len(t) > 2]


def _check_options(cmd: DocCommand, used: list[str], help_text: str) -> list[str]:
    known = set(re.findall(r"--[A-Za-z][\w-]*", help_text)) | {"--help"}
    return [f"option {o} is not in its --help" for o in used if o not in known]


def _check_cli(cmd: DocCommand, exe: str, args: tuple[str, ...]) -> list[str]:
    tool = _venv_tool(exe)
    if not tool.exists():
        return [f"{exe} is not installed in {tool.parent}"]
    rc, text = _help((str(tool),))
    if rc != 0:
        return [f"`{exe} --help` exited {rc}: {text[-300:]}"]
    sub = next((a for a in args if not a.startswith("-")), None)
    if sub is None:
        return []
    if sub not in _subcommands(text):
        return [f"`{exe} {sub}`: no such subcommand (its --help lists {sorted(_subcommands(text))})"]
    rc, sub_text = _help((str(tool), sub))
    if rc != 0:
        return [f"`{exe} {sub} --help` exited {rc}"]
    return _check_options(cmd, _long_options(args), sub_text)


def _check_pio(args: tuple[str, ...]) -> list[str]:
    if not _venv_tool("pio").exists():
        return [f"PlatformIO (pio) is not installed in {_venv_tool('pio').parent} (scripts/setup.sh installs it)"]
    ini = ROOT / "platformio.ini"
    if not ini.is_file():
        return ["platformio.ini does not exist"]
    envs = set(re.findall(r"^\[env:([^\]]+)\]", ini.read_text(), flags=re.M))
    problems = []
    for i, a in enumerate(args):
        if a in ("-e", "--environment") and i + 1 < len(args) and args[i + 1] not in envs:
            problems.append(f"environment '{args[i + 1]}' is not in platformio.ini (has {sorted(envs)})")
    return problems


def _check_python(cmd: DocCommand, args: tuple[str, ...]) -> list[str]:
    if not args:
        return ["a bare python call shows no command"]
    if args[0] == "-m":
        module = args[1] if len(args) > 1 else ""
        return [] if module and importlib.util.find_spec(module) else [f"module '{module}' is not importable"]
    script = ROOT / args[0]
    if not script.is_file():
        return [f"script {args[0]} does not exist"]
    rc, text = _help((sys.executable, str(script)))
    if rc != 0:
        return [f"`{args[0]} --help` exited {rc}"]
    return _check_options(cmd, _long_options(args[1:]), text)


def check(cmd: DocCommand) -> list[str]:
    """Problems with one doc command (empty when it exists as shown)."""
    tokens = list(cmd.tokens)
    while tokens and (re.match(r"^[A-Za-z_]\w*=", tokens[0]) or tokens[0] == "sudo"):
        tokens.pop(0)
    if not tokens:
        return []
    exe, args = tokens[0], tuple(tokens[1:])
    name = exe.removeprefix(".venv/bin/")
    if name in CLIS:
        return _check_cli(cmd, name, args)
    if name in ("pio", "platformio"):
        return _check_pio(args)
    if name in ("python", "python3"):
        return _check_python(cmd, args)
    if name in ("bash", "sh"):
        script = next((a for a in args if not a.startswith("-")), None)
        return [] if script and (ROOT / script).is_file() else [f"script {script} does not exist"]
    if name.endswith(".sh"):
        return [] if (ROOT / name).is_file() else [f"script {name} does not exist"]
    if name in ALLOWED_TOOLS:
        return []
    return [f"no check knows the command '{exe}' (add it to the test or rewrite the doc)"]


def _needs_sim(cmd: DocCommand) -> bool:
    """Whether a doc command runs the offline sim tool (`tensegrity-sim`, a script under sim/)."""
    words = [t.removeprefix(".venv/bin/") for t in cmd.tokens]
    return "tensegrity-sim" in words or any(w.startswith("sim/") and w.endswith(".py") for w in words)


COMMANDS = all_commands()


def test_docs_show_commands_at_all():
    # the guides must actually show the main commands, and the extractor must find them
    shown = {" ".join(c.tokens[:2]) for c in COMMANDS}
    assert "bash scripts/demo.sh" in shown and "bash scripts/test.sh" in shown
    assert any(c.tokens[0].endswith("pio") for c in COMMANDS)
    assert len(COMMANDS) >= 20


@pytest.mark.parametrize("cmd", COMMANDS, ids=lambda c: f"{c.path.relative_to(ROOT)}:{c.line}")
def test_doc_command_exists(cmd: DocCommand):
    if _needs_sim(cmd) and importlib.util.find_spec("tensegrity_sim") is None:
        pytest.skip("the offline sim tool is not installed (scripts/setup.sh --no-torch), so its "
                    "commands cannot be checked here")
    problems = check(cmd)
    assert not problems, f"{cmd.where}: " + "; ".join(problems)


def test_every_code_block_says_its_language():
    untagged = [f"{p.relative_to(ROOT)}:{start}" for p in DOC_FILES for lang, start, _ in code_blocks(p) if not lang]
    assert not untagged, f"tag these code blocks (bash, text, yaml, ...): {untagged}"


def test_the_checker_catches_missing_things(tmp_path):
    # the checker itself must fail on commands that do not exist
    fake = tmp_path / "x.md"
    fake.write_text("```bash\n.venv/bin/tensegrity-base no-such-command --x\nbash scripts/nope.sh\n"
                    "pio run -e no_such_env\npython hardware/nope.py --help\nfrobnicate --now\n"
                    "python hardware/bom.py --no-such-option\n```\n")
    cmds = [c for lang, s, lines in code_blocks(fake) for c in split_commands(lang, s, lines, fake)]
    assert len(cmds) == 6
    assert all(check(c) for c in cmds), [(c.tokens, check(c)) for c in cmds]


def test_splitting_handles_continuations_comments_and_chains(tmp_path):
    fake = tmp_path / "y.md"
    fake.write_text("```console\n$ python hardware/bom.py --format csv > bom.csv  # comment\nplain output\n"
                    "$ cd /tmp && bash scripts/test.sh \\\n    -k planner\n```\n")
    cmds = [c.tokens for lang, s, lines in code_blocks(fake) for c in split_commands(lang, s, lines, fake)]
    assert cmds == [("python", "hardware/bom.py", "--format", "csv"), ("cd", "/tmp"),
                    ("bash", "scripts/test.sh", "-k", "planner")]


def test_commands_listed_as_planned_really_are_missing():
    # docs/README.md lists planned commands in prose; once one exists the guides should show it
    text = (ROOT / "docs" / "README.md").read_text()
    section = text.split("## Planned commands", 1)[1] if "## Planned commands" in text else ""
    planned = re.findall(r"`(tensegrity-(?:base|sim|proto)) ([a-z][\w-]*)`", section)
    stale = []
    for exe, sub in planned:
        tool = _venv_tool(exe)
        if tool.exists() and _help((str(tool),))[0] == 0 and sub in _subcommands(_help((str(tool),))[1]):
            stale.append(f"{exe} {sub}")
    assert not stale, f"these now exist; show them in the guides' code blocks and drop them from the list: {stale}"
