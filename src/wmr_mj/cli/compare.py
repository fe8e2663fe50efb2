"""``wmr-mj compare``: the command-line layer over :mod:`wmr_mj.experiments`.

Every scenario's ensemble with every controller, in parallel: the ensemble and nominal
tables, the compare JSON of ``docs/formats.md``, recordings of the nominal members, a plot of
every member, and the gate of a suite (exit 1 when an expectation fails; without a suite,
exit 1 when any member diverged). The library (ensembles, engines, statistics, suites,
tables) lives in :mod:`wmr_mj.experiments` and has no argparse.
"""

from __future__ import annotations

import argparse
import dataclasses
import sys
from pathlib import Path
from typing import Any

from ..errors import InputError
from ..experiments.engine import CHUNK
from .engines import add_engine_args, engine_for
from .guard import EXIT_FAILED, EXIT_OK
from .json_text import to_json
from .outputs import check_outputs
from .overrides import add_override_args, scenario_overrides
from .pays import pays_request
from .progress import progress


def _controllers(args: argparse.Namespace, suite: Any) -> list[str]:
    from ..experiments.suites import DEFAULT_CONTROLLERS

    if not args.controllers:
        return list(suite.controllers if suite else DEFAULT_CONTROLLERS)
    controllers = [c.strip() for c in args.controllers.split(",") if c.strip()]
    if not controllers:
        raise InputError(
            f"--controllers {args.controllers!r}: expected names like paper,uncompensated"
        )
    if suite:
        needed = {e.controller for e in suite.expectations}
        needed |= {e.baseline for e in suite.expectations if e.baseline}
        missing = needed - set(controllers)
        if missing:
            raise InputError(
                f"--controllers: suite {suite.name} needs {', '.join(sorted(missing))}"
            )
    return controllers


def cmd_compare(args: argparse.Namespace) -> int:
    """``wmr-mj compare``: ensembles, tables, JSON, recordings, plot, and a suite's gate."""
    from ..experiments.comparison import run_ensembles
    from ..experiments.family import base_of, load_family
    from ..experiments.family import resolve as resolve_family
    from ..experiments.suites import load_suite, suites_file
    from ..scenario import load_scenario, resolve

    if args.suites_file and not args.suite:
        raise InputError("--suites-file: goes with --suite NAME")
    suites_path = Path(args.suites_file) if args.suites_file else None
    if suites_path is not None and not suites_path.is_file():
        raise InputError(f"--suites-file {suites_path}: no such file")
    if args.members is not None and args.members < 1:
        raise InputError(f"--members: expected an integer >= 1, got {args.members}")
    if args.chunk < 1:
        raise InputError(f"--chunk: expected an integer >= 1, got {args.chunk}")
    if args.plot is not None:
        from ..experiments.plots import require_matplotlib

        require_matplotlib("--plot")
    suite = load_suite(args.suite, suites_path) if args.suite else None
    refs = list(args.scenarios) + (list(suite.scenarios) if suite else [])
    family_refs = list(args.family or ()) + (list(suite.families) if suite else [])
    if not refs and not family_refs:
        raise InputError("compare: expected at least one SCENARIO, --family FILE or --suite NAME")
    controllers = _controllers(args, suite)
    bases = [base_of(f) for f in family_refs]
    overrides = {
        **(suite.overrides() if suite else {}),
        **scenario_overrides(args, refs + bases),
    }
    scenarios = [load_scenario(ref, overrides) for ref in refs]  # every input checked first
    families = [load_family(f, overrides) for f in family_refs]
    if suite and suite.members is not None and args.members is None:
        families = [dataclasses.replace(f, members=suite.members) for f in families]
    # A family's draw 0 stands for it where one scenario is needed (camera, live).
    nominal = scenarios + [f.draw(0).scenario for f in families]
    refs = refs + family_refs
    names = [s.name for s in nominal]
    for i, name in enumerate(names):
        if refs[i] in refs[:i]:
            raise InputError(f"{refs[i]}: given twice; expected each SCENARIO once")
        if name in names[:i]:
            raise InputError(
                f"{refs[i]}: name {name!r} is also the name of {refs[names.index(name)]}; "
                "results are keyed by name, so give each scenario its own name"
            )
    rrds: list[tuple[str, Any]] = [("--rrd", args.rrd)]
    if args.rrd is not None and len(refs) > 1:  # one recording per scenario, see below
        rrd0 = Path(args.rrd)
        rrds = [("--rrd", rrd0.with_name(f"{rrd0.stem}_{n}{rrd0.suffix}")) for n in names]
    inputs = [resolve(ref)[0] for ref in refs[: len(scenarios)]] + [suites_path or suites_file()]
    inputs += [resolve_family(f)[0] for f in family_refs] + [resolve(b)[0] for b in bases]
    pays = pays_request(args, families, controllers)
    bags = _bag_files(args.bag, names, controllers)
    report, json_path, plot, *_ = check_outputs(
        [
            ("--report", args.report),
            ("--json", args.json),
            ("--plot", args.plot),
            *rrds,
            *[("--plots", p) for p in (pays.paths if pays else ())],
            *[("--bag", p) for p in bags.values()],
        ],
        inputs,
    )
    rrd = Path(args.rrd) if args.rrd is not None else None
    from .watch import camera_request, live_options

    live = live_options(args)
    cameras = [camera_request(args, s) for s in nominal]  # every scenario checked
    camera = cameras[0]
    if camera is not None and rrd is None and live is None:
        raise InputError("--camera: the frames go into a recording; add --rrd or a live flag")
    # Live without a camera streams the nominal members as they run (their chunks run in
    # this process); camera frames are rendered after the runs, so those streams follow them.
    session, watchers = (None, {}) if camera is not None else _live(live, nominal, controllers)
    try:
        with engine_for(args) as engine, progress("compare") as bar:
            runs = run_ensembles(
                [*scenarios, *families],
                controllers,
                members=args.members,
                engine=engine,
                chunk=args.chunk,
                paths=rrd is not None,
                keep_nominal=any(o is not None for o in (rrd, live, camera)) or bool(bags),
                on_done=lambda done, total: bar(done / total),
                watch=(lambda s, c: [watchers[(s.name, c)]]) if watchers else None,
            )
        for name, per in runs.items():
            for c, ms in per.items():
                if (name, c) in watchers:
                    watchers[(name, c)].finish(ms[0].run)
        paths = (report, json_path, plot, rrd)
        if bags:
            from ..sim.bag import write_bag

            for (name, c), path in bags.items():
                write_bag(path, runs[name][c][0].run)
            print(f"bags: {len(bags)} in {args.bag} (SCENARIO_CONTROLLER.mcap)", file=sys.stderr)
        return _outputs(suite, refs, runs, paths, camera, live, session, families, pays)
    finally:
        if session is not None:
            session.close()


