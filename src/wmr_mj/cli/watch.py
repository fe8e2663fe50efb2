"""The viewing flags of ``run`` and ``compare``: live streaming to Rerun and camera frames.

``--spawn`` (a native Rerun viewer), ``--connect [URL]`` (a running viewer or gRPC server),
``--serve-web`` (the web viewer, served from 127.0.0.1 until Ctrl-C), any of them with
``--rrd``; ``run`` also takes ``--camera chase|top|NAME`` (MuJoCo frames rendered offscreen
into the recording, ``--camera-fps``, ``--camera-size``). Everything is checked before the
run starts.
"""

from __future__ import annotations

import argparse
import re
import socket
import sys
from collections.abc import Iterator, Mapping, Sequence
from contextlib import contextmanager
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any

from ..errors import InputError
from ..gl import no_display

if TYPE_CHECKING:
    from ..scenario import Scenario
    from ..sim import Run
    from ..viz.camera import CameraObserver, Footage
    from ..viz.live import LiveObserver, LiveOptions, LiveSession

DEFAULT_URL = "rerun+http://127.0.0.1:9876/proxy"
_URL = re.compile(r"^(rerun|rerun\+http|rerun\+https)://[^/\s]+/proxy$")
_SIZE = re.compile(r"^(\d+)x(\d+)$")


def add_watch_args(parser: argparse.ArgumentParser, *, camera: bool) -> None:
    """Add the live-streaming flags (and, with ``camera``, the camera flags) to ``parser``."""
    g = parser.add_argument_group("watching (live Rerun streaming; combinable with --rrd)")
    g.add_argument(
        "--spawn", action="store_true", help="open a Rerun viewer and stream to it as it runs"
    )
    g.add_argument(
        "--connect",
        nargs="?",
        const=DEFAULT_URL,
        metavar="URL",
        help=f"stream to a running Rerun viewer or gRPC server (default URL: {DEFAULT_URL})",
    )
    g.add_argument(
        "--serve-web",
        action="store_true",
        help="serve the web viewer from 127.0.0.1 (gRPC 9877, web 9090) until Ctrl-C",
    )
    if camera:
        g.add_argument(
            "--camera",
            metavar="chase|top|NAME",
            help="render MuJoCo frames into the recording: chase, top or a model camera",
        )
        g.add_argument(
            "--camera-fps",
            type=float,
            default=10.0,
            metavar="FPS",
            help="frames per second of simulated time (default 10)",
        )
        g.add_argument(
            "--camera-size",
            default="640x360",
            metavar="WxH",
            help="frame size in pixels, even numbers (default 640x360)",
        )


def live_options(args: argparse.Namespace) -> LiveOptions | None:
    """The checked live-streaming request of ``args``, or None for no live stream.

    Raises:
        InputError: ``--connect`` with something other than ``rerun+http://HOST:PORT/proxy``.

    """
    from ..viz.live import LiveOptions

    url = getattr(args, "connect", None)
    if url is not None:
        if not _URL.match(url):
            raise InputError(
                f"--connect {url}: expected a Rerun URL such as {DEFAULT_URL} (scheme rerun, "
                "rerun+http or rerun+https, path /proxy)"
            )
        _check_listening(url)
    if getattr(args, "spawn", False) and no_display():
        raise InputError(
            "--spawn: no display to open a Rerun viewer on (DISPLAY is not set); "
            "use --serve-web or --connect URL"
        )
    options = LiveOptions(
        spawn=bool(getattr(args, "spawn", False)),
        connect=url,
        serve_web=bool(getattr(args, "serve_web", False)),
    )
    return options if options.enabled else None


def _check_listening(url: str) -> None:
    """Refuse a ``--connect`` URL where nothing accepts a connection (checked before the run)."""
    hostport = url.split("://", 1)[1].split("/", 1)[0]
    host, _, port_text = hostport.rpartition(":")
    default = 443 if url.startswith("rerun+https") else 9876
    host, port = (host, int(port_text)) if port_text.isdigit() else (hostport, default)
    try:
        with socket.create_connection((host.strip("[]"), port), timeout=3.0):
            pass
    except OSError as exc:
        why = exc.strerror or str(exc)
        raise InputError(
            f"--connect {url}: nothing accepts connections at {host}:{port} ({why}); start a "
            "viewer first (rerun) or a server (rerun --serve-grpc)"
        ) from None


@dataclass(frozen=True)
class CameraRequest:
    """A checked ``--camera`` request: name, frames per simulated second, size in px."""

    name: str
    fps: float
    width: int
    height: int


def camera_request(args: argparse.Namespace, scenario: Scenario) -> CameraRequest | None:
    """The checked ``--camera`` request of ``args`` for ``scenario``, or None.

    Raises:
        InputError: a bad size, rate or camera name, or a scenario with nothing to render.

    """
    name = getattr(args, "camera", None)
    if name is None:
        return None
    from ..viz.camera import check_camera

    m = _SIZE.match(args.camera_size)
    if m is None:
        raise InputError(f"--camera-size {args.camera_size}: expected WIDTHxHEIGHT, e.g. 640x360")
    width, height = int(m.group(1)), int(m.group(2))
    check_camera(name, scenario, width, height, args.camera_fps)
    return CameraRequest(name, args.camera_fps, width, height)


