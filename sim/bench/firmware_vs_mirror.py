"""How well the simulator's firmware mirror predicts the real strut firmware, on the same physics.

For each primitive and ground face, from the same settled rest state (rest.py), runs
(a) the real firmware: three strut-sil processes on a stepped clock driving the torch physics
    (`tensegrity_sim.firmware_plant.run_on_firmware`), and
(b) the mirror: `rollout.run_gait` (the firmware controller of controller.py) with the targets and
    tolerances LOAD_PRIMITIVE carries, from the exact start and from `--spread` perturbed starts
    (random yaw, caps jittered by `--jitter-mm`) to show the mirror's own spread,
and prints the SE(2) changes (planner frame of the start), their difference, durations, per-step
times, faults, end faces and the tendon lengths at the end of each step.

    .venv/bin/python sim/bench/firmware_vs_mirror.py --primitives roll_100_100,roll_140_140,cw,ccw \
        --faces 0,2,5 [--match-gains] [--json out.json] [--plot out.png]

--faces takes ground faces (each 'a,b,c'; several separated by spaces or ';').
"""
from __future__ import annotations

import argparse
import json
import math
import time
from pathlib import Path

import numpy as np
import torch
from tensegrity_base.sil.launcher import find_strut_sil
from tensegrity_sim.cli_common import PRIMITIVES_DT_S
from tensegrity_sim.firmware_plant import (
    FirmwareRun,
    default_simulator,
    load_primitive_targets,
    run_on_firmware,
)
from tensegrity_sim.physics import end_caps, tendon_lengths
from tensegrity_sim.primitives import Perturbation, perturbed_starts
from tensegrity_sim.rest import face_of
from tensegrity_sim.rollout import run_gait
from tensegrity_sim.simulator import Simulator
from tensegrity_sim.states import se2_delta, se2_pose
from tqdm import tqdm

#: CONFIG parameter codes (protocol/messages.json config_params) for --match-gains.
PARAM = {"KP": 1, "KI": 2, "KD": 3, "LOOP_HZ": 9, "DEADBAND_MM": 10, "MIN_PWM": 11, "MAX_PWM": 12}


def mirror_gain_entries(pid: dict) -> list[dict]:
    """CONFIG entries that give the strut the mirror's PID settings (robot file `pid`)."""
    out = []
    for name, key in (("KP", "kp_per_mm"), ("KI", "ki_per_mm_s"), ("KD", "kd_per_mm_per_s"),
                      ("DEADBAND_MM", "deadband_mm"), ("MIN_PWM", "min_pwm"), ("MAX_PWM", "max_pwm")):
        out += [{"param": PARAM[name], "index": m, "value": float(pid[key])} for m in range(2)]
    out.append({"param": PARAM["LOOP_HZ"], "index": 0, "value": float(pid["loop_hz"])})
    return out


def _gait(sim: Simulator, starts, targets: np.ndarray, tol: np.ndarray, settle_s: float,
          step_timeout_s: float) -> dict:
    """One run_gait batch from `starts`: per-sample arrays, the recorded lengths (T+1,B,9) mm and
    planner-frame paths (T+1,B,3)."""
    model = sim.model
    b = starts.batch
    kw = {"dtype": model.dtype, "device": model.device}
    with torch.no_grad():
        res = run_gait(model, sim.params, starts, torch.tensor(targets, **kw).expand(b, -1, -1),
                       torch.tensor(tol, **kw), sim.terrain, sim.physics_dt_s, settle_s=settle_s, step_timeout_s=step_timeout_s,
                       record_every=1)
        caps = torch.cat((end_caps(model, starts).unsqueeze(0), res.caps), 0)        # (T+1,B,6,3)
        p0 = se2_pose(caps[0])
        return {"delta": se2_delta(p0, se2_pose(end_caps(model, res.state))).cpu().numpy(),
                "duration_s": res.done_time_s.cpu().numpy(),
                "faulted": np.zeros(b, dtype=bool) if res.faulted is None else res.faulted.cpu().numpy(),
                "slack_holds": None if res.slack_holds is None else res.slack_holds.cpu().numpy(),
                "end_face": face_of(model, res.state),
                "step_times_s": res.step_times_s.cpu().numpy(),
                "lengths": torch.stack([tendon_lengths(model, c) for c in caps]).cpu().numpy() * 1000.0,
                "path": torch.stack([se2_delta(p0, se2_pose(c)) for c in caps]).cpu().numpy()}


