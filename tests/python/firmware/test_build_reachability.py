"""Every firmware source is reachable from both builds: CMake (firmware/CMakeLists.txt, the host
build CI runs) and PlatformIO (platformio.ini's src / test filters), and the portable core is
exactly what the Cortex-M0+ budget check compiles (firmware/core/arm_sources.txt)."""
from __future__ import annotations

import configparser
import re
from pathlib import Path

REPO = Path(__file__).resolve().parents[3]
FW = REPO / "firmware"
SRC_EXT = {".c", ".cpp"}


def firmware_sources() -> set[str]:
    """Firmware sources under firmware/, relative to it (tools/: host benchmarks and scripts, below)."""
    return {p.relative_to(FW).as_posix() for p in FW.rglob("*")
            if p.suffix in SRC_EXT and not p.relative_to(FW).as_posix().startswith(("tools/", "lib/"))}


def cmake_sources() -> tuple[set[str], set[str]]:
    """(firmware sources, test sources relative to tests/firmware) named in firmware/CMakeLists.txt."""
    text = (FW / "CMakeLists.txt").read_text()
    text = re.sub(r"#.*", "", text)
    fw = set(re.findall(r"\b((?:core|hal/\w+)/[\w/]+\.(?:cpp|c))\b", text))
    tests = set(re.findall(r"\$\{TG_FW_TEST_DIR\}/(test_\w+/[\w.]+\.(?:cpp|c))\b", text))
    loop = re.search(r"foreach\(t ([\w ]+)\)\s*tg_add_unity_test\(NAME test_core_\$\{t\} SOURCES "
                     r"\$\{TG_FW_TEST_DIR\}/test_core_\$\{t\}/test_\$\{t\}\.cpp", text)
    assert loop, "firmware/CMakeLists.txt: the test_core_* foreach loop not found"
    tests |= {f"test_core_{t}/test_{t}.cpp" for t in loop.group(1).split()}
    return fw, tests


def pio_envs() -> dict[str, dict[str, str]]:
    cp = configparser.ConfigParser(interpolation=None)
    cp.read(REPO / "platformio.ini")
    return {s.split(":", 1)[1]: dict(cp[s]) for s in cp.sections() if s.startswith("env:")}, dict(cp["platformio"])


def filter_files(spec: str, src_dir: Path) -> set[str]:
    """Files selected by a PlatformIO build_src_filter (+<dir/> / -<path> rules, in order)."""
    chosen: set[str] = set()
    everything = {p.relative_to(src_dir).as_posix() for p in src_dir.rglob("*") if p.suffix in SRC_EXT}
    for sign, pat in re.findall(r"([+-])<([^>]*)>", spec):
        if pat in ("*", "*/"):
            hit = set(everything)
        elif pat.endswith("/"):
            hit = {f for f in everything if f.startswith(pat)}
        else:
            hit = {f for f in everything if Path(f).match(pat) or f == pat}
        chosen = chosen | hit if sign == "+" else chosen - hit
    return chosen


def test_every_firmware_source_is_built_by_cmake_or_is_board_only():
    fw, _ = cmake_sources()
    for f in fw:
        assert (FW / f).exists(), f"firmware/CMakeLists.txt names missing file {f}"
    missing = sorted(f for f in firmware_sources() if f not in fw and not f.startswith("hal/arduino/"))
    assert not missing, f"sources the CMake host build never compiles: {missing}"


def test_every_firmware_source_is_in_a_platformio_env():
    envs, pio = pio_envs()
    src_dir = REPO / pio["src_dir"]
    assert src_dir == FW
    board = filter_files(envs["nano33iot"]["build_src_filter"], src_dir)
    native = filter_files(envs["native"]["build_src_filter"], src_dir)
    for f in firmware_sources():
        if f.startswith("core/"):
            assert f in board and f in native, f"{f}: the core must build in both PlatformIO envs"
        elif f.startswith("hal/arduino/"):
            assert f in board and f not in native, f"{f}: board HAL belongs to env nano33iot only"
        elif f.startswith("hal/posix/"):
            assert f in native and f not in board, f"{f}: POSIX HAL belongs to env native only"
        else:
            raise AssertionError(f"{f}: not under core/ or hal/<backend>/")
    assert envs["native"].get("test_framework") == "unity"
    assert envs["native"].get("test_build_src") == "yes"


def test_host_tools_are_built_by_cmake():
    fw, _ = cmake_sources()
    text = (FW / "CMakeLists.txt").read_text()
    for p in (FW / "tools").glob("*.cpp"):
        assert f"tools/{p.name}" in text, f"firmware/tools/{p.name} is not built by firmware/CMakeLists.txt"


def test_core_sources_are_the_arm_budget_list():
    listed = set()
    for line in (FW / "core" / "arm_sources.txt").read_text().splitlines():
        line = line.split("#", 1)[0].strip()
        if line and not line.startswith("include "):
            listed.add("core/" + line)
    core = {f for f in firmware_sources() if f.startswith("core/")}
    assert listed == core, f"arm_sources.txt differs from firmware/core: {sorted(listed ^ core)}"


def test_every_core_test_runs_under_both_runners():
    _, tests = cmake_sources()
    _, pio = pio_envs()
    test_dir = REPO / pio["test_dir"]
    assert test_dir == REPO / "tests" / "firmware"
    ours = {p.relative_to(test_dir).as_posix() for p in test_dir.glob("test_core_*/*") if p.suffix in SRC_EXT}
    assert ours, "no tests/firmware/test_core_* sources"
    assert ours <= tests, f"core tests missing from CMake: {sorted(ours - tests)}"
    for t in tests:
        assert (test_dir / t).exists(), f"CMake names missing test {t}"
        # pio discovers test_<name>/ folders directly under test_dir, each with one main()
        assert len(Path(t).parts) == 2 and Path(t).parts[0].startswith("test_")
        assert "int main(" in (test_dir / t).read_text(), f"{t}: no main() for pio's runner"


def test_posix_main_is_hidden_from_pio_tests():
    text = (FW / "hal" / "posix" / "main.cpp").read_text()
    assert "#ifndef PIO_UNIT_TESTING" in text, "pio test builds the src with the tests: main() must hide"