@dataclass
class Watching:
    """The observers of one run and what they leave: footage, streaming cost, a web server.

    Attributes:
        observers: the loop observers (camera first, so a block carries its frames).
        camera: the camera observer, if any.
        live: the live-stream observer, if any.
        session: the live session, if any.

    """

    observers: list[Any] = field(default_factory=list)
    camera: CameraObserver | None = None
    live: LiveObserver | None = None
    session: LiveSession | None = None

    def finish(self, run: Run) -> Footage | None:
        """After the loop: flush the encoder, send the last block; returns the footage."""
        footage = self.camera.close() if self.camera is not None else None
        if self.live is not None:
            self.live.finish(run)
        return footage

    def report(self, run: Run) -> None:
        """Print what watching cost; with ``--serve-web``, then serve until Ctrl-C.

        The cost: streaming's share of the run's wall time, rendering and encoding a frame.
        """
        wall = float(run.metrics.get("wall_time_s", float("nan")))
        if self.live is not None:
            share = 100.0 * self.live.send_s / wall if wall > 0 else float("nan")
            print(
                f"  live: {self.live.sends} sends, {self.live.send_s:.3f} s "
                f"({share:.1f} % of the run's {wall:.2f} s)"
            )
        if self.camera is not None:
            f = self.camera.footage
            n = max(1, len(f.times))
            size = sum(len(s) for s in f.samples)
            print(
                f"  camera {f.camera}: {len(f.times)} frames {f.width}x{f.height} {f.codec}, "
                f"{1e3 * f.render_s / n:.0f} ms rendering + {1e3 * f.encode_s / n:.0f} ms "
                f"encoding a frame, {size / 1e6:.2f} MB"
            )
        if self.session is not None and self.session.web_url is not None:
            self.session.wait()


def make_camera(camera: CameraRequest, scenario: Scenario, controller: str) -> CameraObserver:
    """The camera observer of a request; ``top`` frames the reference path and patches."""
    from ..sim import Run
    from ..viz.camera import CameraObserver
    from ..viz.layout import extent, plan
    from ..viz.scene import reference_trace

    (group,) = plan([Run(scenario, controller, reference_trace(scenario))])
    return CameraObserver(
        scenario,
        camera.name,
        fps=camera.fps,
        width=camera.width,
        height=camera.height,
        extent=extent(group),
    )


def film(camera: CameraRequest | None, runs: Sequence[Run]) -> dict[int, Footage]:
    """``compare --camera``: frames of finished runs, keyed by ``id(run)``.

    The runs ran in worker processes, where nothing renders; each is run once more here with
    the camera. The loop is deterministic, so it is the same run: checked sample by sample.

    Raises:
        RuntimeError: a run again gave another trace (a bug: the frames would not match).

    """
    if camera is None:
        return {}
    import numpy as np

    from ..sim import simulate

    out: dict[int, Footage] = {}
    for run in runs:
        cam = make_camera(camera, run.scenario, run.controller)
        again = simulate(run.scenario, run.controller, observers=[cam])
        for c, v in run.trace.items():
            if not np.array_equal(v, again.trace[c], equal_nan=True):
                raise RuntimeError(f"{run.scenario.name}/{run.controller}: re-run differs in {c}")
        out[id(run)] = cam.close()
    return out


@contextmanager
def watching(
    live: LiveOptions | None,
    camera: CameraRequest | None,
    scenario: Scenario,
    controller: str,
) -> Iterator[Watching]:
    """Open the live session and the camera for one run; close the session at the end."""
    w = Watching()
    if camera is not None:
        from ..sim import Run
        from ..viz.camera import CameraObserver
        from ..viz.layout import extent, plan
        from ..viz.scene import reference_trace

        (group,) = plan([Run(scenario, controller, reference_trace(scenario))])
        w.camera = CameraObserver(
            scenario,
            camera.name,
            fps=camera.fps,
            width=camera.width,
            height=camera.height,
            extent=extent(group),
        )
        w.observers.append(w.camera)
    try:
        if live is not None:
            from ..viz.live import LiveObserver, LiveSession

            w.session = LiveSession(live)
            w.live = LiveObserver(w.session, scenario, controller, camera=w.camera)
            w.observers.append(w.live)
        yield w
    finally:
        if w.camera is not None:
            w.camera.close()
        if w.session is not None:
            w.session.close()


def stream_runs(
    live: LiveOptions | None, runs: list[Run], footage: Mapping[int, Footage] | None = None
) -> None:
    """``compare``: stream finished runs, each controller under its prefix; serve if asked.

    Args:
        live: where to stream (None: nothing).
        runs: the runs.
        footage: camera frames by ``id(run)`` (from :func:`film`).

    """
    if live is None or not runs:
        return
    from ..viz.live import LiveSession
    from ..viz.record import write_recording

    session = LiveSession(live)
    frames = [(footage or {}).get(id(r)) for r in runs]
    try:
        write_recording(None, runs, live=session, footage=frames)
        print(f"live: {len(runs)} runs streamed", file=sys.stderr)
        session.wait()
    finally:
        session.close()
