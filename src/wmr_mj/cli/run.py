"""``wmr-mj run``: one scenario, one controller; a recording and a metrics file."""

from __future__ import annotations

import argparse
from typing import Any

from ..errors import InputError
from ..experiments.cells import VALUE_DIGITS, cell
from .guard import EXIT_FAILED, EXIT_OK
from .json_text import to_json
from .outputs import check_bag, check_folder, check_outputs
from .overrides import add_override_args, scenario_overrides
from .progress import progress
from .watch import Watching, add_watch_args, camera_request, live_options, watching

SUMMARY = (
    ("rms_position_error_m", "rms pos err [m]"),
    ("max_position_error_m", "max pos err [m]"),
    ("final_position_error_m", "final pos err [m]"),
    ("rms_heading_error_rad", "rms heading err [rad]"),
    ("settling_time_s", "settling [s]"),
    ("effort_Nm2s", "effort [N^2 m^2 s]"),
    ("saturation_fraction", "saturated"),
    ("slip_estimate_rms_error", "slip est rms err"),
    ("diverged", "diverged"),
    ("sim_time_s", "sim time [s]"),
    ("wall_time_s", "wall time [s]"),
)


def cmd_run(args: argparse.Namespace) -> int:
    """``wmr-mj run``: one scenario, one controller; a recording and a metrics file."""
    from ..control import registry
    from ..scenario import load_scenario, resolve

    if (args.scenario is None) == (args.family is None):
        raise InputError("run: expected a SCENARIO or --family FILE (one of them)")
    if args.member < 0:
        raise InputError(f"--member: expected an integer >= 0, got {args.member}")
    if args.family is not None:
        from ..experiments.family import base_of, load_family
        from ..experiments.family import resolve as resolve_family

        base = base_of(args.family)
        family = load_family(args.family, scenario_overrides(args, [base]))
        scenario = family.draw(args.member).scenario
        inputs = [resolve_family(args.family)[0], resolve(base)[0]]
    else:
        scenario = load_scenario(args.scenario, scenario_overrides(args, [args.scenario]))
        if args.member:
            from ..experiments.ensemble import member

            scenario = member(scenario, args.member)
        inputs = [resolve(args.scenario)[0]]  # a bundled file too: never write over the package
    name = scenario.controller.kind if args.controller is None else args.controller
    registry.get(name)
    stem = f"{scenario.name}_{name}" + (f"_m{args.member}" if args.member else "")
    rrd_label = "--rrd" if args.rrd is not None else "--rrd (default under --out)"
    metrics_label = "--metrics" if args.metrics is not None else "--metrics (default under --out)"
    rrd: Any = args.rrd
    metrics: Any = args.metrics
    if (rrd is None and not args.no_rrd) or metrics is None:
        out = check_folder("--out", args.out)
        if rrd is None and not args.no_rrd:
            rrd = out / f"{stem}.rrd"
        if metrics is None:
            metrics = out / f"{stem}.metrics.json"
    outputs = [(rrd_label, rrd), (metrics_label, metrics), ("--trace", args.trace)]
    rrd_path, metrics_path, trace_path, _ = check_outputs(
        [*outputs, check_bag("--bag", args.bag, outputs)], inputs
    )
    if trace_path is not None:
        from ..sim.export import trace_format

        trace_format("--trace", trace_path)
    assert metrics_path is not None
    live, camera = live_options(args), camera_request(args, scenario)
    if camera is not None and rrd_path is None and live is None:
        raise InputError("--camera: the frames go into a recording; drop --no-rrd or go live")
    from ..sim import simulate

    with watching(live, camera, scenario, name) as watch:
        with progress(f"{scenario.name}/{name}") as report:
            run = simulate(scenario, name, progress=report, observers=watch.observers)
        footage = watch.finish(run)
        if rrd_path is not None:
            from ..viz import write_recording

            write_recording(rrd_path, [run], footage=[footage])
        if trace_path is not None:
            from ..sim.export import write_trace

            write_trace(trace_path, run)
        if args.bag is not None:
            from ..sim.bag import write_bag

            write_bag(args.bag, run)
        paths = (rrd_path, metrics_path, trace_path, args.bag)
        return _finish(scenario, name, run, paths, watch)


def _finish(
    scenario: Any, name: str, run: Any, paths: tuple[Any, Any, Any, Any], watch: Watching
) -> int:
    """Write the metrics, print the summary (and what watching cost); the exit code.

    ``paths`` are the recording's, the metrics', the trace's and the bag's (None: not written).
    """
    from ..atomic import write_text

    rrd_path, metrics_path, trace_path, bag_path = paths

    write_text(
        metrics_path,
        to_json(
            {
                "scenario": scenario.name,
                "source": scenario.source,
                "controller": name,
                "member": scenario.member,
                "diverged_reason": run.diverged_reason,
                "metrics": run.metrics,
            }
        ),
    )
    width = max(len(label) for _, label in SUMMARY)
    print(f"{scenario.name} / {name}")
    for key, label in SUMMARY:
        print(f"  {label:<{width}}  {cell(run.metrics[key], VALUE_DIGITS)}")
    if run.diverged_reason:
        print(f"  diverged: {run.diverged_reason}")
    print(f"  metrics: {metrics_path}")
    if rrd_path is not None:
        print(f"  recording: {rrd_path}  (open with: rerun {rrd_path})")
    if trace_path is not None:
        print(f"  trace: {trace_path}")
    if bag_path is not None:
        print(f"  bag: {bag_path}  (ROS 2 messages; docs/ros.md)")
    watch.report(run)
    return EXIT_FAILED if run.diverged_reason else EXIT_OK


def add_run_parser(sub: Any) -> None:
    """Add the ``run`` subcommand to the CLI's subparsers."""
    run = sub.add_parser("run", help="run one scenario with one controller")
    run.add_argument(
        "scenario", nargs="?", help="a scenario .toml path or a bundled scenario's name"
    )
    run.add_argument(
        "--family",
        metavar="FILE",
        help="run draw --member K of a family (a .toml path or a bundled family's name) "
        "instead of a scenario",
    )
    run.add_argument("--controller", help="controller name (default: the scenario's)")
    run.add_argument(
        "--member",
        type=int,
        default=0,
        metavar="K",
        help="run member K of the scenario's ensemble, or draw K of --family (default: 0, the "
        "scenario itself)",
    )
    add_override_args(run, "the scenario")
    where = run.add_mutually_exclusive_group()
    where.add_argument(
        "--rrd",
        "--save",  # Rerun's examples call it --save
        dest="rrd",
        help="recording path (default: OUT/SCENARIO_CONTROLLER.rrd, _mK before the suffix "
        "with --member K)",
    )
    where.add_argument("--no-rrd", action="store_true", help="write no recording")
    run.add_argument(
        "--metrics",
        help="metrics JSON path (default: OUT/SCENARIO_CONTROLLER.metrics.json, _mK before the "
        "suffix with --member K)",
    )
    run.add_argument(
        "--trace",
        metavar="PATH",
        help="also write the trace, a row a control period: PATH.parquet or PATH.csv",
    )
    run.add_argument(
        "--bag",
        metavar="PATH",
        help="also write the run as a ROS 2 bag: PATH.mcap, or a rosbag2 folder PATH (ros extra)",
    )
    run.add_argument("--out", default="out", help="folder of default outputs (default: out)")
    add_watch_args(run, camera=True)
    run.set_defaults(func=cmd_run)
