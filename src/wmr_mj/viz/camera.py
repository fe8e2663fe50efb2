"""Camera frames of a run: the MuJoCo scene rendered offscreen during the loop, encoded.

:class:`CameraObserver` is a loop observer (:mod:`wmr_mj.loop_observers`): every ``1 / fps`` s of
simulated time it renders the plant's own ``MjModel`` / ``MjData`` with
:class:`mujoco.Renderer` (EGL headless, OSMesa where EGL is missing; set ``MUJOCO_GL``
before mujoco is imported) and encodes the frame. With PyAV (the ``video`` extra) frames
become an H.264 stream (``rr.VideoStream`` samples, no B-frames, a keyframe every 2 s);
without it each frame is a JPEG (``rr.EncodedImage``, compressed by rerun-sdk's own
``Image.compress``). :class:`Footage` holds the encoded samples with their ``sim_time``;
:func:`send_footage` logs them as columns.

Cameras: ``chase`` (behind the robot, turning with its heading), ``top`` (straight down
over the reference path and the patches) or the name of a camera of the MJCF model.
"""

from __future__ import annotations

import importlib.util
import math
from collections.abc import Mapping
from dataclasses import dataclass, field
from fractions import Fraction
from typing import TYPE_CHECKING, Any

import numpy as np
import rerun as rr

from ..errors import ArgumentError
from ..gl import offscreen_ready
from .entities import time_index
from .scene import add_path, path_points

if TYPE_CHECKING:
    import mujoco

    from ..scenario import Scenario

BUILTIN = ("chase", "top")
"""Cameras defined here; any other name must be a camera of the model."""

KEYFRAME_INTERVAL_S = 2.0
"""Simulated seconds between H.264 keyframes (where a viewer can start decoding)."""


def have_video() -> bool:
    """Whether PyAV (the ``video`` extra) is importable, so frames can be H.264."""
    return importlib.util.find_spec("av") is not None


@dataclass
class Footage:
    """Encoded camera frames of one run.

    Attributes:
        camera: the camera's name.
        codec: ``"h264"`` (VideoStream samples) or ``"jpeg"`` (EncodedImage blobs).
        width: frame width, px.
        height: frame height, px.
        times: each sample's ``sim_time``, s.
        samples: each sample's encoded bytes.
        keyframes: whether each sample can be decoded on its own.
        render_s: wall time spent rendering, s.
        encode_s: wall time spent encoding, s.

    """

    camera: str
    codec: str
    width: int
    height: int
    times: list[float] = field(default_factory=list)
    samples: list[bytes] = field(default_factory=list)
    keyframes: list[bool] = field(default_factory=list)
    render_s: float = 0.0
    encode_s: float = 0.0


def log_footage_style(rec: rr.RecordingStream, path: str, footage: Footage) -> None:
    """Log what stays constant of a stream (its codec), static."""
    if footage.codec == "h264":
        rec.log(path, rr.VideoStream(codec=rr.VideoCodec.H264), static=True)


def send_footage(rec: rr.RecordingStream, path: str, footage: Footage, start: int = 0) -> None:
    """Send the samples of ``footage`` from index ``start`` on as columns at ``path``."""
    times = np.asarray(footage.times[start:], dtype=np.float64)
    if times.size == 0:
        return
    samples = footage.samples[start:]
    if footage.codec == "h264":
        columns = rr.VideoStream.columns(sample=samples, is_keyframe=footage.keyframes[start:])
    else:
        columns = rr.EncodedImage.columns(blob=samples, media_type=["image/jpeg"] * len(samples))
    rec.send_columns(path, indexes=time_index(times), columns=columns)


class _H264:
    """Frames to H.264 with PyAV: low latency (a packet per frame), no B-frames."""

    def __init__(self, width: int, height: int, fps: float) -> None:
        import av

        rate = Fraction(fps).limit_denominator(1000)
        ctx: Any = av.CodecContext.create("libx264", "w")
        ctx.width, ctx.height = width, height
        ctx.pix_fmt = "yuv420p"
        ctx.time_base = 1 / rate
        ctx.framerate = rate
        ctx.gop_size = max(1, round(KEYFRAME_INTERVAL_S * fps))
        ctx.max_b_frames = 0  # Rerun's VideoStream has no B-frame support
        ctx.options = {"tune": "zerolatency", "preset": "veryfast", "crf": "26"}
        self.ctx = ctx
        self.av = av

    def encode(self, rgb: np.ndarray | None, index: int) -> list[tuple[int, bytes, bool]]:
        """Encode frame ``index`` (None flushes); returns ``(frame index, bytes, keyframe)``."""
        frame = None
        if rgb is not None:
            frame = self.av.VideoFrame.from_ndarray(rgb, format="rgb24")
            frame.pts = index
        return [
            (int(p.pts), bytes(p), bool(p.is_keyframe))
            for p in self.ctx.encode(frame)
            if p.pts is not None
        ]


