"""``wmr-mj tune``: a seeded Optuna study of one controller, judged on held-out members.

Everything is checked before the first run: the scenarios with ``--params`` and ``--set``,
every bound of the space in every scenario, the outputs, the plots extra, the storage and
the Dask scheduler. The study lives in Optuna's storage (``--storage``; by default
``STEM.optuna.db`` beside the first of ``--json``, ``--report``, ``--params-out``), so
``--resume`` continues it and Ctrl-C leaves it consistent (exit 130). Exit 0 when the study
has a feasible best trial, 1 when no trial is feasible. The library is
:mod:`wmr_mj.experiments.tune`.
"""

from __future__ import annotations

import argparse
import shlex
import sys
from pathlib import Path
from typing import Any

from ..errors import InputError
from ..experiments.cells import VALUE_DIGITS, cell
from ..experiments.engine import CHUNK
from .engines import add_engine_args, engine_for
from .guard import EXIT_FAILED, EXIT_OK
from .json_text import to_json
from .outputs import check_folder, check_outputs
from .overrides import add_override_args, scenario_overrides
from .progress import progress


def _storage(args: argparse.Namespace, outputs: list[Path | None]) -> str | None:
    if args.storage is not None:
        if "://" not in args.storage:
            raise InputError(
                f"--storage {args.storage!r}: expected an Optuna storage URL like "
                "sqlite:///study.db"
            )
        return str(args.storage)
    first = next((p for p in outputs if p is not None), None)
    if first is None:
        return None
    return f"sqlite:///{first.with_name(first.stem + '.optuna.db')}"


def cmd_tune(args: argparse.Namespace) -> int:
    """``wmr-mj tune``: run the study, print the best and the held-out line, write outputs."""
    from .. import __version__
    from ..atomic import write_text
    from ..experiments import tune_report
    from ..experiments.family import base_of
    from ..experiments.family import resolve as resolve_family
    from ..experiments.tune import tune
    from ..scenario import resolve

    refs = list(args.scenarios)
    families = list(args.family or ())
    if not refs and not families:
        raise InputError("tune: expected at least one SCENARIO or --family FILE")
    bases = [base_of(f) for f in families]
    overrides = scenario_overrides(args, refs + bases)
    plots: list[Path] = []
    if args.plots is not None:
        from ..experiments.plots import require_matplotlib

        require_matplotlib("--plots")
        folder = check_folder("--plots", args.plots)
        plots = [folder / "history.png", folder / "importances.png"]
    inputs = [resolve(r)[0] for r in refs + bases] + [Path(p) for p in args.params or ()]
    inputs += [resolve_family(f)[0] for f in families]
    json_path, report, params_out, *_ = check_outputs(
        [
            ("--json", args.json),
            ("--report", args.report),
            ("--params-out", args.params_out),
            *[("--plots", p) for p in plots],
        ],
        inputs,
    )
    storage = _storage(args, [json_path, report, params_out])
    with engine_for(args) as engine, progress("tune") as bar:
        result = tune(
            refs,
            args.controller,
            families=families,
            space=args.space,
            trials=args.trials,
            members=args.members,
            sampler=args.sampler,
            seed=args.seed,
            objective=args.objective,
            objective_stat=args.objective_stat,
            overrides=overrides,
            engine=engine,
            storage=storage,
            resume=args.resume,
            judge_members=args.judge_members,
            generation=args.generation,
            chunk=args.chunk,
            progress=bar,
        )
    data = result.json
    best = data["best"]
    feasible = sum(t["feasible"] for t in data["trials"])
    print(f"{args.controller}: {len(data['trials'])} trials, {feasible} feasible")
    if best is not None:
        print(f"best: trial {best['number']}, objective {cell(best['objective'], VALUE_DIGITS)}")
        for key, value in best["params"].items():
            print(f"  {key} = {cell(value, VALUE_DIGITS)}")
    print(result.held_out_line)
    if json_path is not None:
        write_text(json_path, to_json(data))
    if report is not None:
        write_text(report, tune_report.markdown(data))
    if params_out is not None:
        if best is None:
            print("tune: no feasible trial; --params-out not written", file=sys.stderr)
        else:
            command = shlex.join(["wmr-mj", *getattr(args, "argv", sys.argv[1:])])
            write_text(params_out, tune_report.overlay(data, command, __version__))
    if plots:
        tune_report.plots(result.study, plots[0].parent)
    return EXIT_OK if best is not None else EXIT_FAILED


def add_tune_parser(sub: Any) -> None:
    """Add the ``tune`` subcommand to the CLI's subparsers."""
    from ..experiments.tune_defaults import GENERATION, JUDGE_MEMBERS, SAMPLERS

    p = sub.add_parser(
        "tune", help="tune a controller's parameters on training members; judge on held-out"
    )
    p.add_argument("scenarios", nargs="*", metavar="SCENARIO", help="training scenarios")
    p.add_argument(
        "--family",
        action="append",
        metavar="FILE",
        help="a training family: tuned on its tuning draws, judged on its draws 0..N-1 "
        "(repeatable)",
    )
    p.add_argument("--controller", required=True, help="the controller tuned")
    p.add_argument(
        "--space",
        action="append",
        metavar="KEY=SPEC",
        help="a tuned key and its range: LOW:HIGH, log:LOW:HIGH, int:LOW:HIGH or A,B,C "
        "(repeatable; default: the controller's declared space)",
    )
    p.add_argument("--trials", type=int, default=64, help="trials in the study (default: 64)")
    p.add_argument("--members", type=int, default=8, help="tuning members a scenario (default: 8)")
    p.add_argument(
        "--judge-members",
        type=int,
        default=JUDGE_MEMBERS,
        help=f"held-out judging members a scenario (default: {JUDGE_MEMBERS}; 0: no judging)",
    )
    p.add_argument("--sampler", choices=SAMPLERS, default="tpe", help="Optuna sampler")
    p.add_argument("--seed", type=int, default=0, help="the sampler's seed (default: 0)")
    p.add_argument(
        "--objective",
        default="rms_position_error_m",
        help="metric minimised, normalised by the loaded parameters' (default: %(default)s)",
    )
    p.add_argument(
        "--objective-stat",
        default="mean",
        metavar="STAT",
        help="how each scenario's tuning members are summarised: mean, max, or cvar:ALPHA "
        "(the mean of the worst share ALPHA; cvar:0.2 is the worst 20 %%) (default: mean)",
    )
    p.add_argument(
        "--generation",
        type=int,
        default=GENERATION,
        help=f"trials asked and run at once (default: {GENERATION}); never the workers'",
    )
    add_engine_args(p)
    p.add_argument(
        "--chunk", type=int, default=CHUNK, help=f"members a unit of work (default: {CHUNK})"
    )
    p.add_argument(
        "--storage",
        help="Optuna storage URL (default: sqlite beside the first output; else in memory)",
    )
    p.add_argument("--resume", action="store_true", help="continue the study in the storage")
    p.add_argument("--json", help="the study JSON")
    p.add_argument("--report", help="markdown report")
    p.add_argument("--plots", help="folder for history.png and importances.png (extra: plots)")
    p.add_argument("--params-out", help="TOML overlay of the best parameters (for --params)")
    add_override_args(p, "every scenario")
    p.set_defaults(func=cmd_tune)
