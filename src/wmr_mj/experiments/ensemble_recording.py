"""An ensemble's recording: every member's path per controller, beside the nominal run.

The nominal members (member 0) are logged as :func:`wmr_mj.viz.write_recording` logs runs,
with every channel; each other member adds only its driven path, a faint line in its
controller's colour under ``{prefix}/members/{k}``. The layout puts a map of all members'
paths beside the usual layout of the nominal runs (map, robot view, time series). Built from
the public functions of :mod:`wmr_mj.viz`.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from pathlib import Path

import numpy as np
import rerun as rr
import rerun.blueprint as rrb

from ..atomic import atomic_path
from ..viz import TIMELINE, plan
from ..viz.blueprint import scenario_layout
from ..viz.entities import series_of
from ..viz.layout import ScenarioGroup, extent
from ..viz.record import log_runs, recording_name
from ..viz.style import PATH_RADIUS, Z_LINES
from .chunk import MemberRun

MEMBER_ALPHA = 70
"""Opacity (0-255) of a member's path: faint, so that dense ensembles read as a band."""


def _members_map(group: ScenarioGroup) -> rrb.Spatial3DView:
    root = group.root
    xmin, xmax, ymin, ymax = extent(group)
    cx, cy = 0.5 * (xmin + xmax), 0.5 * (ymin + ymax)
    span = max(xmax - xmin, ymax - ymin)
    contents = [f"{root}/terrain/**", f"{root}/reference/**"]
    for slot in group.slots:
        contents += [f"{slot.prefix}/members/**", f"{slot.prefix}/path"]
    return rrb.Spatial3DView(
        name="Members' paths (top-down)",
        origin=root or "/",
        contents=contents,
        line_grid=rrb.LineGrid3D(visible=False),
        eye_controls=rrb.EyeControls3D(
            position=(cx, cy, 1.2 * span), look_target=(cx, cy, 0.0), eye_up=(0.0, 1.0, 0.0)
        ),
    )


def write_ensemble_recording(
    path: str | Path, ensembles: Mapping[str, Sequence[MemberRun]], app_id: str = "wmr_mj"
) -> None:
    """Write one scenario's ensemble to a Rerun ``.rrd`` file, atomically.

    Args:
        path: the file.
        ensembles: controller -> its members' results, member 0 first with its full run
            (``keep_nominal``) and every member with its path (``paths``), as
            :func:`~wmr_mj.experiments.comparison.run_ensembles` gives them.
        app_id: Rerun application id.

    Raises:
        ValueError: no controllers, or member 0's run or a member's path is missing.
    """
    if not ensembles:
        raise ValueError("write_ensemble_recording needs at least one controller")
    nominal = []
    for controller, members in ensembles.items():
        if not members or members[0].run is None:
            raise ValueError(f"{controller}: member 0 needs its full run (keep_nominal)")
        if any(m.path is None for m in members):
            raise ValueError(f"{controller}: every member needs its path (paths)")
        nominal.append(members[0].run)
    (group,) = plan(nominal)
    series = {s.prefix: series_of(s.run.trace) for s in group.slots}
    logged = {p: set(v) for p, v in series.items()}
    layout = rrb.Horizontal(_members_map(group), scenario_layout(group, logged, {}),
                            column_shares=[2, 5])  # fmt: skip
    blueprint = rrb.Blueprint(
        layout,
        rrb.BlueprintPanel(state="collapsed"),
        rrb.SelectionPanel(state="collapsed"),
        rrb.TimePanel(timeline=TIMELINE, state="collapsed"),
        collapse_panels=False,
    )
    with atomic_path(path) as tmp, rr.RecordingStream(app_id) as rec:
        rec.save(tmp, default_blueprint=blueprint)
        size = len(next(iter(ensembles.values())))
        rec.send_recording_name(f"{recording_name([group])} ({size} members)")
        log_runs(rec, [group], series, {})
        for slot, members in zip(group.slots, ensembles.values(), strict=True):
            color = (*slot.color, MEMBER_ALPHA)
            for m in members[1:]:
                drawn = np.asarray(m.path, dtype=np.float64)
                xy = drawn[np.isfinite(drawn).all(axis=1)]
                points = np.column_stack([xy, np.full(len(xy), Z_LINES)])
                rec.log(
                    f"{slot.prefix}/members/{m.member}",
                    rr.LineStrips3D([points], colors=[color], radii=[0.4 * PATH_RADIUS]),
                    static=True,
                )
