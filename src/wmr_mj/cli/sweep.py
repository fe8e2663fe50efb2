"""``wmr-mj sweep``: a grid of overrides, each point an ensemble, on all cores or on Dask.

Everything is checked before the first run: every grid point (loaded as a scenario), the
controllers, every output path, the plots extra when ``--plots`` asks for it, and the Dask
scheduler when one is named. Finished batches are cached beside the JSON output
(``STEM.cache/``) as they arrive; ``--resume`` takes them from there instead of running them
again. Exit 0 when the sweep is complete, diverged runs included: in a sweep divergence is a
measured rate (in the JSON and the table), not a failure of the command.
"""

from __future__ import annotations

import argparse
from pathlib import Path
from typing import Any

from ..errors import InputError
from .engines import add_engine_args, engine_for
from .guard import EXIT_OK
from .json_text import to_json
from .outputs import check_folder, check_outputs
from .overrides import add_override_args, scenario_overrides
from .progress import progress

DEFAULT_CONTROLLERS = ("paper", "paper_tc", "uncompensated")


def _controllers(text: str | None) -> list[str]:
    if text is None:
        return list(DEFAULT_CONTROLLERS)
    names = [c.strip() for c in text.split(",") if c.strip()]
    if not names:
        raise InputError(f"--controllers {text!r}: expected names like paper,uncompensated")
    return names


def cmd_sweep(args: argparse.Namespace) -> int:
    """``wmr-mj sweep``: run the grid, write the JSON, the table and the figures."""
    from ..atomic import write_text
    from ..experiments import grid, sweep, sweep_report
    from ..experiments.cache import Cache
    from ..scenario import resolve

    axes = grid.parse_grid(args.grid or [])
    controllers = _controllers(args.controllers)
    if args.baseline is not None and args.baseline not in controllers:
        raise InputError(f"--baseline {args.baseline}: not one of --controllers")
    baseline = args.baseline or ("uncompensated" if "uncompensated" in controllers else None)
    plan = sweep.plan(
        args.scenario,
        axes,
        controllers,
        args.members,
        scenario_overrides(args, [args.scenario]),
        args.chunk,
    )
    name = plan.members[0][0].name
    json_label = "--json" if args.json is not None else "--json (default under out/)"
    json_arg = args.json if args.json is not None else Path("out") / f"{name}_sweep.json"
    plots = []
    if args.plots is not None:
        from ..experiments.plots import require_matplotlib

        require_matplotlib("--plots")
        plots = sweep_report.plot_files(check_folder("--plots", args.plots), name)
    outputs = [(json_label, json_arg), ("--report", args.report)]
    outputs += [("--plots", p) for p in plots]
    json_path, report, *_ = check_outputs(outputs, [resolve(args.scenario)[0]])
    assert json_path is not None
    cache_folder = json_path.with_name(f"{json_path.stem}.cache")
    check_folder("--json (its cache folder)", cache_folder)
    with engine_for(args) as engine, progress(f"sweep {name}") as report_fraction:
        data = sweep.run(
            plan,
            engine,
            cache=Cache(cache_folder),
            resume=args.resume,
            progress=lambda done, total: report_fraction(done / max(total, 1)),
        )
    table = sweep_report.markdown_table(data, baseline)
    write_text(json_path, to_json(data))
    if report is not None:
        write_text(report, f"# Sweep: {name}\n\n{table}")
    if plots:
        sweep_report.write_plots(data, plots, name)
    print(table, end="")
    print(f"sweep: {len(plan.points)} points x {len(controllers)} controllers; json: {json_path}")
    return EXIT_OK


def add_sweep_parser(sub: Any) -> None:
    """Add the ``sweep`` subcommand to the CLI's subparsers."""
    from ..experiments.engine import CHUNK

    p = sub.add_parser("sweep", help="a grid of overrides x an ensemble x controllers")
    p.add_argument("scenario", metavar="SCENARIO", help="a scenario path or bundled name")
    p.add_argument(
        "--grid",
        action="append",
        metavar="KEY=V1,V2,...",
        help="an axis: a dotted key (terrain.patches[0].mu indexes a list) and TOML values "
        "(repeatable; the grid is the product)",
    )
    p.add_argument(
        "--controllers", help=f"comma-separated (default: {','.join(DEFAULT_CONTROLLERS)})"
    )
    p.add_argument("--members", type=int, help="ensemble members a point (default: scenario's)")
    add_override_args(p, "every point")
    p.add_argument(
        "--chunk",
        type=int,
        default=CHUNK,
        help=f"members a unit of work (default: {CHUNK}); numbers never depend on the workers",
    )
    add_engine_args(p)
    p.add_argument("--json", help="sweep JSON path (default: out/SCENARIO_sweep.json)")
    p.add_argument("--report", help="markdown table path")
    p.add_argument("--plots", metavar="DIR", help="a PNG per metric in DIR (plots extra)")
    p.add_argument("--baseline", help="controller the table pairs against (uncompensated)")
    p.add_argument(
        "--resume", action="store_true", help="take finished batches from the JSON's cache"
    )
    p.set_defaults(func=cmd_sweep)
