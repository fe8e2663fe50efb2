"""The recording's blueprint: map, robot and camera views beside a grid of time-series panels.

Per scenario (one tab each when there are several): a top-down map (a 3D view looking down,
so y points up), a 3D chase view whose origin is the first run's robot frame, the rendered
camera frames when there are any (beside the map, a tab a filmed run), and a grid of time-series
panels (:data:`~wmr_mj.viz.layout.PANELS`) overlaying the scenario's controllers. The time
panel starts collapsed on ``sim_time``.
"""

from __future__ import annotations

from collections.abc import Collection, Mapping, Sequence

import rerun.blueprint as rrb

from .layout import PANELS, TIMELINE, ScenarioGroup, camera_path, extent, series_path
from .style import MAX_LEGEND


def scenario_layout(
    group: ScenarioGroup, logged: Mapping[str, Collection[str]], cameras: Mapping[str, str]
) -> rrb.Container:
    """Lay out one scenario: map, camera and robot views beside a grid of time-series panels.

    Args:
        group: the scenario's runs.
        logged: run prefix -> series channels logged for it.
        cameras: run prefix -> camera name, for the runs with rendered frames.

    """
    root = group.root
    xmin, xmax, ymin, ymax = extent(group)
    cx, cy = 0.5 * (xmin + xmax), 0.5 * (ymin + ymax)
    span = max(xmax - xmin, ymax - ymin)
    spatial = [f"{root}/terrain/**", f"{root}/reference/**"]
    for slot in group.slots:
        spatial += [f"{slot.prefix}/path", f"{slot.prefix}/robot/**"]
    first = group.slots[0]
    robot = first.run.scenario.robot
    scale = 2.0 * (robot.b + robot.r)
    map_view = rrb.Spatial3DView(
        name="Map (top-down)",
        origin=root or "/",
        contents=spatial,
        line_grid=rrb.LineGrid3D(visible=False),
        eye_controls=rrb.EyeControls3D(
            position=(cx, cy, 1.2 * span),
            look_target=(cx, cy, 0.0),
            eye_up=(0.0, 1.0, 0.0),
        ),
    )
    # A chase camera: the view's origin is the robot's frame, so the eye rides with the robot
    # (behind and to its right, looking at the axle) and the ground moves past.
    robot_view = rrb.Spatial3DView(
        name=f"Robot ({first.label})",
        origin=f"{first.prefix}/robot",
        contents=spatial,
        line_grid=rrb.LineGrid3D(visible=False),
        eye_controls=rrb.EyeControls3D(
            position=(-1.6 * scale, -1.2 * scale, 0.9 * scale),
            look_target=(0.0, 0.0, 0.0),
            eye_up=(0.0, 0.0, 1.0),
        ),
    )
    plots: list[rrb.TimeSeriesView] = []
    for panel in PANELS:
        contents = [
            series_path(slot.prefix, c)
            for c in panel.channels
            for slot in group.slots
            if c in logged.get(slot.prefix, ())
        ]
        if not contents:
            continue
        contents += [f"{root}/robot_params/{c}" for c in panel.constants]
        # A legend covers much of a small panel: show it where it is short, and always in the
        # first panel (one line per run), which keys the run colours for the others.
        legend = not plots or len(contents) <= MAX_LEGEND
        plots.append(
            rrb.TimeSeriesView(
                name=panel.title,
                origin=root or "/",
                contents=contents,
                plot_legend=rrb.PlotLegend(visible=legend),
            )
        )
    filmed = [s for s in group.slots if s.prefix in cameras]
    if filmed:
        views = [
            rrb.Spatial2DView(
                name=f"Camera {cameras[s.prefix]} ({s.label})",
                origin=camera_path(s.prefix),
            )
            for s in filmed
        ]
        cams = views[0] if len(views) == 1 else rrb.Tabs(*views)  # one tab a filmed run
        left: rrb.Container = rrb.Vertical(
            rrb.Horizontal(map_view, cams), robot_view, row_shares=[3, 2]
        )
    else:
        left = rrb.Vertical(map_view, robot_view, row_shares=[3, 2])
    return rrb.Horizontal(
        left,
        rrb.Grid(*plots, grid_columns=2),
        column_shares=[2, 3] if not filmed else [3, 3],
        name=group.name,
    )


def build_blueprint(
    groups: Sequence[ScenarioGroup],
    logged: Mapping[str, Collection[str]],
    cameras: Mapping[str, str] | None = None,
) -> rrb.Blueprint:
    """Build the recording's blueprint: one layout per scenario (tabs when there are several).

    Args:
        groups: the plan from :func:`~wmr_mj.viz.layout.plan`.
        logged: run prefix -> the series channels logged for it (panels skip the others, and a
            panel with nothing to show is left out).
        cameras: run prefix -> camera name for runs with rendered frames (a view each).

    """
    layouts = [scenario_layout(g, logged, cameras or {}) for g in groups]
    main = layouts[0] if len(layouts) == 1 else rrb.Tabs(*layouts)
    return rrb.Blueprint(
        main,
        rrb.BlueprintPanel(state="collapsed"),
        rrb.SelectionPanel(state="collapsed"),
        rrb.TimePanel(timeline=TIMELINE, state="collapsed"),
        collapse_panels=False,
    )
