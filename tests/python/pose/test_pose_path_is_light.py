"""Issue 18: `pose` start-up. The pose path must not import scipy.optimize (0.4 s on its own),
matplotlib, torch or YAML for a JSON settings file (timings: base_station/bench_pose/bench_startup.py)."""
import subprocess
import sys

HEAVY = ("scipy", "matplotlib", "torch", "yaml", "tqdm")


def test_pose_path_imports_nothing_heavy():
    code = ("import sys; import tensegrity_base.commands.pose, tensegrity_base.pose.estimator, "
            "tensegrity_base.camera.frames, tensegrity_base.pose.config; "
            f"print(sorted({{m.split('.')[0] for m in sys.modules}} & set({HEAVY!r})))")
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=60)
    assert r.returncode == 0, r.stderr
    assert r.stdout.strip() == "[]", r.stdout
