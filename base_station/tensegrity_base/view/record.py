"""`run.mcap`: a run recorded in the format robotics tools read (Foxglove, ROS 2 tooling), written
as the run goes by foxglove-sdk's MCAP writer, and optionally served live over the Foxglove
WebSocket protocol (the same channels, so the Foxglove app shows live what the file keeps).

Topics (Foxglove well-known schemas unless said):
  /tf                 FrameTransform world -> robot at every pose the loop used (world -> robot_truth
                      too when the SIL plant's true pose is known)
  /robot/pose         PoseInFrame of every valid pose reading
  /robot/endcaps      SceneUpdate: the six end caps and three rods at that pose (the resting shape
                      of the measured face placed at the measured pose)
  /course             SceneUpdate: boundary, obstacles, goal (once, from course.json)
  /plan               SceneUpdate: each plan's poses as a line strip
  /camera/image       CompressedImage (JPEG) of the camera frames the run log was given
  /camera/caps        ImageAnnotations: the detected end caps on that image
  /struts/telemetry   JSON: every telemetry record of log.jsonl
  /struts/health      JSON: the health records
  /struts/faults      JSON: strut_fault records
  /events             JSON: every other record of log.jsonl (start, plan, execute, primitive, end ...)

Every log.jsonl record lands on exactly one JSON channel (telemetry, health, faults or events), so
a reader can check the file against the log record for record. Log times are the run's wall clock
(the start record's wall_time plus the record's `t`). Metadata records "run" (the start record's
fields) and "outcome" (the end record's) say what the run was and how it ended.

The file is flushed after every primitive: a run killed mid-way (power loss, SIGKILL) leaves an
MCAP without its summary that still holds everything up to the last primitive (mcap_read reads it).
"""
from __future__ import annotations

import json
import sys
import time
from pathlib import Path
from typing import Any

MCAP_NAME = "run.mcap"
JSON_TOPICS = {"telemetry": "/struts/telemetry", "health": "/struts/health", "strut_fault": "/struts/faults"}
EVENTS_TOPIC = "/events"
CHUNK_BYTES = 64 * 1024
RECORD_SCHEMA_NAME = "tensegrity.RunLogRecord"
# One log.jsonl line: `t` and `kind` always, the rest depends on the kind (daemon/runlog.py).
RECORD_SCHEMA = {"$schema": "https://json-schema.org/draft/2020-12/schema", "title": RECORD_SCHEMA_NAME,
                 "type": "object", "required": ["t", "kind"], "additionalProperties": True,
                 "properties": {"t": {"type": "number", "description": "s since the run started"},
                                "kind": {"type": "string"}}}


def json_topic(kind: str) -> str:
    """The JSON channel a log record of `kind` goes to."""
    return JSON_TOPICS.get(kind, EVENTS_TOPIC)


