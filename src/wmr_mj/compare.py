"""Comparisons: every scenario with every controller, in parallel, with a table and a gate.

A *suite* (``suites.toml`` in the package) names scenarios and the expectations each must meet;
``wmr-mj compare --suite ci`` exits 1 when one fails. Expectations, each with a ``why``:

* ``{scenario, controller, metric, max = X}``: the metric is at most ``X``;
* ``{scenario, controller, metric, equals = X}``: the metric equals ``X`` (e.g. ``diverged``);
* ``{scenario, controller, metric, baseline, ratio = R, slack = S}``: the metric is at most
  ``R`` times the baseline controller's plus ``S`` (units of the metric).
"""

from __future__ import annotations

import argparse
import math
import os
import sys
import time
import tomllib
from collections.abc import Mapping, Sequence
from concurrent.futures import ProcessPoolExecutor
from dataclasses import dataclass
from importlib import resources
from pathlib import Path
from typing import Any

from .errors import InputError
from .metrics import METRIC_NAMES

DEFAULT_CONTROLLERS = ("paper", "paper_tc", "uncompensated", "no_dob", "kanayama_pi")
TABLE_METRICS = (
    ("rms_position_error_m", "rms pos [m]"),
    ("max_position_error_m", "max pos [m]"),
    ("rms_heading_error_rad", "rms head [rad]"),
    ("effort_Nm2s", "effort [N²m²s]"),
    ("saturation_fraction", "sat"),
    ("slip_estimate_rms_error", "slip err"),
    ("diverged", "diverged"),
)


@dataclass(frozen=True)
class Expectation:
    """One expectation of a suite (see the module docstring)."""

    scenario: str
    controller: str
    metric: str
    why: str
    max: float | None = None
    equals: Any = None
    baseline: str | None = None
    ratio: float = 1.0
    slack: float = 0.0

    def check(self, results: Mapping[str, Mapping[str, Mapping[str, Any]]]) -> str | None:
        """None when met, else one line naming scenario, controller and metric."""
        value = results[self.scenario][self.controller][self.metric]
        head = f"{self.scenario} / {self.controller} / {self.metric}"
        if self.equals is not None:
            if value != self.equals:
                return f"{head}: {value!r} != {self.equals!r} ({self.why})"
            return None
        if value is None or (isinstance(value, float) and math.isnan(value)):
            return f"{head}: no value ({self.why})"
        if self.max is not None and not value <= self.max:
            return f"{head}: {value:.4g} > {self.max:.4g} ({self.why})"
        if self.baseline is not None:
            base = results[self.scenario][self.baseline][self.metric]
            bound = self.ratio * base + self.slack
            if not value <= bound:
                return (
                    f"{head}: {value:.4g} > {self.ratio:g} x {self.baseline} {base:.4g} "
                    f"+ {self.slack:g} = {bound:.4g} ({self.why})"
                )
        return None


@dataclass(frozen=True)
class Suite:
    """A named list of scenarios and their expectations."""

    name: str
    description: str
    scenarios: tuple[str, ...]
    controllers: tuple[str, ...]
    expectations: tuple[Expectation, ...]


def suites_file() -> Path:
    """The bundled suites file."""
    return Path(str(resources.files("wmr_mj") / "suites.toml"))


def load_suite(name: str, path: Path | None = None) -> Suite:
    """Load suite ``name`` from ``path`` (default: the bundled suites file)."""
    path = path or suites_file()
    try:
        raw = tomllib.loads(path.read_text(encoding="utf-8"))
    except tomllib.TOMLDecodeError as exc:
        raise InputError(f"{path}: not valid TOML: {exc}") from None
    if name not in raw:
        raise InputError(f"{path.name}: unknown suite {name!r}; expected one of: {', '.join(raw)}")
    from .scenario import _convert, to_dataclass

    table = raw[name]
    file = path.name
    if not isinstance(table, dict):
        raise InputError(f"{file}: {name}: expected a table, got {table!r}")
    expectations = []
    for i, item in enumerate(_convert(table.get("expect", []), tuple[Any, ...], "expect", file)):
        where = f"{name}.expect[{i}]"
        for key in ("scenario", "controller", "metric", "why"):
            if not isinstance(item, dict) or key not in item:
                raise InputError(f"{file}: {where}.{key}: missing; every expectation needs it")
        e = to_dataclass(Expectation, item, where, file)
        if e.metric not in METRIC_NAMES:
            raise InputError(
                f"{file}: {where}.metric: expected one of: {', '.join(METRIC_NAMES)}, "
                f"got {e.metric!r}"
            )
        kinds = [k for k in ("max", "equals", "baseline") if item.get(k) is not None]
        if len(kinds) != 1:
            raise InputError(
                f"{file}: {where}: expected exactly one of max, equals, baseline, got "
                f"{', '.join(kinds) or 'none'}"
            )
        expectations.append(e)
    scenarios = _convert(table.get("scenarios", []), tuple[str, ...], f"{name}.scenarios", file)
    controllers = _convert(
        table.get("controllers", list(DEFAULT_CONTROLLERS)),
        tuple[str, ...],
        f"{name}.controllers",
        file,
    )
    for e in expectations:
        for c in (e.controller, e.baseline):
            if c is not None and c not in controllers:
                raise InputError(
                    f"{path.name}: {name}: expectation names controller {c!r} "
                    f"that the suite does not run ({', '.join(controllers)})"
                )
        if e.scenario not in scenarios:
            raise InputError(
                f"{path.name}: {name}: expectation names scenario {e.scenario!r} "
                "that the suite does not run"
            )
    return Suite(
        name, str(table.get("description", "")), scenarios, controllers, tuple(expectations)
    )