def run_mirror(sim: Simulator, start, name: str, face: str, n_spread: int, jitter_m: float, settle_s: float,
               step_timeout_s: float, seed: int) -> dict:
    """The mirror from `start` (sample 0, alone in its batch like the firmware's one-robot Simulator:
    batch composition changes float rounding, which a chaotic roll turns into centimetres) and from
    n_spread perturbed starts (random yaw, caps jittered by jitter_m) in a second batch."""
    targets, tol = load_primitive_targets(name, face, step_timeout_s)
    runs = [_gait(sim, start, targets, tol, settle_s, step_timeout_s)]
    if n_spread > 0:
        gen = torch.Generator().manual_seed(seed)
        starts = perturbed_starts(sim.model, start, 1 + n_spread,
                                  Perturbation(samples=1 + n_spread, cap_jitter_m=jitter_m), gen).index(slice(1, None))
        runs.append(_gait(sim, starts, targets, tol, settle_s, step_timeout_s))
    exact = runs[0]
    steps = [float(t) for t in exact["step_times_s"][0] if np.isfinite(t)]
    where = [int(round(t / sim.physics_dt_s)) for t in steps]   # recorded every physics step, from 0
    n = max(len(r["path"]) for r in runs)
    pad = [np.concatenate((r["path"], np.repeat(r["path"][-1:], n - len(r["path"]), 0)), 0) for r in runs]
    return {"delta": np.concatenate([r["delta"] for r in runs]),
            "duration_s": np.concatenate([r["duration_s"] for r in runs]),
            "faulted": np.concatenate([r["faulted"] for r in runs]),
            "slack_holds": None if exact["slack_holds"] is None else exact["slack_holds"][0],
            "end_face": sum((r["end_face"] for r in runs), []), "step_times_s": steps,
            "step_end_lengths_mm": exact["lengths"][where, 0, :6] if where else np.zeros((0, 6)),
            "path": np.concatenate(pad, axis=1), "targets": targets, "tol": tol}


def fmt_delta(d) -> str:
    return f"{d[0]:+.3f} {d[1]:+.3f} {math.degrees(d[2]):+6.1f}"


def report(name: str, face: str, fw: FirmwareRun, mi: dict) -> list[str]:
    d0 = mi["delta"][0]
    diff = fw.delta - d0
    diff[2] = math.atan2(math.sin(diff[2]), math.cos(diff[2]))
    spread = mi["delta"].std(axis=0) if len(mi["delta"]) > 1 else np.zeros(3)
    lines = [f"{name:13s} {face:6s} | fw {fmt_delta(fw.delta)} | mirror {fmt_delta(d0)} | diff {fmt_delta(diff)} | "
             f"mirror sd {spread[0]:.3f} {spread[1]:.3f} {math.degrees(spread[2]):5.1f} | "
             f"t fw {fw.duration_s:5.2f} mirror {mi['duration_s'][0]:5.2f} s | "
             f"end fw {fw.end_face} mirror {mi['end_face'][0]} | {fw.status}"]
    if fw.faults:
        lines.append("    firmware faults: " + "; ".join(f"strut {f['strut']} {f['cause']} tendon {f['tendon']} "
                                                     f"value {f['value']} at {f['t_s']:.2f} s" for f in fw.faults))
    if fw.slack_events:
        lines.append("    firmware slack holds: " + "; ".join(f"strut {e['strut']} {e['text']} at {e['t_s']:.2f} s"
                                                        for e in fw.slack_events))
    if mi["faulted"] is not None and mi["faulted"].any():
        lines.append(f"    mirror samples with a faulted motor: {int(mi['faulted'].sum())} of {len(mi['faulted'])}")
    if mi["slack_holds"] is not None and mi["slack_holds"].any():
        lines.append(f"    mirror slack holds per tendon (exact start): {mi['slack_holds'].tolist()}")
    lines.append("    mirror samples dx dy dth: " + "; ".join(fmt_delta(x) for x in mi["delta"]))
    for k in range(len(mi["targets"])):
        per = " ".join(f"{fw.step_times_s[s][k]:5.2f}{'T' if fw.step_status[s][k] else ' '}" for s in range(3))
        mt = f"{mi['step_times_s'][k]:5.2f}" if k < len(mi["step_times_s"]) else "  -  "
        fl = " ".join(f"{v:5.1f}" for v in fw.step_end_lengths_mm[k])
        ml = " ".join(f"{v:5.1f}" for v in mi["step_end_lengths_mm"][k]) if k < len(mi["step_end_lengths_mm"]) else "-"
        tg = " ".join(f"{v:5.1f}" for v in mi["targets"][k])
        lines.append(f"    step {k}: fw reached (strut 0 1 2) {per} | mirror {mt} | target {tg} | "
                     f"fw end {fl} | mirror end {ml}")
    return lines


