"""Frames folders: reader (ours and the authors' recording layout) and writer.

Our layout: `camera.json`; `color/NNNNNN.png` (8-bit, 3 channels, ordinary PNG colour order);
`depth/NNNNNN.png` (16-bit, 1 channel, camera depth units, 0 = no reading); optional
`strain/NNNNNN.json` (`{"version": 1, "lengths_mm": [9 numbers], "timestamp_s": t}`; version and
timestamp optional) and `truth/NNNNNN.json` (`{"version": 1, "endcaps_m": 6 x 3, ...}`).
The authors' layout: `color/`, `depth/` and `data/NNNN.json` whose `sensors` give the nine tendon
lengths in mm (a list, or an object keyed "0".."8" whose values are numbers or objects with a
`length` field); no camera.json, so the camera file comes from the command line.
"""
from __future__ import annotations

import json
import math
from collections.abc import Iterator
from dataclasses import dataclass
from pathlib import Path

import cv2
import numpy as np

from tensegrity_base.camera.model import CameraModel, load_camera, save_camera
from tensegrity_base.errors import InputError

SIDE_FILE_VERSION = 1
NOMINAL_RATE_HZ = 30.0
DEPTH_SCALE_TOLERANCE = 0.25


@dataclass
class Frame:
    """One frame: index, timestamp (s), rgb (H, W, 3) uint8, depth (H, W) uint16, strain_mm (9,) or
    None, truth_endcaps_m (6, 3) or None. stamped is False when timestamp_s is only index / 30
    (no capture stamp recorded): such frames are independent of each other."""

    index: int
    timestamp_s: float
    rgb: np.ndarray
    depth: np.ndarray
    strain_mm: np.ndarray | None = None
    truth_endcaps_m: np.ndarray | None = None
    stamped: bool = True  # False: the folder gave no capture time and timestamp_s is index / 30


def _read_json(path: Path) -> dict:
    try:
        data = json.loads(path.read_text())
    except json.JSONDecodeError as exc:
        raise InputError(f"{path}: not valid JSON ({exc})") from exc
    if not isinstance(data, dict):
        raise InputError(f"{path}: expected a JSON object")
    version = data.get("version", SIDE_FILE_VERSION)
    if version != SIDE_FILE_VERSION:
        raise InputError(f"{path}: field 'version' is {version!r}, this reader knows {SIDE_FILE_VERSION}")
    return data


def _nine_lengths(values: object, path: Path, field_name: str) -> np.ndarray:
    if isinstance(values, dict):
        try:
            items = sorted(values.items(), key=lambda kv: int(kv[0]))
        except ValueError as exc:
            raise InputError(f"{path}: field '{field_name}' keys must be tendon numbers 0..8") from exc
        values = [v.get("length", v.get("length_mm")) if isinstance(v, dict) else v for _, v in items]
    if not isinstance(values, list) or len(values) != 9:
        raise InputError(f"{path}: field '{field_name}' must hold 9 tendon lengths in mm")
    try:
        arr = np.array([np.nan if v is None else float(v) for v in values])
    except (TypeError, ValueError) as exc:
        raise InputError(f"{path}: field '{field_name}' must hold numbers") from exc
    return arr


def _stamp(data: dict, stamp: float, stamped: bool) -> tuple[float, bool]:
    """A side file's capture stamp ('timestamp_s', or the authors' 'time'), if it has one."""
    value = data.get("timestamp_s", data.get("time"))
    if isinstance(value, (int, float)) and not isinstance(value, bool) and math.isfinite(value):
        return float(value), True
    return stamp, stamped


