"""``wmr-mj view``: the closed loop in MuJoCo's interactive viewer, at real time.

The friction patches are geoms of the scene, the reference path is drawn in orange. Keys:
space pauses, ``-`` slows down (to 1/16), ``=`` speeds up (to real time). Closing the window
ends the run there; the recording and metrics asked for are still written. Without a display
it says so in one line and exits 2.
"""

from __future__ import annotations

import argparse
import sys
from typing import Any

from ..errors import InputError
from ..experiments.cells import VALUE_DIGITS, cell
from .guard import EXIT_FAILED, EXIT_OK
from .json_text import to_json
from .outputs import check_outputs
from .overrides import add_override_args, scenario_overrides


def cmd_view(args: argparse.Namespace) -> int:
    """``wmr-mj view``: run one scenario with one controller in MuJoCo's viewer."""
    from ..control import registry
    from ..scenario import load_scenario, resolve
    from ..viz.viewer import ViewerObserver, check_display

    scenario = load_scenario(args.scenario, scenario_overrides(args, [args.scenario]))
    name = scenario.controller.kind if args.controller is None else args.controller
    registry.get(name)
    if scenario.plant.kind != "mujoco":
        raise InputError(
            f"{scenario.source}: plant.kind: view needs a MuJoCo plant, got {scenario.plant.kind!r}"
        )
    inputs = [resolve(args.scenario)[0]]
    rrd_path, metrics_path = check_outputs(
        [("--rrd", args.rrd), ("--metrics", args.metrics)], inputs
    )
    viewer = ViewerObserver(scenario, speed=args.speed, on_open=_opened)
    check_display()
    from ..sim import simulate

    try:
        run = simulate(scenario, name, observers=[viewer])
    finally:
        viewer.close()
    if viewer.closed_at is not None:
        print(f"{scenario.name} / {name}: window closed at t = {viewer.closed_at:.2f} s")
    else:
        print(f"{scenario.name} / {name}: ran to t = {scenario.duration:g} s")
    for key in ("rms_position_error_m", "max_position_error_m", "diverged"):
        print(f"  {key}  {cell(run.metrics[key], VALUE_DIGITS)}")
    if run.diverged_reason:
        print(f"  diverged: {run.diverged_reason}")
    if rrd_path is not None:
        from ..viz import write_recording

        write_recording(rrd_path, [run])
        print(f"  recording: {rrd_path}")
    if metrics_path is not None:
        from ..atomic import write_text

        payload = {"scenario": scenario.name, "controller": name, "metrics": run.metrics}
        write_text(metrics_path, to_json(payload))
        print(f"  metrics: {metrics_path}")
    return EXIT_FAILED if run.diverged_reason else EXIT_OK


def _opened() -> None:
    print(
        "viewer: window open (space pauses, - slower, = faster; close it to stop)",
        file=sys.stderr,
        flush=True,
    )


def add_view_parser(sub: Any) -> None:
    """Add the ``view`` subcommand to the CLI's subparsers."""
    p = sub.add_parser("view", help="watch a run in MuJoCo's interactive viewer at real time")
    p.add_argument("scenario", help="a scenario .toml path or a bundled scenario's name")
    p.add_argument("--controller", help="controller name (default: the scenario's)")
    add_override_args(p, "the scenario")
    p.add_argument(
        "--speed",
        type=float,
        default=1.0,
        help="simulated seconds per wall second to start with, 1/16..1 (default 1)",
    )
    p.add_argument("--rrd", help="also write the recording here (the run so far if closed early)")
    p.add_argument("--metrics", help="also write the metrics JSON here")
    p.set_defaults(func=cmd_view)