class _Jpeg:
    """Frames to JPEG with rerun-sdk's ``Image.compress`` (no extra dependency)."""

    def __init__(self, quality: int = 80) -> None:
        self.quality = quality

    def encode(self, rgb: np.ndarray | None, index: int) -> list[tuple[int, bytes, bool]]:
        """Encode frame ``index``; returns ``[(index, JPEG bytes, True)]`` (nothing to flush)."""
        if rgb is None:
            return []
        enc = rr.Image(rgb).compress(jpeg_quality=self.quality)
        if not isinstance(enc, rr.EncodedImage) or enc.blob is None:
            # compress logs and returns the raw image when it cannot encode
            raise RuntimeError("rerun-sdk could not JPEG-encode a camera frame")
        blob = enc.blob
        data = blob.as_arrow_array()[0].values.to_numpy(zero_copy_only=False)
        return [(index, data.tobytes(), True)]


def model_cameras(model: mujoco.MjModel) -> list[str]:
    """Names of the cameras defined in the model."""
    import mujoco

    out = []
    for i in range(model.ncam):
        name = mujoco.mj_id2name(model, mujoco.mjtObj.mjOBJ_CAMERA, i)
        if name:
            out.append(name)
    return out


def check_camera(name: str, scenario: Scenario, width: int, height: int, fps: float) -> None:
    """Reject a camera request before anything runs (one line naming what was expected).

    Raises:
        ArgumentError: naming ``camera``, ``camera_fps`` or ``camera_size`` (``wmr-mj``'s
            ``--camera``...): an ideal-model scenario (nothing to render), an unknown camera
            name, odd or too small a frame size, a rate that is not positive and finite, or
            no display with no offscreen backend chosen (:func:`wmr_mj.gl.offscreen_ready`).

    """
    if scenario.plant.kind != "mujoco":
        raise ArgumentError(
            "camera",
            f"needs a MuJoCo plant; {scenario.source} has plant.kind {scenario.plant.kind!r}",
        )
    if not (math.isfinite(fps) and fps > 0):
        raise ArgumentError("camera_fps", "expected a positive number of frames per s", str(fps))
    if width < 16 or height < 16 or width % 2 or height % 2:
        raise ArgumentError(
            "camera_size", "expected even sizes of 16 px or more", f"{width}x{height}"
        )
    if not offscreen_ready():
        raise ArgumentError(
            "camera",
            "no display, and MUJOCO_GL is not egl or osmesa; set MUJOCO_GL=egl (or osmesa) "
            "before mujoco is imported",
            name,
        )
    if name in BUILTIN:
        return
    from ..plants.mujoco import build_model

    names = model_cameras(build_model())
    if name not in names:
        choices = ", ".join([*BUILTIN, *names])
        raise ArgumentError("camera", f"unknown camera; expected one of {choices}", name)