def _run_one(job: tuple[str, dict[str, Any], str]) -> Any:
    from .scenario import load_scenario
    from .sim import simulate

    ref, overrides, controller = job
    return simulate(load_scenario(ref, overrides), controller)


def run_all(
    scenarios: Sequence[str],
    controllers: Sequence[str],
    overrides: Mapping[str, Any] | None = None,
    workers: int | None = None,
    progress: bool = True,
) -> dict[str, dict[str, Any]]:
    """Run every scenario with every controller.

    Args:
        scenarios: scenario paths or bundled names.
        controllers: registered controller names.
        overrides: dotted overrides applied to every scenario.
        workers: worker processes (default: the machine's cores); 1 runs in this process.
        progress: print one line a finished run on stderr.

    Returns:
        ``{scenario name: {controller: Run}}`` in the order given.
    """
    from .control import registry
    from .scenario import load_scenario

    overrides = dict(overrides or {})
    names = [load_scenario(s, overrides).name for s in scenarios]  # validates every input first
    for i, name in enumerate(names):
        if name in names[:i]:
            first = scenarios[names.index(name)]
            raise InputError(
                f"{scenarios[i]}: name {name!r} is also the name of {first}; results are keyed "
                "by name, so give each scenario its own name"
            )
    for c in controllers:
        registry.get(c)
    jobs = [(s, overrides, c) for s in scenarios for c in controllers]
    if workers is not None and workers < 1:
        raise InputError(f"--workers: expected an integer >= 1, got {workers}")
    workers = workers or os.cpu_count() or 1
    t0 = time.perf_counter()
    runs: list[Any] = []
    if workers == 1:
        results_iter: Any = map(_run_one, jobs)
        executor = None
    else:
        executor = ProcessPoolExecutor(max_workers=min(workers, len(jobs)))
        results_iter = executor.map(_run_one, jobs)
    try:
        for i, run in enumerate(results_iter):
            runs.append(run)
            if progress:
                print(
                    f"compare: {i + 1}/{len(jobs)} {run.scenario.name}/{run.controller} "
                    f"({time.perf_counter() - t0:.1f} s)",
                    file=sys.stderr,
                    flush=True,
                )
    finally:
        if executor is not None:
            executor.shutdown(cancel_futures=True)
    out: dict[str, dict[str, Any]] = {n: {} for n in names}
    for (s, _, c), run in zip(jobs, runs, strict=True):
        out[names[list(scenarios).index(s)]][c] = run
    return out


def _cell(value: Any) -> str:
    if isinstance(value, bool):
        return "**yes**" if value else "no"
    if value is None or (isinstance(value, float) and not math.isfinite(value)):
        return "-"
    return f"{value:.3g}"


def markdown_table(results: Mapping[str, Mapping[str, Mapping[str, Any]]]) -> str:
    """The comparison as a markdown table: a row per scenario and controller."""
    head = ["scenario", "controller", *[label for _, label in TABLE_METRICS]]
    lines = ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    for scenario, per in results.items():
        for controller, metrics in per.items():
            cells = [scenario, controller, *[_cell(metrics[k]) for k, _ in TABLE_METRICS]]
            lines.append("| " + " | ".join(cells) + " |")
    return "\n".join(lines) + "\n"


def metrics_of(runs: Mapping[str, Mapping[str, Any]]) -> dict[str, dict[str, dict[str, Any]]]:
    """``{scenario: {controller: metrics}}`` from ``{scenario: {controller: Run}}``."""
    return {s: {c: dict(r.metrics) for c, r in per.items()} for s, per in runs.items()}


