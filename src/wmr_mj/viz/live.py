"""Live streaming to a Rerun viewer or server, the way Rerun's own examples do it.

:class:`LiveOptions` are the examples' flags: ``spawn`` a native viewer, ``connect`` to a
running viewer or gRPC server by URL, ``serve_web`` (host a gRPC server on 127.0.0.1 and the
web viewer). :class:`LiveSession` is one open recording stream with those sinks.
:class:`LiveObserver` is a loop observer (:mod:`wmr_mj.loop_observers`) that sends the run in
blocks of ``block_s`` simulated seconds as columns (``send_columns``), never a log call per
step, and at most every ``min_wall_s`` wall seconds: the static scene and the blueprint
first, then each new block of the trace (the channels the panels show), the moving robot,
the driven path so far and any new camera frames.
"""

from __future__ import annotations

import math
import shutil
import sys
import time
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np
import rerun as rr

from .blueprint import build_blueprint
from .entities import (
    log_path,
    log_reference_path,
    log_robot_body,
    log_robot_params,
    log_terrain,
    log_world,
    send_pose,
    send_series,
    send_target,
    series_of,
    time_of,
)
from .layout import PANELS, RunSlot, ScenarioGroup, camera_path, extent, plan
from .scene import reference_trace

if TYPE_CHECKING:
    from ..scenario import Scenario
    from ..sim import Run
    from .camera import CameraObserver

SPAWN_PORT = 9876
"""gRPC port of a spawned viewer (Rerun's default)."""
GRPC_PORT = 9877
"""gRPC port of the server ``serve_web`` hosts (beside a spawned viewer's)."""
WEB_PORT = 9090
"""HTTP port of the web viewer (Rerun's default)."""

BLOCK_S = 0.25
"""Simulated seconds of a live block (at least)."""

MIN_WALL_S = 0.5
"""Wall seconds between two sends (at least): a run much faster than real time would
otherwise pay a send (some 25 ``send_columns`` calls, about 0.4 ms each) for every block,
hundreds a second, more than anyone can watch; a block due sooner goes with the next one."""

LIVE_CHANNELS = frozenset(c for p in PANELS for c in p.channels)
"""The series a live stream sends: those its panels show (the file keeps every channel)."""

PATH_EVERY = 10
"""Live path: every how many samples a point (the file keeps every sample)."""


@dataclass(frozen=True)
class LiveOptions:
    """Where a live stream goes (any combination; none of them means no live stream).

    Attributes:
        spawn: start a native Rerun viewer and stream to it.
        connect: URL of a running viewer or gRPC server (``rerun+http://HOST:PORT/proxy``).
        serve_web: host a gRPC server on 127.0.0.1 and serve the web viewer for it.
        port: the spawned viewer's gRPC port (None: :data:`SPAWN_PORT`).
        grpc_port: the gRPC server's port for ``serve_web`` (None: :data:`GRPC_PORT`).
        web_port: the web viewer's HTTP port for ``serve_web`` (None: :data:`WEB_PORT`).

    """

    spawn: bool = False
    connect: str | None = None
    serve_web: bool = False
    port: int | None = None
    grpc_port: int | None = None
    web_port: int | None = None

    @property
    def enabled(self) -> bool:
        """Whether any live sink is asked for."""
        return self.spawn or self.connect is not None or self.serve_web


def _rerun_executable() -> str | None:
    """The ``rerun`` CLI of this environment (beside the interpreter), else the one on PATH."""
    here = Path(sys.executable).with_name("rerun")
    return str(here) if here.exists() else shutil.which("rerun")


