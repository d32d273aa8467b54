"""`tensegrity-base teleop`: drive the robot from the keyboard, one primitive per key, or set tendon
targets directly. The same failsafes as the daemon: heartbeats while it runs, ESTOP on quit,
Ctrl-C, a fault or any error.

Keys (type a key then Enter; on a terminal a single key press is enough):
  1..9, 0, -   run primitive 1..11 of the library (the list is printed at start)
  t            set tendon targets: then type six lengths in mm for tendons 0..5 ('-' keeps one)
  s            show strut health (state, faults, link loss, loop time)
  a            ARM again (after an ESTOP)
  space or x   ESTOP now
  q            quit (ESTOP, then exit)
"""
from __future__ import annotations

import argparse
import sys
from typing import Any, TextIO

KEYS = "1234567890-"


def register(subparsers: argparse._SubParsersAction) -> None:
    p = subparsers.add_parser("teleop", help="drive the robot from the keyboard (SIL twin or robot)",
                              description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    from tensegrity_base.commands.run import DEFAULT_COURSE, add_link_options

    add_link_options(p, "sil")
    p.add_argument("--library", default=None, help="primitive library (key order = library order; default: the "
                   "packaged published table of --platform)")
    p.add_argument("--platform", default=None, help="robot build (default open_source_platform)")
    p.add_argument("--course", default=str(DEFAULT_COURSE), help="SIL: course whose start pose the twin begins at")
    p.add_argument("--face", default="0,2,5", help="ground face the robot rests on at the start (re-maps gaits)")
    p.add_argument("--strut-sil", default=None, help="SIL: path of the strut-sil binary")
    p.add_argument("--strut-arg", action="append", default=[], metavar="ARG", help="SIL: extra strut-sil option")
    p.add_argument("--calibration", default=None, help="strain calibration to push before arming")
    p.add_argument("--step-timeout-s", type=float, default=8.0, help="per-step timeout (s)")
    p.set_defaults(func=teleop)


def _keys(stream: TextIO) -> Any:
    """Yield one command per key press (terminal) or per line (pipe)."""
    if stream.isatty():
        import termios
        import tty

        fd = stream.fileno()
        old = termios.tcgetattr(fd)
        try:
            tty.setcbreak(fd)
            while True:
                ch = stream.read(1)
                if not ch:
                    return
                if ch == "t":
                    termios.tcsetattr(fd, termios.TCSADRAIN, old)
                    print("targets mm for tendons 0..5 ('-' keeps one): ", end="", flush=True)
                    yield "t " + stream.readline().strip()
                    tty.setcbreak(fd)
                else:
                    yield ch
        finally:
            termios.tcsetattr(fd, termios.TCSADRAIN, old)
    else:
        for line in stream:
            line = line.rstrip("\n")
            yield line if line.strip() else line[:1] or ""


def parse_targets(text: str) -> list[int]:
    """'t 200 - 150 ...' -> SET_TARGETS targets_dmm (65535 = unchanged). ValueError on bad input."""
    parts = text.split()[1:]
    if len(parts) != 6:
        raise ValueError(f"need six lengths for tendons 0..5, got {len(parts)}: {text!r}")
    out = []
    for i, p in enumerate(parts):
        if p == "-":
            out.append(0xFFFF)
            continue
        mm = float(p)
        if not 80.0 <= mm <= 260.0:
            raise ValueError(f"tendon {i}: {mm} mm is outside the 80..260 mm the winches reach")
        out.append(int(round(mm * 10)))
    return out


def teleop(args: argparse.Namespace) -> int:
    from tensegrity_base.commands.run import library_path
    from tensegrity_base.course import load_course
    from tensegrity_base.gaits import canonical_face
    from tensegrity_base.planner.library import load_library

    library = load_library(library_path(args), args.platform)
    names = library.names[: len(KEYS)]
    course = load_course(args.course) if args.robot == "sil" else None
    face = canonical_face(args.face)
    print("keys: " + "  ".join(f"{k}={n}" for k, n in zip(KEYS, names, strict=False)))
    print("      t=tendon targets  s=status  a=arm  x/space=ESTOP  q=quit")
    try:
        return _drive(args, library, names, course, face)
    except KeyboardInterrupt:  # the session sent ESTOP on its way out
        print("interrupted; ESTOP sent", file=sys.stderr, flush=True)
        return 130


def _drive(args: argparse.Namespace, library: Any, names: list[str], course: Any, face: str) -> int:
    from tensegrity_base.commands.run import robot_bind
    from tensegrity_base.daemon.robot_session import RobotSession
    from tensegrity_base.dispatch.execute import drain_events, execute
    from tensegrity_base.dispatch.load import load_messages, n_steps
    from tensegrity_base.gaits import next_face_after
    from tensegrity_base.link.link import LinkError

    exec_id = 0
    with RobotSession(args.robot, course, library, key_file=args.key_file, bind=robot_bind(args.robot, args.bind),
                      strut_sil=args.strut_sil, strut_args=args.strut_arg, calibration=args.calibration,
                      discover_timeout_s=args.discover_timeout_s) as rs:
        link = rs.link
        print(f"connected: struts {sorted(link.struts)} armed; pose {rs.pose()}", flush=True)
        for key in _keys(sys.stdin):
            try:
                if key == "q":
                    break
                if key in ("x", " "):
                    link.estop()
                    print("ESTOP sent", flush=True)
                elif key == "a":
                    link.arm()
                    print("armed", flush=True)
                elif key == "s":
                    for s, h in sorted(link.health.items()):
                        d = h.as_dict()
                        print(f"strut {s}: {d['state']} faults 0x{d['fault_flags']:04x} age {d['age_s']:.2f} s "
                              f"loss {d['loss_rate']:.1%} loop max {d['loop_max_us']} us", flush=True)
                elif key.startswith("t"):
                    targets = parse_targets(key)
                    link.command_when_free(sorted(link.struts), "SET_TARGETS", {"targets_dmm": targets})
                    print(f"targets set: {targets}", flush=True)
                elif key and key[0] in KEYS and KEYS.index(key[0]) < len(names):
                    name = names[KEYS.index(key[0])]
                    exec_id += 1
                    pid = library.names.index(name)
                    msgs = load_messages(pid, name, face, args.step_timeout_s)
                    link.command_when_free(None, "LOAD_PRIMITIVE", messages=msgs)
                    drain_events(link)
                    tol = {s: [st["tolerance_dmm"] for st in m["steps"]] for s, m in msgs.items()}
                    res = execute(link, pid, n_steps(name), exec_id, args.step_timeout_s, tol)
                    if not res.ok:
                        link.estop()
                        print(f"{name}: {res.status}: {res.detail}; ESTOP sent", flush=True)
                        continue
                    if rs.sil is not None:
                        rs.sil.on_primitive_done(name)
                    face = next_face_after(name, face)
                    print(f"{name}: done in {res.t_end - res.t_execute:.1f} s; face {face}; pose {rs.pose()}",
                          flush=True)
                elif key.strip():
                    print(f"unknown key {key!r}", flush=True)
            except (LinkError, ValueError) as exc:
                print(f"error: {exc}", flush=True)
    print("ESTOP sent; bye", flush=True)
    return 0
