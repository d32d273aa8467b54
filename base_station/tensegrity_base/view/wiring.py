"""`run`'s view options turned into RunSpec fields, observers and servers (commands/run.py)."""
from __future__ import annotations

import sys
from typing import Any

from tensegrity_base.errors import InputError


class RunViews:
    """What `run --view/--foxglove/--quiet/--no-mcap/--frame-hz` adds to one run."""

    def __init__(self) -> None:
        self.live: Any = None
        self.server: Any = None

    @classmethod
    def from_args(cls, args: Any, spec: Any) -> RunViews:
        from tensegrity_base.view.live_server import parse_view_address

        views = cls()
        if args.frame_hz <= 0:
            raise InputError(f"--frame-hz {args.frame_hz}: must be a positive rate in Hz")
        spec.frame_hz = args.frame_hz
        spec.mcap = not args.no_mcap
        if args.foxglove is not None:
            if args.no_mcap:
                raise InputError("--foxglove serves the channels of run.mcap: leave out --no-mcap")
            try:
                spec.foxglove_ws = parse_view_address(args.foxglove)
            except ValueError as exc:
                raise InputError(f"--foxglove {exc}") from None
        if not args.quiet:
            from tensegrity_base.view.progress import ConsoleProgress

            spec.observers.append(ConsoleProgress())
        if args.view is not None:
            from tensegrity_base.view.live_server import LiveServer
            from tensegrity_base.view.live_state import LiveState

            try:
                host, port = parse_view_address(args.view)
            except ValueError as exc:
                raise InputError(f"--view {exc}") from None
            views.live = LiveState()
            try:
                views.server = LiveServer(views.live, host, port)
            except OSError as exc:
                raise InputError(f"--view {args.view}: cannot serve there ({exc.strerror or exc}); "
                                 "pick another port, or port 0 for any free one") from None
            spec.observers.append(views.live)
            print(f"live view: {views.server.url}", file=sys.stderr, flush=True)
        return views

    def on_started(self, ctx: dict[str, Any]) -> None:
        """RunSpec.on_started: the live view reads link age and loss from the running link."""
        if self.live is not None:
            self.live.attach_link(ctx["link"])

    def close(self) -> None:
        if self.server is not None:
            self.server.close()