class FoxgloveRecorder:
    """RunLog observer that writes `run_dir/run.mcap` and, with `ws` (host, port), serves the same
    channels to Foxglove over WebSocket (foxglove-sdk's server)."""

    def __init__(self, run_dir: Path, ws: tuple[str, int] | None = None):
        import foxglove
        from foxglove.channels import (
            CompressedImageChannel,
            FrameTransformChannel,
            ImageAnnotationsChannel,
            PoseInFrameChannel,
            SceneUpdateChannel,
        )

        self.path = Path(run_dir) / MCAP_NAME
        self.path.parent.mkdir(parents=True, exist_ok=True)
        self.ctx = foxglove.Context()
        from foxglove.mcap import MCAPWriteOptions

        # Small chunks: a run killed mid-way (power loss, SIGKILL) loses at most the last chunk, and
        # the chunk being filled is all the writer holds in memory.
        options = MCAPWriteOptions(chunk_size=CHUNK_BYTES, compression_threads=0)
        self._writer = foxglove.open_mcap(self.path, allow_overwrite=True, context=self.ctx, writer_options=options)
        self.server = None
        if ws is not None:
            try:
                self.server = foxglove.start_server(name="tensegrity-base", host=ws[0], port=ws[1], context=self.ctx)
            except Exception as exc:  # noqa: BLE001 - the SDK raises its own error types; the recording goes on
                print(f"foxglove: cannot serve on {ws[0]}:{ws[1]} ({exc}); run.mcap is still written",
                      file=sys.stderr, flush=True)
            else:
                print(f"foxglove: ws://{ws[0]}:{self.server.port} (open it in the Foxglove app)", file=sys.stderr,
                      flush=True)
        c = self.ctx
        self.tf = FrameTransformChannel("/tf", context=c)
        self.pose = PoseInFrameChannel("/robot/pose", context=c)
        self.endcaps = SceneUpdateChannel("/robot/endcaps", context=c)
        self.course = SceneUpdateChannel("/course", context=c)
        self.plan = SceneUpdateChannel("/plan", context=c)
        self.image = CompressedImageChannel("/camera/image", context=c)
        self.caps = ImageAnnotationsChannel("/camera/caps", context=c)
        record_schema = foxglove.Schema(name=RECORD_SCHEMA_NAME, encoding="jsonschema",
                                        data=json.dumps(RECORD_SCHEMA).encode())
        self.json = {topic: foxglove.Channel(topic, message_encoding="json", schema=record_schema, context=c)
                     for topic in (*JSON_TOPICS.values(), EVENTS_TOPIC)}
        self._wall0: float | None = None
        self._closed = False

    @property
    def ws_port(self) -> int | None:
        return self.server.port if self.server is not None else None

    def _ns(self, t: float) -> int:
        wall0 = self._wall0 if self._wall0 is not None else time.time() - t
        return int(round((wall0 + t) * 1e9))

    # ------------------------------------------------------------------ RunLog observer
    def record(self, rec: dict[str, Any]) -> None:
        from tensegrity_base.view import scene

        kind = rec.get("kind")
        if kind == "start" and self._wall0 is None:
            self._wall0 = float(rec.get("wall_time", time.time()))
            self._writer.write_metadata("run", _strings(rec))
        ns = self._ns(float(rec.get("t", 0.0)))
        self.json[json_topic(kind)].log(json.dumps(rec, separators=(",", ":")).encode(), log_time=ns)
        if kind == "primitive":
            self._writer.flush()
        elif kind == "end":
            self._writer.write_metadata("outcome", _strings(rec))
        if kind == "pose" and rec.get("valid") and rec.get("pose"):
            self.pose.log(scene.pose_in_frame(ns, rec["pose"]), log_time=ns)
            if rec.get("used"):
                self.tf.log(scene.pose_transform(ns, rec["pose"]), log_time=ns)
                if rec.get("truth"):
                    self.tf.log(scene.pose_transform(ns, rec["truth"], "robot_truth"), log_time=ns)
            caps = endcaps_of(rec)
            if caps is not None:
                self.endcaps.log(scene.endcaps_scene(ns, caps), log_time=ns)
        elif kind == "plan" and rec.get("poses"):
            self.plan.log(scene.plan_scene(ns, rec["poses"], bool(rec.get("success"))), log_time=ns)

    def saved(self, name: str, data: Any) -> None:
        from tensegrity_base.view import scene

        if name == "course.json" and isinstance(data, dict):
            t = time.time() - self._wall0 if self._wall0 is not None else 0.0
            ns = self._ns(t)
            self.course.log(scene.course_scene(ns, data), log_time=ns)

    def frame(self, t: float, jpeg: bytes, meta: dict[str, Any]) -> None:
        from foxglove.messages import CircleAnnotation, Color, CompressedImage, ImageAnnotations, Point2

        from tensegrity_base.view import scene

        ns = self._ns(t)
        frame_id = f"camera{meta.get('camera', 0)}"
        self.image.log(CompressedImage(timestamp=scene.stamp(ns), frame_id=frame_id, data=jpeg, format="jpeg"),
                       log_time=ns)
        circles = [CircleAnnotation(timestamp=scene.stamp(ns), position=Point2(x=float(u), y=float(v)),
                                    diameter=14.0, thickness=2.0,
                                    outline_color=Color(r=1.0, g=1.0, b=0.0, a=1.0),
                                    fill_color=Color(r=0.0, g=0.0, b=0.0, a=0.0))
                   for u, v in (meta.get("caps_px") or []) if u is not None and v is not None]
        self.caps.log(ImageAnnotations(circles=circles), log_time=ns)

    def close(self) -> None:
        if self._closed:
            return
        self._closed = True
        try:
            self._writer.close()
        finally:
            if self.server is not None:
                self.server.stop()


def _strings(rec: dict[str, Any]) -> dict[str, str]:
    """An MCAP metadata record's key-value strings (nested values as JSON)."""
    return {str(k): v if isinstance(v, str) else json.dumps(v) for k, v in rec.items()}


def endcaps_of(rec: dict[str, Any]) -> list[list[float]] | None:
    """End caps of a pose record: its `endcaps` if the estimator logged them, else the resting shape
    of its face placed at its pose (None without a face)."""
    if rec.get("endcaps"):
        return rec["endcaps"]
    face = rec.get("face")
    if not face or not rec.get("pose"):
        return None
    from tensegrity_base.render.resting import endcaps_at_pose

    try:
        x, y, h = rec["pose"]
        return endcaps_at_pose(x, y, h, tuple(int(c) for c in str(face).split(","))).tolist()
    except (KeyError, ValueError) as exc:
        print(f"run.mcap: no end caps for face {face!r} ({exc})", file=sys.stderr)
        return None
