"""Checks that the offline Unity runner reports passes and failures as Unity does.

Usage: check_runner.py PASS_PROGRAM FAIL_PROGRAM (both built from this folder by CMake).
Exits non-zero, saying what is wrong, when the runner lets a failing assertion through.
"""
import re
import subprocess
import sys


def run(prog: str) -> tuple[int, str]:
    p = subprocess.run([prog], capture_output=True, text=True, timeout=30)
    return p.returncode, p.stdout


def main() -> int:
    problems = []
    rc, out = run(sys.argv[1])
    if rc != 0:
        problems.append(f"all-passing program exited {rc}, expected 0")
    if not re.search(r"^3 Tests 0 Failures 1 Ignored", out, re.M) or not out.rstrip().endswith("OK"):
        problems.append("all-passing program's summary is not '3 Tests 0 Failures 1 Ignored' / OK")
    if len(re.findall(r":PASS$", out, re.M)) != 2:
        problems.append("all-passing program did not print two PASS lines")

    rc, out = run(sys.argv[2])
    if rc == 0:
        problems.append("program with failing assertions exited 0")
    for name in ("test_int_mismatch_fails", "test_float_outside_delta_fails"):
        if not re.search(rf"^selftest_fail\.c:\d+:{name}:FAIL", out, re.M):
            problems.append(f"no FAIL line for {name}")
    for name in ("test_passes", "test_failure_stopped_previous_test"):
        if not re.search(rf"^selftest_fail\.c:\d+:{name}:PASS$", out, re.M):
            problems.append(f"no PASS line for {name}")
    if "Expected 1 Was 2" not in out:
        problems.append("integer failure message does not say 'Expected 1 Was 2'")
    if not re.search(r"^4 Tests 2 Failures 0 Ignored", out, re.M) or not out.rstrip().endswith("FAIL"):
        problems.append("failing program's summary is not '4 Tests 2 Failures 0 Ignored' / FAIL")

    for p in problems:
        print("runner self-test:", p)
    print(out)
    return 1 if problems else 0


if __name__ == "__main__":
    sys.exit(main())