class CameraObserver:
    """Render and encode the plant's scene every ``1 / fps`` s of simulated time.

    Attributes:
        every: control periods between frames.
        footage: the encoded frames so far.

    """

    def __init__(
        self,
        scenario: Scenario,
        camera: str = "chase",
        *,
        fps: float = 10.0,
        width: int = 640,
        height: int = 360,
        video: bool | None = None,
        extent: tuple[float, float, float, float] | None = None,
    ) -> None:
        """Prepare a camera (the renderer is made at the first frame, from the plant).

        Args:
            scenario: the scenario being run (its control period sets the frame spacing).
            camera: ``chase``, ``top`` or a camera of the model.
            fps: frames per second of simulated time.
            width: frame width, px (even).
            height: frame height, px (even).
            video: H.264 (True) or JPEG (False); default: H.264 when PyAV is installed.
            extent: ``(xmin, xmax, ymin, ymax)``, m, that the ``top`` camera frames.

        """
        check_camera(camera, scenario, width, height, fps)
        dt = scenario.plant.control_dt
        self.every = max(1, round(1.0 / (fps * dt)))
        self.fps = 1.0 / (self.every * dt)
        self.camera = camera
        self.width, self.height = width, height
        self.extent = extent
        use_video = have_video() if video is None else video
        self.encoder: _H264 | _Jpeg = _H264(width, height, self.fps) if use_video else _Jpeg()
        self.footage = Footage(camera, "h264" if use_video else "jpeg", width, height)
        self._frame_times: list[float] = []
        self._renderer: Any = None
        self._cam: Any = None
        self._dt = dt
        self._closed = False
        self._path: np.ndarray | None = path_points(scenario)

    def _setup(self, model: mujoco.MjModel) -> None:
        import mujoco

        model.vis.global_.offwidth = max(model.vis.global_.offwidth, self.width)
        model.vis.global_.offheight = max(model.vis.global_.offheight, self.height)
        self._renderer = mujoco.Renderer(model, self.height, self.width)
        if self.camera in BUILTIN:
            cam = mujoco.MjvCamera()
            cam.type = mujoco.mjtCamera.mjCAMERA_FREE
            if self.camera == "top" and self.extent is not None:
                xmin, xmax, ymin, ymax = self.extent
                half = 0.5 * max(xmax - xmin, (ymax - ymin) * self.width / self.height)
                fovy = math.radians(model.vis.global_.fovy)
                cam.lookat[:] = (0.5 * (xmin + xmax), 0.5 * (ymin + ymax), 0.0)
                # Fit the wider side: the vertical field covers height / width of the width.
                cam.distance = half * self.height / self.width / math.tan(0.5 * fovy) * 1.05
                cam.distance = max(cam.distance, 1.0)
                cam.elevation, cam.azimuth = -90.0, 90.0
            self._cam = cam
        else:
            self._cam = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_CAMERA, self.camera)
        self._chassis = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, "chassis")

    def frame(self, model: mujoco.MjModel, data: mujoco.MjData) -> np.ndarray:
        """Render the current state; returns an ``(height, width, 3)`` uint8 RGB image."""
        if self._renderer is None:
            self._setup(model)
        if self.camera == "chase":
            x, y, _ = data.xpos[self._chassis]
            w, _, _, z = data.xquat[self._chassis]
            yaw = 2.0 * math.atan2(z, w)  # the chassis stays level: its yaw is the heading
            self._cam.lookat[:] = (x, y, 0.15)
            self._cam.distance, self._cam.elevation = 3.0, -22.0
            self._cam.azimuth = math.degrees(yaw)
        self._renderer.update_scene(data, camera=self._cam)
        scn = self._renderer.scene
        if self._path is not None:
            add_path(scn, self._path)
        if self.camera == "top":  # a light straight along the view washes the floor out
            for i in range(scn.nlight):
                scn.lights[i].diffuse = 0.5 * np.asarray(scn.lights[i].diffuse)
        return np.asarray(self._renderer.render())

    def __call__(self, k: int, plant: Any, trace: Mapping[str, np.ndarray]) -> bool:
        """Loop hook: render and encode a frame at period ``k``; never stops the run."""
        import time

        t0 = time.perf_counter()
        rgb = self.frame(plant.model, plant.data)
        t1 = time.perf_counter()
        index = len(self._frame_times)
        self._frame_times.append(k * self._dt)
        self._add(self.encoder.encode(rgb, index))
        self.footage.render_s += t1 - t0
        self.footage.encode_s += time.perf_counter() - t1
        return False

    def _add(self, packets: list[tuple[int, bytes, bool]]) -> None:
        for index, data, key in packets:
            self.footage.times.append(self._frame_times[index])
            self.footage.samples.append(data)
            self.footage.keyframes.append(key)

    def close(self) -> Footage:
        """Flush the encoder and free the renderer (once); returns the footage."""
        if self._closed:
            return self.footage
        self._closed = True
        self._add(self.encoder.encode(None, len(self._frame_times)))
        if self._renderer is not None:
            self._renderer.close()
            self._renderer = None
        return self.footage