def cmd_compare(args: argparse.Namespace) -> int:
    """``wmr-mj compare``: the table, the JSON, recordings, and the gate of a suite."""
    from .atomic import write_text
    from .cli.common import EXIT_FAILED, EXIT_OK, check_outputs, set_overrides, to_json
    from .scenario import load_scenario, resolve

    if args.suites_file and not args.suite:
        raise InputError("--suites-file: goes with --suite NAME")
    suites_path = Path(args.suites_file) if args.suites_file else None
    if suites_path is not None and not suites_path.is_file():
        raise InputError(f"--suites-file {suites_path}: no such file")
    suite = load_suite(args.suite, suites_path) if args.suite else None
    scenarios = list(args.scenarios) + (list(suite.scenarios) if suite else [])
    if not scenarios:
        raise InputError("compare: expected at least one SCENARIO or --suite NAME")
    if args.controllers:
        controllers = [c.strip() for c in args.controllers.split(",") if c.strip()]
        if not controllers:
            raise InputError(
                f"--controllers {args.controllers!r}: expected names like paper,uncompensated"
            )
    else:
        controllers = list(suite.controllers if suite else DEFAULT_CONTROLLERS)
    if suite and args.controllers:
        missing = {e.controller for e in suite.expectations} - set(controllers)
        missing |= {e.baseline for e in suite.expectations if e.baseline} - set(controllers)
        if missing:
            raise InputError(
                f"--controllers: suite {suite.name} needs {', '.join(sorted(missing))}"
            )
    overrides = set_overrides(args.set)
    names = [load_scenario(ref, overrides).name for ref in scenarios]
    rrds: list[tuple[str, Any]] = [("--rrd", args.rrd)]
    if args.rrd is not None and len(scenarios) > 1:  # one recording per scenario, see below
        rrd0 = Path(args.rrd)
        rrds = [
            ("--rrd", rrd0.with_name(f"{rrd0.stem}_{n}{rrd0.suffix}")) for n in dict.fromkeys(names)
        ]
    inputs = [resolve(ref)[0] for ref in scenarios] + [suites_path or suites_file()]
    report, json_path, *_ = check_outputs(
        [("--report", args.report), ("--json", args.json), *rrds], inputs
    )
    rrd = Path(args.rrd) if args.rrd is not None else None
    from .cli.watch import live_options, stream_runs

    live = live_options(args)
    runs = run_all(scenarios, controllers, overrides, args.workers)
    results = metrics_of(runs)
    table = markdown_table(results)
    # Expectations name a scenario as the suite lists it (a bundled name or a path).
    # run_all keeps the order given and rejects two scenarios of one name.
    by_ref = dict(zip(scenarios, results.values(), strict=True))
    failures = [f for e in (suite.expectations if suite else ()) if (f := e.check(by_ref))]
    print(table, end="")
    if report is not None:
        title = f"# Comparison{': suite ' + suite.name if suite else ''}\n\n"
        gate = "".join(f"- FAIL {f}\n" for f in failures) if failures else ""
        write_text(report, title + table + ("\n" + gate if gate else ""))
    if json_path is not None:
        write_text(json_path, to_json(results))
    if rrd is not None:
        from .recording import write_recording

        per_scenario = list(runs.values())
        if len(per_scenario) == 1:
            write_recording(rrd, list(per_scenario[0].values()))
        else:
            for name, per in runs.items():
                write_recording(rrd.with_name(f"{rrd.stem}_{name}{rrd.suffix}"), list(per.values()))
    stream_runs(live, [r for per in runs.values() for r in per.values()])
    if suite:
        for f in failures:
            print(f"FAIL {f}", file=sys.stderr)
        n = len(suite.expectations)
        print(f"suite {suite.name}: {n - len(failures)} of {n} expectations met", file=sys.stderr)
    # Without a suite a divergence fails the command; a suite's expectations say which
    # divergences are expected (kanayama_pi on wet_patch in the ci suite).
    diverged = any(r.metrics["diverged"] for per in runs.values() for r in per.values())
    return EXIT_FAILED if failures or (diverged and suite is None) else EXIT_OK


def add_compare_parser(sub: Any) -> None:
    """Add the ``compare`` subcommand to the CLI's subparsers."""
    p = sub.add_parser("compare", help="every scenario with every controller; table and gate")
    p.add_argument("scenarios", nargs="*", metavar="SCENARIO", help="paths or bundled names")
    p.add_argument("--suite", help="a suite of suites.toml (scenarios and expectations)")
    p.add_argument("--suites-file", help="a suites TOML file (default: the bundled one)")
    p.add_argument(
        "--controllers", help=f"comma-separated (default: {','.join(DEFAULT_CONTROLLERS)})"
    )
    p.add_argument(
        "--set",
        action="append",
        metavar="KEY=VALUE",
        help="override applied to every scenario (repeatable)",
    )
    p.add_argument("--workers", type=int, default=None, help="worker processes (default: cores)")
    p.add_argument("--report", help="markdown report path")
    p.add_argument("--json", help="JSON path: {scenario: {controller: metrics}}")
    p.add_argument("--rrd", help="recording path; one file per scenario when several")
    from .cli.watch import add_watch_args

    add_watch_args(p, camera=False)
    p.set_defaults(func=cmd_compare)
