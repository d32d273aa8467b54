"""The live view's web server: the page and its script from `static/` (nothing from a CDN), the
state as Server-Sent Events at a fixed rate, and the latest camera frame.

  GET /              the page (static/index.html)
  GET /view.js       its script, /view.css its style
  GET /events        text/event-stream: a LiveState snapshot as JSON every 1/rate_hz s (12.5 Hz)
  GET /state         the same snapshot once (JSON)
  GET /frame.jpg     the latest camera frame (404 before the first)

Python's standard library serves it (http.server, one thread per client): a page for a few lab
browsers on a loopback or lab address needs no web framework.
"""
from __future__ import annotations

import json
import threading
import time
from http.server import BaseHTTPRequestHandler, ThreadingHTTPServer
from pathlib import Path
from typing import Any

from tensegrity_base.view.live_state import LiveState

STATIC = Path(__file__).resolve().parent / "static"
FILES = {"/": ("index.html", "text/html; charset=utf-8"), "/index.html": ("index.html", "text/html; charset=utf-8"),
         "/view.js": ("view.js", "text/javascript; charset=utf-8"), "/view.css": ("view.css", "text/css; charset=utf-8")}
DEFAULT_RATE_HZ = 12.5  # above the 10 Hz the view promises, with room for a busy machine


def parse_view_address(text: str | None) -> tuple[str, int]:
    """`run --view [HOST:PORT]`: loopback port 8750 by default; PORT 0 picks a free one."""
    if not text:
        return ("127.0.0.1", 8750)
    host, sep, port = text.rpartition(":")
    if not sep:
        host, port = "127.0.0.1", text
    try:
        p = int(port)
    except ValueError:
        raise ValueError(f"{text}: expected HOST:PORT or PORT (e.g. 127.0.0.1:8750)") from None
    if not 0 <= p <= 65535:
        raise ValueError(f"{text}: port {p} is not in 0..65535")
    return (host or "127.0.0.1", p)


class LiveServer:
    """Serves `state` on (host, port) from a background thread until `close()`."""

    def __init__(self, state: LiveState, host: str = "127.0.0.1", port: int = 8750,
                 rate_hz: float = DEFAULT_RATE_HZ):
        if rate_hz <= 0:
            raise ValueError("LiveServer: rate_hz must be > 0")
        self.state, self.period_s = state, 1.0 / rate_hz
        self._stop = threading.Event()
        self._streams = 0  # event streams open now
        self._streams_lock = threading.Lock()
        server = self

        class Handler(BaseHTTPRequestHandler):
            def log_message(self, format: str, *args: Any) -> None:  # noqa: A002 - quiet: the console shows progress
                pass

            def do_GET(self) -> None:  # noqa: N802 - http.server's name
                path = self.path.split("?", 1)[0]
                if path in FILES:
                    name, ctype = FILES[path]
                    self._send(200, ctype, (STATIC / name).read_bytes())
                elif path == "/state":
                    self._send(200, "application/json", json.dumps(server.state.snapshot()).encode())
                elif path == "/frame.jpg":
                    _, jpeg = server.state.latest_frame()
                    if jpeg is None:
                        self._send(404, "text/plain", b"no camera frame yet")
                    else:
                        self._send(200, "image/jpeg", jpeg)
                elif path == "/events":
                    self._events()
                else:
                    self._send(404, "text/plain", f"{path}: not here (try /)".encode())

            def _send(self, code: int, ctype: str, body: bytes) -> None:
                self.send_response(code)
                self.send_header("Content-Type", ctype)
                self.send_header("Content-Length", str(len(body)))
                self.send_header("Cache-Control", "no-store")
                self.end_headers()
                self.wfile.write(body)

            def _events(self) -> None:
                self.send_response(200)
                self.send_header("Content-Type", "text/event-stream")
                self.send_header("Cache-Control", "no-store")
                self.end_headers()
                with server._streams_lock:
                    server._streams += 1
                try:
                    next_t = time.monotonic()
                    while True:
                        stopping = server._stop.is_set()  # then this is the last one: the run's final state
                        data = json.dumps(server.state.snapshot(), separators=(",", ":"))
                        self.wfile.write(f"data: {data}\n\n".encode())
                        self.wfile.flush()
                        if stopping:
                            break
                        next_t += server.period_s
                        server._stop.wait(max(0.0, next_t - time.monotonic()))
                except (BrokenPipeError, ConnectionResetError):
                    return  # the browser went away
                finally:
                    with server._streams_lock:
                        server._streams -= 1

        self.httpd = ThreadingHTTPServer((host, port), Handler)
        self.httpd.daemon_threads = True
        self.host, self.port = self.httpd.server_address[0], self.httpd.server_address[1]
        self._thread = threading.Thread(target=self.httpd.serve_forever, name="live-view", daemon=True)
        self._thread.start()

    @property
    def url(self) -> str:
        return f"http://{self.host}:{self.port}/"

    def close(self, final_wait_s: float = 1.0) -> None:
        """Send every open stream the final state (the run's end), then stop serving."""
        self._stop.set()
        deadline = time.monotonic() + final_wait_s
        while time.monotonic() < deadline:
            with self._streams_lock:
                if self._streams == 0:
                    break
            time.sleep(0.02)
        self.httpd.shutdown()
        self.httpd.server_close()
        self._thread.join(timeout=2.0)
