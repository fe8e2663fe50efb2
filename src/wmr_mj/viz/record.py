"""Recordings of finished runs: one ``.rrd`` file (atomic), live sinks, or both at once.

:func:`write_recording` logs one or more :class:`~wmr_mj.sim.Run` objects with their
blueprint: time-varying data with ``send_columns`` on the ``sim_time`` timeline (a duration,
s), geometry and styling once as static data (entity paths: :mod:`wmr_mj.viz.layout`;
layout: :mod:`wmr_mj.viz.blueprint`). Camera frames of a run (:class:`~wmr_mj.viz.camera.
Footage`) go under its prefix.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import TYPE_CHECKING

import rerun as rr

from ..atomic import atomic_path
from .blueprint import build_blueprint
from .camera import Footage, log_footage_style, send_footage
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
from .layout import ScenarioGroup, camera_path, extent, plan
from .live import LiveSession

if TYPE_CHECKING:
    from ..sim import Run


def recording_name(groups: Sequence[ScenarioGroup]) -> str:
    """The recording's display name: each scenario with its controllers."""
    return "; ".join(f"{g.name}: " + ", ".join(s.run.controller for s in g.slots) for g in groups)


def log_runs(
    rec: rr.RecordingStream,
    groups: Sequence[ScenarioGroup],
    series: Mapping[str, Mapping[str, object]],
    footage: Mapping[str, Footage],
) -> None:
    """Log complete runs: per scenario its scene, per run its path, motion, series, frames."""
    for group in groups:
        scenario = group.slots[0].run.scenario
        longest = max(group.slots, key=lambda s: len(s.run.trace["t"])).run
        t = time_of(longest.trace)
        log_world(rec, group.root)
        log_terrain(rec, group.root, scenario.terrain, extent(group))
        log_reference_path(rec, group.root, longest.trace)
        send_target(rec, group.root, longest.trace)
        log_robot_params(rec, group.root, scenario.robot, float(t[0]), float(t[-1]))
        for slot in group.slots:
            tr = slot.run.trace
            log_path(rec, slot, tr)
            log_robot_body(rec, slot, slot.run.scenario.robot)
            send_pose(rec, slot, tr, slot.run.scenario.robot)
            send_series(rec, slot, time_of(tr), series[slot.prefix], set())  # type: ignore[arg-type]
            if slot.prefix in footage:
                path = camera_path(slot.prefix)
                log_footage_style(rec, path, footage[slot.prefix])
                send_footage(rec, path, footage[slot.prefix])


def write_recording(
    path: str | Path | None,
    runs: Sequence[Run],
    *,
    app_id: str = "wmr_mj",
    footage: Sequence[Footage | None] | None = None,
    live: LiveSession | None = None,
) -> None:
    """Write runs to one Rerun ``.rrd`` file, atomically, with an embedded blueprint.

    Args:
        path: the ``.rrd`` file to write; an older file there is replaced only once the new
            one is complete (a failure leaves it untouched). None: no file (``live`` only).
        runs: one or more runs; runs of one scenario share its terrain and reference and are
            overlaid in its panels (see :mod:`wmr_mj.viz.layout` for the entity paths).
        app_id: Rerun application id of the recording.
        footage: camera frames for each run (None where a run has none), in ``runs``' order.
        live: also log the same runs into this live stream (a viewer or server; the
            session stays open).

    Raises:
        ValueError: ``runs`` is empty, a run's trace has no samples, or ``footage`` does not
            match ``runs``.

    """
    groups = plan(runs)
    if footage is not None and len(footage) != len(runs):
        raise ValueError(f"footage for {len(footage)} runs, expected {len(runs)}")
    slots = [s for g in groups for s in g.slots]
    by_run = {id(r): f for r, f in zip(runs, footage or [None] * len(runs), strict=True)}
    frames = {s.prefix: f for s in slots if (f := by_run[id(s.run)]) is not None}
    series = {s.prefix: series_of(s.run.trace) for s in slots}
    cameras = {p: f.camera for p, f in frames.items()}
    blueprint = build_blueprint(groups, {p: set(v) for p, v in series.items()}, cameras)
    if live is not None:
        live.rec.send_blueprint(blueprint)
        live.rec.send_recording_name(recording_name(groups))
        log_runs(live.rec, groups, series, frames)
    if path is None:
        return
    with atomic_path(path) as tmp, rr.RecordingStream(app_id) as rec:
        rec.save(tmp, default_blueprint=blueprint)
        rec.send_recording_name(recording_name(groups))
        log_runs(rec, groups, series, frames)