def _outputs(
    suite: Any,
    refs: list[str],
    runs: Any,
    paths: tuple[Path | None, Path | None, Path | None, Path | None],
    camera: Any,
    live: Any,
    session: Any,
    families: Any = (),
    pays: Any = None,
) -> int:
    """Tables, report, JSON, recordings, live streams, plot and the gate of finished runs.

    ``paths`` are ``--report``, ``--json``, ``--plot`` and ``--rrd`` (None where not asked).
    """
    report, json_path, plot, rrd = paths
    from ..atomic import write_text
    from ..experiments.comparison import member_metrics
    from ..experiments.report import ensemble_table, families_markdown, markdown_report
    from ..experiments.results import compare_results, diverged_counts
    from .watch import film, stream_runs

    results = compare_results(member_metrics(runs))
    # Expectations name a scenario as the suite lists it (a bundled name or a path);
    # run_ensembles keeps the order given and rejects two scenarios of one name.
    by_ref = dict(zip(refs, results.values(), strict=True))
    failures = [f for e in (suite.expectations if suite else ()) if (f := e.check(by_ref))]
    print(ensemble_table(results), end="")
    if report is not None:
        title = f"Comparison{': suite ' + suite.name if suite else ''}"
        write_text(report, markdown_report(results, title, failures) + families_markdown(families))
    if json_path is not None:
        write_text(json_path, to_json(results))
    if pays is not None:
        pays.write(results)
    nominal = [ms[0].run for per in runs.values() for ms in per.values()]
    footage = film(camera, nominal)
    if rrd is not None:
        _write_recordings(rrd, runs, footage)
    if session is not None:
        print(f"live: {len(nominal)} runs streamed as they ran", file=sys.stderr)
        session.wait()
    else:
        stream_runs(live, nominal, footage)
    if plot is not None:
        from ..experiments.plots import member_plot

        member_plot(plot, results, title=f"suite {suite.name}" if suite else "comparison")
    if suite:
        for f in failures:
            print(f"FAIL {f}", file=sys.stderr)
        n = len(suite.expectations)
        print(f"suite {suite.name}: {n - len(failures)} of {n} expectations met", file=sys.stderr)
        sizes = {len(e["members"]) for per in results.values() for e in per.values()}
        if failures and suite.members and sizes != {suite.members}:
            print(
                f"(the suite's expectations were set for {suite.members} members; "
                f"--members {min(sizes)} was given)",
                file=sys.stderr,
            )
        return EXIT_FAILED if failures else EXIT_OK
    # Without a suite a divergence fails the command; a suite's expectations say which
    # divergences are expected (kanayama_pi on wet_patch in the ci suite).
    diverged = diverged_counts(results)
    if diverged:
        where = ", ".join(f"{s} / {c} ({n} of {total})" for s, c, n, total in diverged)
        print(f"compare: members diverged: {where}", file=sys.stderr)
        return EXIT_FAILED
    return EXIT_OK