class LiveSession:
    """One live recording stream with the sinks of :class:`LiveOptions`.

    Attributes:
        rec: the stream.
        web_url: the web viewer's address when serving it, else None.

    """

    def __init__(self, options: LiveOptions, app_id: str = "wmr_mj") -> None:
        """Open the sinks (a spawned viewer starts now); nothing is logged yet."""
        if not options.enabled:
            raise ValueError("LiveSession needs spawn, connect or serve_web")
        self.options = options
        self.rec = rr.RecordingStream(app_id)
        self.web_url: str | None = None
        sinks: list[Any] = []
        if options.spawn:
            port = options.port or SPAWN_PORT
            rr.spawn(
                port=port, connect=False, executable_path=_rerun_executable(), recording=self.rec
            )
            sinks.append(rr.GrpcSink(f"rerun+http://127.0.0.1:{port}/proxy"))
        if options.connect is not None:
            sinks.append(rr.GrpcSink(options.connect))
        server = None
        if options.serve_web:
            server = rr.GrpcServerSink(bind_ip="127.0.0.1", port=options.grpc_port or GRPC_PORT)
            sinks.append(server)
        self.rec.set_sinks(*sinks)
        if server is not None:
            web_port = options.web_port or WEB_PORT
            rr.serve_web_viewer(web_port=web_port, open_browser=False, connect_to=server.uri)
            self.web_url = f"http://127.0.0.1:{web_port}/?url={server.uri}"

    def wait(self) -> None:
        """Keep serving the web viewer until Ctrl-C (no-op unless ``serve_web``)."""
        if self.web_url is None:
            return
        print(f"serving the web viewer at {self.web_url} (Ctrl-C to stop)", file=sys.stderr)
        try:
            while True:
                time.sleep(1.0)
        except KeyboardInterrupt:
            pass

    def close(self) -> None:
        """Flush what is queued and close every sink.

        A viewer that went away (closed by its user, or a spawned one that could not start)
        is not an error of the run, whose outputs are written: one line on stderr says so.
        """
        try:
            self.rec.flush(timeout_sec=10.0)
            self.rec.disconnect()
        except RuntimeError as exc:
            first = str(exc).splitlines()[0] if str(exc) else type(exc).__name__
            print(f"wmr-mj: warning: the live stream was cut: {first}", file=sys.stderr)


class LiveObserver:
    """Stream one run into a :class:`LiveSession` as it goes, in blocks of columns.

    Attributes:
        every: control periods a block.
        send_s: wall time spent sending, s (the streaming cost).

    """

    def __init__(
        self,
        session: LiveSession,
        scenario: Scenario,
        controller: str,
        *,
        block_s: float = BLOCK_S,
        min_wall_s: float = MIN_WALL_S,
        camera: CameraObserver | None = None,
        layout: tuple[ScenarioGroup, RunSlot] | None = None,
    ) -> None:
        """Log the static scene and the blueprint now; blocks follow from the loop.

        Args:
            session: the open live stream.
            scenario: the scenario being run.
            controller: the controller's name (the run's prefix).
            block_s: simulated seconds between the loop's calls.
            min_wall_s: wall seconds between two sends (0: send at every call).
            camera: a camera observer whose new frames each send carries.
            layout: the run's scenario group and slot in a recording of several runs whose
                blueprint and scenes are logged already (:func:`live_observers`); None: the
                run alone, its blueprint and scene logged now.

        """
        from ..sim import Run

        t0 = time.perf_counter()
        self.rec = session.rec
        self.every = max(1, round(block_s / scenario.plant.control_dt))
        self.min_wall_s = min_wall_s
        self.sends = 0
        self._last = -math.inf
        self.camera = camera
        self.scenario = scenario
        if layout is None:
            (group,) = plan([Run(scenario, controller, reference_trace(scenario))])
            cameras = {group.slots[0].prefix: camera.camera} if camera is not None else {}
            self.rec.send_blueprint(
                build_blueprint([group], {group.slots[0].prefix: LIVE_CHANNELS}, cameras)
            )
            self.rec.send_recording_name(f"{scenario.name}: {controller} (live)")
            log_scene(self.rec, group)
            self.slot = group.slots[0]
        else:
            group, self.slot = layout
        self.root = group.root
        self.target = self.slot is group.slots[0]  # one run of a scenario sends its target
        log_robot_body(self.rec, self.slot, scenario.robot)
        if camera is not None:
            from .camera import log_footage_style

            log_footage_style(self.rec, camera_path(self.slot.prefix), camera.footage)
        self.sent = 0
        self.frames_sent = 0
        self.styled: set[str] = set()
        self.send_s = time.perf_counter() - t0

    def _send(self, trace: Mapping[str, np.ndarray]) -> None:
        t0 = self._last = time.perf_counter()
        self.sends += 1
        n = len(trace["t"])
        if n > self.sent:
            start = self.sent
            if self.target:
                send_target(self.rec, self.root, trace, start)
            send_pose(self.rec, self.slot, trace, self.scenario.robot, start)
            shown = {c: v for c, v in series_of(trace).items() if c in LIVE_CHANNELS}
            send_series(self.rec, self.slot, time_of(trace), shown, self.styled, start)
            log_path(self.rec, self.slot, trace, PATH_EVERY)
            self.sent = n
        if self.camera is not None:
            from .camera import send_footage

            footage = self.camera.footage
            send_footage(self.rec, camera_path(self.slot.prefix), footage, self.frames_sent)
            self.frames_sent = len(footage.samples)
        self.send_s += time.perf_counter() - t0

    def __call__(self, k: int, plant: Any, trace: Mapping[str, np.ndarray]) -> bool:
        """Loop hook: send the samples taken since the last send; never stops the run."""
        if time.perf_counter() - self._last >= self.min_wall_s:
            self._send(trace)
        return False

    def finish(self, run: Run) -> None:
        """Send what the last block left: the trace's end, the whole path, the last frames."""
        self._send(run.trace)
        t0 = time.perf_counter()
        log_path(self.rec, self.slot, run.trace)
        self.send_s += time.perf_counter() - t0


