"""`tensegrity-base table`: run folders into Table III rows (success with Wilson intervals,
collisions, short of goal, primitives, time), CSV/JSON, aggregate plots, and damaged folders
reported by file and line while the readable part is kept."""
import json
import math
import subprocess
import sys
from pathlib import Path

import pytest
from tensegrity_base.daemon.runlog import RunLog
from tensegrity_base.view.table import aggregate, format_table, load_rows, wilson

ROOT = Path(__file__).resolve().parents[3]


def make_run(d: Path, mode: str, outcome: str, primitives: int = 10, terrain: str = "flat",
             platform: str = "open_source_platform") -> Path:
    """A finished run folder: outcome 'success', 'collision' or 'short'."""
    log = RunLog(d, {"mode": mode, "robot": "sil", "course_path": "/x/default_course.yaml",
                     "sil": {"noise": {"name": terrain}}})
    log.save_json("library.json", {"platform": platform, "primitives": []})
    for k in range(primitives):
        log.write("primitive", name="roll_100_100" if k % 2 else "ccw", completed=True,
                  error=[0.01 * (k % 3), 0.0, math.radians(k % 4)], collided=outcome == "collision" and k == primitives - 1)
    log.close(success=outcome == "success", reason=outcome, primitives=primitives,
              collisions=1 if outcome == "collision" else 0)
    return d


def table_iii_runs(root: Path) -> Path:
    """The hardware trials of the paper's Table III, as run folders: closed 8 / 2 / 0, open 1 / 3 / 6."""
    for mode, counts in (("closed", {"success": 8, "collision": 2, "short": 0}),
                         ("open", {"success": 1, "collision": 3, "short": 6})):
        i = 0
        for outcome, n in counts.items():
            for _ in range(n):
                make_run(root / f"{mode}-{i:02d}", mode, outcome, primitives=10 + i)
                i += 1
    return root


def wilson_by_formula(k, n, z=1.959963984540054):
    p = k / n
    centre = (p + z * z / (2 * n)) / (1 + z * z / n)
    half = z / (1 + z * z / n) * math.sqrt(p * (1 - p) / n + z * z / (4 * n * n))
    return centre - half, centre + half


def test_the_table_iii_trials_give_its_rows(tmp_path):
    rows, problems = load_rows([str(table_iii_runs(tmp_path))])
    assert problems == [] and len(rows) == 20
    closed, open_ = aggregate(rows, ["mode"])
    assert closed.group == {"mode": "closed"} and open_.group == {"mode": "open"}
    assert (closed.success_rate, closed.collision_rate, closed.short_of_goal_rate) == (0.8, 0.2, 0.0)
    assert (open_.success_rate, open_.collision_rate, open_.short_of_goal_rate) == pytest.approx((0.1, 0.3, 0.6))
    assert closed.success_ci95 == pytest.approx(wilson_by_formula(8, 10))
    assert open_.success_ci95 == pytest.approx(wilson_by_formula(1, 10))
    assert closed.primitives_mean == pytest.approx(14.5)
    md = format_table([closed, open_], ["mode"], "md").splitlines()
    assert md[2].startswith("| closed | 10 | 80 % | 49 % - 94 % | 20 % | 0 % | 14.5 +- 2.9 | ")
    assert md[3].startswith("| open | 10 | 10 % | 2 % - 40 % | 30 % | 60 % |")


def test_wilson_interval_edges():
    assert wilson(0, 5)[0] == pytest.approx(0.0, abs=1e-12) and wilson(5, 5)[1] == pytest.approx(1.0)
    assert wilson(3, 7) == pytest.approx(wilson_by_formula(3, 7))


def _cli(*args):
    return subprocess.run([sys.executable, "-m", "tensegrity_base.cli", "table", *args], capture_output=True,
                          text=True, timeout=120, cwd=ROOT)


def test_cli_groups_formats_and_plots(tmp_path):
    runs = table_iii_runs(tmp_path / "runs")
    make_run(runs / "closed-granular", "closed", "success", terrain="granular")
    r = _cli(str(runs), "--by", "mode,terrain", "--format", "json", "--plot", str(tmp_path / "agg.png"))
    assert r.returncode == 0, r.stderr
    groups = json.loads(r.stdout)
    assert [(g["mode"], g["terrain"], g["runs"]) for g in groups] == [("closed", "flat", 10), ("closed", "granular", 1),
                                                                      ("open", "flat", 10)]
    assert (tmp_path / "agg.png").stat().st_size > 10_000
    r = _cli(str(runs), "--by", "platform", "--format", "csv")
    head, row = r.stdout.splitlines()
    assert head.startswith("platform,runs,successes,success_rate") and row.startswith("open_source_platform,21,10,")


def test_a_damaged_run_folder_is_named_by_file_and_line_and_the_rest_is_kept(tmp_path):
    runs = table_iii_runs(tmp_path / "runs")
    log = runs / "closed-00" / "log.jsonl"
    lines = log.read_text().splitlines()
    lines[3] = lines[3][:20]  # a line damaged in the middle
    log.write_text("\n".join(lines) + "\n")
    killed = runs / "open-00" / "log.jsonl"  # the successful run, killed mid-line: no end record
    killed.write_text("\n".join(killed.read_text().splitlines()[:-1]) + '\n{"t": 3.0, "kind": "pri')
    (runs / "empty").mkdir()
    (runs / "empty" / "log.jsonl").write_text("")
    r = _cli(str(runs), "--format", "json")
    assert r.returncode == 0, r.stderr
    assert f"{log}: line 4: not JSON" in r.stderr
    assert f"{killed}: line 12: not JSON" in r.stderr and "cut short at the end" in r.stderr and "no 'end' record" in r.stderr
    assert f"{runs / 'empty' / 'log.jsonl'}: line 1" in r.stderr and "left out" in r.stderr
    closed, open_ = json.loads(r.stdout)
    assert closed["runs"] == 10 and closed["successes"] == 8  # the damaged line did not lose the run
    assert open_["runs"] == 10 and open_["successes"] == 0 and open_["short_of_goal_rate"] == pytest.approx(0.7)  # killed: no success


def test_bad_input_exits_2_with_a_plain_message(tmp_path):
    r = _cli(str(tmp_path / "nothing"))
    assert r.returncode == 2 and "nothing: no such run folder" in r.stderr
    make_run(tmp_path / "one", "closed", "success")
    r = _cli(str(tmp_path / "one"), "--by", "colour")
    assert r.returncode == 2 and "--by 'colour'" in r.stderr