def _bag_files(folder: str | None, names: list[str], controllers: list[str]) -> dict[Any, Path]:
    """``(scenario, controller)`` -> ``FOLDER/SCENARIO_CONTROLLER.mcap``, the nominal member's bag.

    Raises:
        InputError: the ros extra is missing or ``folder`` cannot be one.
    """
    if folder is None:
        return {}
    from ..sim.bag import require_ros
    from .outputs import check_folder

    require_ros("--bag")
    out = check_folder("--bag", folder)
    return {(n, c): out / f"{n}_{c}.mcap" for n in names for c in controllers}


def _live(
    live: Any, scenarios: list[Any], controllers: list[str]
) -> tuple[Any, dict[tuple[str, str], Any]]:
    """The live session and a live observer for each scenario's nominal member a controller."""
    if live is None:
        return None, {}
    from ..viz.live import LiveSession, live_observers

    session = LiveSession(live)
    pairs = [(s, c) for s in scenarios for c in controllers]
    observers = live_observers(session, pairs)
    return session, {(s.name, c): o for (s, c), o in zip(pairs, observers, strict=True)}


def _write_recordings(rrd: Path, runs: Any, footage: Any) -> None:
    """Write each scenario's nominal runs, with every member's path beside them.

    The members' paths (:mod:`wmr_mj.experiments.ensemble_recording`) need more than one
    member and no camera frames; otherwise the nominal runs alone, frames included.
    """
    from ..experiments.ensemble_recording import write_ensemble_recording
    from ..viz import write_recording

    for name, per in runs.items():
        path = rrd if len(runs) == 1 else rrd.with_name(f"{rrd.stem}_{name}{rrd.suffix}")
        nominal = [ms[0].run for ms in per.values()]
        frames = [footage.get(id(r)) for r in nominal]
        if len(next(iter(per.values()))) > 1 and not any(frames):
            write_ensemble_recording(path, per)
        else:
            write_recording(path, nominal, footage=frames)


def add_compare_parser(sub: Any) -> None:
    """Add the ``compare`` subcommand to the CLI's subparsers."""
    p = sub.add_parser("compare", help="every scenario's ensemble with every controller; gate")
    p.add_argument("scenarios", nargs="*", metavar="SCENARIO", help="paths or bundled names")
    p.add_argument(
        "--family",
        action="append",
        metavar="FILE",
        help="a family (a .toml path or a bundled family's name): its draws 0..N-1 are the "
        "members (repeatable)",
    )
    p.add_argument("--suite", help="a suite of suites.toml (scenarios, ensembles, expectations)")
    p.add_argument("--suites-file", help="a suites TOML file (default: the bundled one)")
    p.add_argument(
        "--controllers",
        # (suites.DEFAULT_CONTROLLERS, named here: importing suites costs 0.6 s a command)
        help="comma-separated (default: the suite's, or paper,paper_tc,uncompensated,no_dob,"
        "kanayama_pi)",
    )
    p.add_argument(
        "--members",
        type=int,
        default=None,
        help="members per scenario or draws per family (default: the suite's, else the "
        "scenario's ensemble.members or the family's members)",
    )
    add_override_args(p, "every scenario")
    add_engine_args(p)
    p.add_argument(
        "--chunk",
        type=int,
        default=CHUNK,
        help=f"members a unit of work (default: {CHUNK}); numbers never depend on --workers",
    )
    p.add_argument("--report", help="markdown report path")
    p.add_argument("--json", help="JSON path: nominal metrics, members, summary, paired")
    p.add_argument(
        "--rrd",
        "--save",  # Rerun's examples call it --save
        dest="rrd",
        help="recording of the nominal members (with every member's path when --members > 1); "
        "one file per scenario",
    )
    p.add_argument("--plot", help="PNG of every member's error per controller (extra: plots)")
    p.add_argument(
        "--plots",
        metavar="DIR",
        help="with --family: each family's paired differences against --baseline binned "
        "along every drawn key (FAMILY_along.png, FAMILY_pays.json; extra: plots)",
    )
    p.add_argument(
        "--map",
        metavar="KEY1,KEY2",
        help="with --plots: a 2-D map of the paired difference over two drawn keys, bins whose "
        "95 %% interval holds 0 marked (FAMILY_map_CONTROLLER.png)",
    )
    p.add_argument(
        "--baseline",
        metavar="NAME",
        help="with --plots: the controller the others are paired against (default: uncompensated)",
    )
    p.add_argument(
        "--bag",
        metavar="DIR",
        help="a ROS 2 bag of each scenario's nominal member a controller: "
        "DIR/SCENARIO_CONTROLLER.mcap (ros extra)",
    )
    from .watch import add_watch_args

    add_watch_args(p, camera=True)
    p.set_defaults(func=cmd_compare)