def plot(rows: list[tuple[str, str, FirmwareRun, dict]], path: Path) -> None:
    """Centroid paths in the planner frame of each start (x forward roll, y left), one panel per run:
    rows are primitives, columns faces."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    names = list(dict.fromkeys(r[0] for r in rows))
    faces = list(dict.fromkeys(r[1] for r in rows))
    fig, axes = plt.subplots(len(names), len(faces), figsize=(3.6 * len(faces), 3.2 * len(names)), squeeze=False)
    for name, face, fw, mi in rows:
        ax = axes[names.index(name)][faces.index(face)]
        pm = mi["path"]
        for i in range(pm.shape[1]):
            ax.plot(pm[:, i, 0], pm[:, i, 1], color="tab:blue", alpha=0.9 if i == 0 else 0.35,
                    lw=1.5 if i == 0 else 0.8, label="mirror (exact start)" if i == 0 else
                    ("mirror (perturbed)" if i == 1 else None))
        caps = torch.as_tensor(fw.caps_m)
        pf = se2_delta(se2_pose(caps[:1]).expand(len(caps), 3), se2_pose(caps)).numpy()
        ax.plot(pf[:, 0], pf[:, 1], color="tab:red", lw=1.5, label="firmware")
        ax.set_title(f"{name} from {face}", fontsize=9)
        ax.set_aspect("equal", adjustable="datalim")
        ax.grid(alpha=0.3)
    for ax in axes[-1]:
        ax.set_xlabel("forward (m)")
    for row in axes:
        row[0].set_ylabel("left (m)")
    axes[0][0].legend(fontsize=7)
    fig.suptitle("firmware (red) vs mirror (blue): centroid path in the start's planner frame", fontsize=8)
    fig.tight_layout()
    fig.savefig(path, dpi=100)


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--primitives", default="roll_100_100,roll_140_140,cw,ccw", help="comma-separated primitive names")
    ap.add_argument("--faces", default="0,2,5", help="ground faces to start from, each 'a,b,c', separated by "
                                                      "spaces or ';' (default 0,2,5)")
    ap.add_argument("--spread", type=int, default=7, help="perturbed mirror starts besides the exact one (default 7)")
    ap.add_argument("--jitter-mm", type=float, default=0.5, help="cap jitter sigma of the perturbed starts, mm")
    ap.add_argument("--settle-s", type=float, default=1.0, help="hold of the last shape before measuring, s")
    ap.add_argument("--step-timeout-s", type=float, default=8.0, help="per-step timeout (LOAD_PRIMITIVE), s")
    ap.add_argument("--match-gains", action="store_true",
                    help="send the mirror's PID settings (robot file pid: gains, loop rate, deadband, PWM limits) "
                         "to the struts by CONFIG, to separate the gains from the other differences")
    ap.add_argument("--seed", type=int, default=0, help="seed of the perturbed starts")
    ap.add_argument("--json", type=Path, help="also write the numbers to this JSON file")
    ap.add_argument("--plot", type=Path, help="write a PNG of the centroid paths (firmware vs mirror samples)")
    ap.add_argument("--dt", type=float, default=PRIMITIVES_DT_S,
                    help=f"physics step in s for firmware and mirror (default {PRIMITIVES_DT_S}, the libraries'; "
                         "a divisor of the struts' 5 ms tick, or a multiple of it such as 0.01)")
    ap.add_argument("--threads", type=int, default=1, help="torch CPU threads (default 1)")
    args = ap.parse_args()
    torch.set_num_threads(args.threads)
    names = [n.strip() for n in args.primitives.split(",") if n.strip()]
    faces = [f.strip() for f in args.faces.replace(";", " ").split() if f.strip()]
    exe = find_strut_sil()
    print(f"firmware: {exe} (built {time.strftime('%Y-%m-%d %H:%M:%S', time.localtime(exe.stat().st_mtime))})"
          f"{', mirror PID settings sent by CONFIG' if args.match_gains else ', firmware default PID settings'}")
    sim = default_simulator(args.dt)
    print(f"physics step {sim.physics_dt_s * 1000:g} ms for both (firmware: {sim.substeps} per call of "
          f"{sim.dt * 1000:g} ms)")
    extra = mirror_gain_entries(sim.model.desc.pid) if args.match_gains else None
    rows, out = [], []
    jobs = [(n, f) for n in names for f in faces]
    with tqdm(total=len(jobs), desc="primitives", unit="run") as bar:
        for name, face in jobs:
            sim.reset(face=face)
            start = sim.state
            fw = run_on_firmware(name, face, sim, start, settle_s=args.settle_s, step_timeout_s=args.step_timeout_s,
                                 exe=exe, config_entries=extra)
            mi = run_mirror(sim, start, name, face, args.spread, args.jitter_mm * 1e-3, args.settle_s,
                            args.step_timeout_s, args.seed)
            rows.append((name, face, fw, mi))
            bar.update(1)
            for line in report(name, face, fw, mi):
                tqdm.write(line)
            out.append({"primitive": name, "face": face, "firmware": {
                "status": fw.status, "detail": fw.detail, "delta": fw.delta.tolist(), "duration_s": fw.duration_s,
                "step_times_s": fw.step_times_s, "step_status": fw.step_status, "faults": fw.faults,
                "slack_events": fw.slack_events,
                "end_face": fw.end_face, "step_end_lengths_mm": fw.step_end_lengths_mm.tolist(), "wall_s": fw.wall_s},
                "mirror": {"delta": mi["delta"].tolist(), "duration_s": mi["duration_s"].tolist(),
                           "end_face": mi["end_face"], "step_times_s": mi["step_times_s"],
                           "step_end_lengths_mm": np.asarray(mi["step_end_lengths_mm"]).tolist()}})
    print("\n| primitive | face | firmware dx dy dth (m, m, deg) | mirror, exact start | firmware - mirror "
          "| mirror over all starts: mean (sd) | duration fw / mirror (s) | firmware faults |")
    print("| --- | --- | --- | --- | --- | --- | --- | --- |")
    for name, face, fw, mi in rows:
        diff = fw.delta - mi["delta"][0]
        diff[2] = math.atan2(math.sin(diff[2]), math.cos(diff[2]))
        mean, sd = mi["delta"].mean(axis=0), mi["delta"].std(axis=0)
        faults = ", ".join(f"strut {f['strut']} {f['cause']}" for f in fw.faults) or "none"
        print(f"| {name} | {face} | {fmt_delta(fw.delta)} | {fmt_delta(mi['delta'][0])} | {fmt_delta(diff)} | "
              f"{mean[0]:+.3f} ({sd[0]:.3f}) {mean[1]:+.3f} ({sd[1]:.3f}) {math.degrees(mean[2]):+.0f} "
              f"({math.degrees(sd[2]):.0f}) | {fw.duration_s:.2f} / {mi['duration_s'][0]:.2f} | {faults} |")
    d = np.array([r[2].delta - r[3]["delta"][0] for r in rows])
    d[:, 2] = np.arctan2(np.sin(d[:, 2]), np.cos(d[:, 2]))
    sd = np.array([r[3]["delta"].std(axis=0) for r in rows])
    print(f"mean |firmware - mirror|: dx {np.abs(d[:, 0]).mean():.3f} m, dy {np.abs(d[:, 1]).mean():.3f} m, "
          f"dtheta {math.degrees(np.abs(d[:, 2]).mean()):.1f} deg; mirror's own sd (mean): dx {sd[:, 0].mean():.3f} m, "
          f"dy {sd[:, 1].mean():.3f} m, dtheta {math.degrees(sd[:, 2].mean()):.1f} deg")
    if args.json:
        args.json.write_text(json.dumps({"version": 1, "match_gains": args.match_gains, "firmware": str(exe),
                                         "runs": out}, indent=1))
    if args.plot:
        plot(rows, args.plot)
        print(f"plot: {args.plot}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