class FramesFolder:
    """Read a frames folder. `camera` defaults to FOLDER/camera.json."""

    def __init__(self, folder: Path | str, camera: CameraModel | Path | str | None = None):
        self.folder = Path(folder)
        if not self.folder.is_dir():
            raise InputError(f"{self.folder}: frames folder not found")
        for sub in ("color", "depth"):
            if not (self.folder / sub).is_dir():
                raise InputError(f"{self.folder}: missing '{sub}/' folder")
        if camera is None:
            camera = self.folder / "camera.json"
        self.camera = camera if isinstance(camera, CameraModel) else load_camera(camera)
        self.authors_layout = (self.folder / "data").is_dir() and not (self.folder / "strain").is_dir()
        self._colour = {int(p.stem): p for p in (self.folder / "color").glob("*.png") if p.stem.isdigit()}
        self._depth = {int(p.stem): p for p in (self.folder / "depth").glob("*.png") if p.stem.isdigit()}
        if not self._colour:
            raise InputError(f"{self.folder / 'color'}: no NNNNNN.png colour images")
        missing = sorted(set(self._colour) - set(self._depth))
        if missing:
            raise InputError(f"{self.folder / 'depth'}: no depth image for frame(s) {missing[:5]}")
        self.indices = sorted(self._colour)
        self._scale_checked = False
        self._sides: dict[str, dict[int, Path]] = {}

    def __len__(self) -> int:
        return len(self.indices)

    def _side(self, sub: str, index: int) -> Path | None:
        if sub not in self._sides:
            folder = self.folder / sub
            found = folder.glob("*.json") if folder.is_dir() else ()
            self._sides[sub] = {int(p.stem): p for p in found if p.stem.isdigit()}
        return self._sides[sub].get(index)

    def read(self, index: int) -> Frame:
        """Read frame `index`; raises InputError naming the file at fault."""
        cpath, dpath = self._colour[index], self._depth[index]
        bgr = cv2.imread(str(cpath), cv2.IMREAD_UNCHANGED)
        if bgr is None or bgr.dtype != np.uint8 or bgr.ndim != 3 or bgr.shape[2] != 3:
            raise InputError(f"{cpath}: expected an 8-bit 3-channel PNG")
        depth = cv2.imread(str(dpath), cv2.IMREAD_UNCHANGED)
        if depth is None or depth.dtype != np.uint16 or depth.ndim != 2:
            what = "unreadable" if depth is None else f"{depth.dtype} with shape {depth.shape}"
            raise InputError(f"{dpath}: expected a 16-bit single-channel PNG, got {what}")
        cam = self.camera
        for path, img in ((cpath, bgr), (dpath, depth)):
            if img.shape[:2] != (cam.height, cam.width):
                raise InputError(f"{path}: image is {img.shape[1]}x{img.shape[0]} but the camera file says "
                                 f"{cam.width}x{cam.height}")
        if not np.any(depth):
            raise InputError(f"{dpath}: all-zero depth image (no depth readings)")
        if not self._scale_checked:
            check_depth_scale(cam, depth, dpath)
            self._scale_checked = True
        stamp, stamped = index / NOMINAL_RATE_HZ, False
        strain = None
        spath = self._side("data" if self.authors_layout else "strain", index)
        if spath is not None:
            data = _read_json(spath)
            key = "sensors" if self.authors_layout else "lengths_mm"
            if key not in data:
                raise InputError(f"{spath}: missing field '{key}'")
            strain = _nine_lengths(data[key], spath, key)
            stamp, stamped = _stamp(data, stamp, stamped)
        truth = None
        tpath = self._side("truth", index)
        if tpath is not None:
            data = _read_json(tpath)
            truth = np.asarray(data.get("endcaps_m"), dtype=float)
            if truth.shape != (6, 3):
                raise InputError(f"{tpath}: field 'endcaps_m' must be 6 x 3")
            if not stamped:
                stamp, stamped = _stamp(data, stamp, stamped)
        return Frame(index, stamp, cv2.cvtColor(bgr, cv2.COLOR_BGR2RGB), depth, strain, truth, stamped)

    def __iter__(self) -> Iterator[Frame]:
        for i in self.indices:
            yield self.read(i)


def check_depth_scale(camera: CameraModel, depth: np.ndarray, where: Path | str = "depth") -> None:
    """Refuse a depth image whose floor distance disagrees with camera.json (a wrong depth_scale).

    The floor depth that T_world_camera predicts is compared with the measured median depth over the
    image; the robot and obstacles are small, so the median is floor. Raises InputError.
    """
    h, w = depth.shape
    ys, xs = np.mgrid[h // 8:h - h // 8:8, w // 8:w - w // 8:8]
    ray = np.stack([(xs - camera.cx) / camera.fx, (ys - camera.cy) / camera.fy, np.ones_like(xs, float)], -1)
    T = np.asarray(camera.T_world_camera)
    dz = (ray @ T[:3, :3].T)[..., 2]
    with np.errstate(divide="ignore", invalid="ignore"):
        expected = np.where(dz < 0, -T[2, 3] / dz, np.nan)
    measured = depth[ys, xs].astype(float) / camera.depth_scale
    ok = (measured > 0) & np.isfinite(expected)
    if ok.sum() < 20:
        return
    ratio = float(np.median(measured[ok] / expected[ok]))
    if not math.isfinite(ratio) or abs(ratio - 1.0) > DEPTH_SCALE_TOLERANCE:
        raise InputError(f"{where}: the floor reads {ratio:.2f} x further than camera.json predicts; "
                         f"field 'depth_scale' ({camera.depth_scale:g}) looks wrong "
                         f"(about {camera.depth_scale * ratio:.0f} would fit)")


class FramesWriter:
    """Write a frames folder (our layout): camera.json, color/, depth/, strain/, truth/."""

    def __init__(self, folder: Path | str, camera: CameraModel):
        self.folder = Path(folder)
        for sub in ("color", "depth", "strain", "truth"):
            (self.folder / sub).mkdir(parents=True, exist_ok=True)
        save_camera(camera, self.folder / "camera.json")
        self.camera = camera

    def write(self, index: int, rgb: np.ndarray, depth: np.ndarray, strain_mm: np.ndarray | None = None,
              truth_endcaps_m: np.ndarray | None = None, timestamp_s: float | None = None, **truth_extra) -> None:
        """Write frame `index` (rgb uint8 RGB order, depth uint16). timestamp_s: the capture time,
        written to the side files; leave it None for frames that are not a sequence (a reader then
        treats them as independent)."""
        name = f"{index:06d}"
        if depth.dtype != np.uint16 or rgb.dtype != np.uint8:
            raise ValueError("FramesWriter.write: rgb must be uint8 and depth uint16")
        cv2.imwrite(str(self.folder / "color" / f"{name}.png"), cv2.cvtColor(rgb, cv2.COLOR_RGB2BGR))
        cv2.imwrite(str(self.folder / "depth" / f"{name}.png"), depth)
        stamp = {} if timestamp_s is None else {"timestamp_s": float(timestamp_s)}
        if strain_mm is not None:
            doc = {"version": SIDE_FILE_VERSION, "lengths_mm": [round(float(v), 3) for v in strain_mm], **stamp}
            (self.folder / "strain" / f"{name}.json").write_text(json.dumps(doc) + "\n")
        if truth_endcaps_m is not None:
            doc = {"version": SIDE_FILE_VERSION, "endcaps_m": np.asarray(truth_endcaps_m).round(6).tolist(),
                   **stamp, **truth_extra}
            (self.folder / "truth" / f"{name}.json").write_text(json.dumps(doc) + "\n")