def log_scene(rec: rr.RecordingStream, group: ScenarioGroup) -> None:
    """A scenario's static scene: world frame, terrain, reference path, robot parameters."""
    scenario = group.slots[0].run.scenario
    log_world(rec, group.root)
    log_terrain(rec, group.root, scenario.terrain, extent(group))
    log_reference_path(rec, group.root, group.slots[0].run.trace)
    log_robot_params(rec, group.root, scenario.robot, 0.0, scenario.duration)


def live_observers(
    session: LiveSession,
    runs: Sequence[tuple[Scenario, str]],
    *,
    block_s: float = BLOCK_S,
    min_wall_s: float = MIN_WALL_S,
) -> list[LiveObserver]:
    """Observers streaming several runs into one session at once, one a run, as they go.

    One blueprint for all; runs of one scenario share its scene and are overlaid in its
    panels, each under its prefix (as :func:`wmr_mj.viz.write_recording` lays them out).

    Args:
        session: the open live stream.
        runs: ``(scenario, controller)`` of each run.
        block_s: simulated seconds between the loop's calls.
        min_wall_s: wall seconds between two sends of one run.
    """
    from ..sim import Run

    skeletons = [Run(s, c, reference_trace(s)) for s, c in runs]
    groups = plan(skeletons)
    shown = {slot.prefix: LIVE_CHANNELS for g in groups for slot in g.slots}
    session.rec.send_blueprint(build_blueprint(groups, shown, {}))
    name = "; ".join(f"{g.name}: " + ", ".join(s.run.controller for s in g.slots) for g in groups)
    session.rec.send_recording_name(f"{name} (live)")
    where: dict[int, tuple[ScenarioGroup, RunSlot]] = {}
    for group in groups:
        log_scene(session.rec, group)
        for slot in group.slots:
            where[id(slot.run)] = (group, slot)
    return [
        LiveObserver(
            session, s, c, block_s=block_s, min_wall_s=min_wall_s, layout=where[id(skeleton)]
        )
        for (s, c), skeleton in zip(runs, skeletons, strict=True)
    ]
