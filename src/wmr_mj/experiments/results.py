"""Ensemble comparisons: run every member with every controller, and the compare JSON.

:func:`run_ensembles` cuts the work into fixed chunks (:func:`work_chunks`: members of any
scenario and controller that share a model structure, controller by controller), hands them
to an :class:`~wmr_mj.experiments.engine.Engine`, and collects per member its metrics (and,
when asked, its path and the nominal member's full run). :func:`compare_results` turns the
members' metrics into the compare JSON of ``docs/formats.md``: per scenario and controller
the nominal member's metrics at the top, ``members``, ``summary`` and ``paired`` (against
every other controller of the scenario).
"""

from __future__ import annotations

import threading
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from ..errors import InputError
from ..metrics import METRIC_NAMES
from ..plants import structure_key
from ..scenario import Scenario
from . import statistics
from .engine import CHUNK, Engine, LocalEngine, check_memory, grouped_chunks
from .ensemble import ensemble
from .family import Family

PATH_EVERY = 10
"""A member's path keeps every PATH_EVERY-th sample of its trace (x, y)."""
SUMMARY_METRICS: tuple[str, ...] = METRIC_NAMES[: METRIC_NAMES.index("diverged")]
"""Metrics summarised over the members: the tracking and effort figures, the ones before
``diverged`` in :data:`~wmr_mj.metrics.METRIC_NAMES` (``diverged`` gets a rate instead; the
run's times and step count are not outcomes)."""
PAIRED_METRICS: tuple[str, ...] = (
    "rms_position_error_m",
    "max_position_error_m",
    "rms_heading_error_rad",
    "effort_Nm2s",
)
"""Metrics compared member by member between controllers."""


@dataclass
class MemberRun:
    """What a finished member hands back.

    Attributes:
        member: the member's index.
        metrics: its metrics (:data:`wmr_mj.metrics.METRIC_NAMES`).
        diverged_reason: why it stopped early, or None.
        path: ``(n, 2)`` true positions (x, y, m), every :data:`PATH_EVERY`-th sample, or
            None when not asked for.
        run: the full :class:`wmr_mj.sim.Run`, or None when not asked for.
        draw: a family's drawn values for this member (:class:`~.family.Draw`), else None.
    """

    member: int
    metrics: dict[str, Any]
    diverged_reason: str | None
    path: np.ndarray | None = None
    run: Any = None
    draw: dict[str, Any] | None = None


@dataclass(frozen=True)
class Chunk:
    """One unit of work: members that share a model structure, each with its controller.

    Attributes:
        scenarios: the members' scenarios (already perturbed).
        controllers: each member's controller (registered names), or one name for all.
        paths: hand back each member's path.
        keep_nominal: hand back member 0's full run if it is in the chunk.
    """

    scenarios: tuple[Scenario, ...]
    controllers: tuple[str, ...] | str
    paths: bool = False
    keep_nominal: bool = False


def simulate_chunk(
    chunk: Chunk, observers: Mapping[int, Sequence[Any]] | None = None
) -> list[MemberRun]:
    """Simulate a chunk's members as one batch (a picklable top-level function for engines).

    A member's numbers do not depend on the batch it runs in (``simulate_batch``'s
    contract), so chunking changes the cost, never the results.

    Args:
        chunk: the work.
        observers: member (index in the chunk) -> loop observers watching it as it runs.
    """
    from ..sim import simulate_batch

    names = chunk.controllers
    out = []
    for s, run in zip(
        chunk.scenarios, simulate_batch(chunk.scenarios, names, observers=observers), strict=True
    ):
        path = None
        if chunk.paths:
            path = np.stack([run.trace["x"][::PATH_EVERY], run.trace["y"][::PATH_EVERY]], 1)
        keep = chunk.keep_nominal and s.member == 0
        out.append(
            MemberRun(s.member, dict(run.metrics), run.diverged_reason, path, run if keep else None)
        )
    return out


Ensembles = dict[str, dict[str, list[MemberRun]]]
"""``{scenario name: {controller: [member 0, member 1, ...]}}``."""


def _expand(item: Scenario | Family, members: int | None) -> tuple[list[Scenario], list[Any]]:
    """A scenario's ensemble members, or a family's draws, with the draws' values."""
    if isinstance(item, Family):
        draws = item.draws(members)
        return [d.scenario for d in draws], [d.values for d in draws]
    return ensemble(item, members), []


def run_ensembles(
    scenarios: Sequence[Scenario | Family],
    controllers: Sequence[str],
    *,
    members: int | None = None,
    engine: Engine | None = None,
    chunk: int = CHUNK,
    paths: bool = False,
    keep_nominal: bool = False,
    on_done: Callable[[int, int], None] | None = None,
    watch: Watch | None = None,
) -> Ensembles:
    """Run every member of every scenario with every controller.

    Args:
        scenarios: nominal scenarios or families, each with its own name; a family's members
            are its draws ``0..members-1``, each member's :attr:`MemberRun.draw` its values.
        controllers: registered controller names.
        members: members per scenario (default: each scenario's ``ensemble.members``, each
            family's ``members``).
        engine: where to run (default: :class:`LocalEngine` on every core).
        chunk: members per unit of work; fixes the numbers' grouping, never the workers.
        paths: keep each member's path (for ensemble plots and recordings).
        keep_nominal: keep member 0's full run (for its recording).
        on_done: called as ``on_done(chunks done, chunks in all)`` as chunks finish.
        watch: observers for each nominal member (member 0 of a scenario with a controller),
            e.g. a live stream: they run in chunks of their own in this process, while the
            engine runs the others, and the observers see them as they run.

    Returns:
        ``{scenario name: {controller: [MemberRun of member 0, 1, ...]}}`` in the order given.

    Raises:
        InputError: two scenarios share a name, a controller is unknown, or the units of
            work a local engine runs at once would not fit in memory.
    """
    from ..control import registry

    names = [s.name for s in scenarios]
    for i, name in enumerate(names):
        if name in names[:i]:
            raise InputError(
                f"{scenarios[i].source}: name {name!r} is also the name of "
                f"{scenarios[names.index(name)].source}; results are keyed by name, so give "
                "each scenario its own name"
            )
    for c in controllers:
        registry.get(c)
    pairs = [_expand(s, members) for s in scenarios]
    expanded = [e for e, _ in pairs]
    labels = [
        (si, c, k) for c in controllers for si, e in enumerate(expanded) for k in range(len(e))
    ]
    parts = work_chunks(labels, [expanded[si][k] for si, _, k in labels], chunk, watch is not None)
    jobs = [
        Chunk(
            tuple(expanded[labels[i][0]][labels[i][2]] for i in part),
            tuple(labels[i][1] for i in part),
            paths,
            keep_nominal,
        )
        for part in parts
    ]
    engine = engine or LocalEngine()
    check_memory([j.scenarios for j in jobs], engine)
    done = _map(engine, jobs, parts, labels, watch, on_done)
    per: dict[tuple[int, str], list[MemberRun]] = {}
    for part, part_runs in zip(parts, done, strict=True):
        for i, run in zip(part, part_runs, strict=True):
            per.setdefault(labels[i][:2], []).append(run)
    out: Ensembles = {name: {} for name in names}
    for si, name in enumerate(names):
        for c in controllers:
            out[name][c] = sorted(per[(si, c)], key=lambda r: r.member)
            for r in out[name][c] if pairs[si][1] else ():
                r.draw = pairs[si][1][r.member]
    return out


def work_chunks(
    labels: Sequence[tuple[Any, str, int]],
    scenarios: Sequence[Scenario],
    size: int,
    nominal_apart: bool = False,
) -> list[list[int]]:
    """Cut members into fixed chunks of ``size`` that share a model structure.

    Args:
        labels: ``(scenario or point, controller, member)`` of each member, controller by
            controller (a chunk then holds few controllers, each a large batch).
        scenarios: each member's scenario.
        size: members a chunk; fixed by the command, never by the workers.
        nominal_apart: the nominal members (member 0) in chunks of their own, first.

    Returns:
        Each chunk's indices into ``labels``.
    """
    keys = [
        (nominal_apart and lab[2] == 0, structure_key(s))
        for lab, s in zip(labels, scenarios, strict=True)
    ]
    order = sorted(range(len(labels)), key=lambda i: not keys[i][0])  # stable: nominal first
    parts = grouped_chunks([keys[i] for i in order], size)
    return [[order[j] for j in part] for part in parts]


Watch = Callable[[Scenario, str], Sequence[Any]]
"""``watch(nominal scenario, controller)``: the loop observers of a nominal member."""


def _map(
    engine: Engine,
    jobs: list[Chunk],
    parts: list[list[int]],
    labels: list[tuple[int, str, int]],
    watch: Watch | None,
    on_done: Callable[[int, int], None] | None,
) -> list[list[MemberRun]]:
    """Run the chunks: those of watched members here, as the engine runs the others."""
    lock = threading.Lock()
    finished = 0

    def count(_index: int, _result: list[MemberRun]) -> None:
        nonlocal finished
        with lock:
            finished += 1
            if on_done is not None:
                on_done(finished, len(jobs))

    local: dict[int, dict[int, Sequence[Any]]] = {}
    if watch is not None:
        for j, part in enumerate(parts):
            looks = {
                m: watch(jobs[j].scenarios[m], labels[i][1])
                for m, i in enumerate(part)
                if labels[i][2] == 0
            }
            if any(looks.values()):
                local[j] = looks
    if not local:
        return engine.map(simulate_chunk, jobs, count)
    results: list[Any] = [None] * len(jobs)
    failed: list[BaseException] = []

    def here() -> None:
        # in a thread beside the engine's map, which keeps the main thread (signals go there)
        try:
            for j, looks in local.items():
                results[j] = simulate_chunk(jobs[j], looks)
                count(j, results[j])
        except BaseException as exc:  # handed to the main thread below
            failed.append(exc)

    thread = threading.Thread(target=here, name="watched-chunks", daemon=True)
    thread.start()
    rest = [j for j in range(len(jobs)) if j not in local]
    mapped = engine.map(simulate_chunk, [jobs[j] for j in rest], count)
    for j, value in zip(rest, mapped, strict=True):
        results[j] = value
    thread.join()
    if failed:
        raise failed[0]
    return results


def compare_results(
    metrics: Mapping[str, Mapping[str, Sequence[Mapping[str, Any]]]],
) -> dict[str, dict[str, dict[str, Any]]]:
    """The compare JSON of ``docs/formats.md`` from every member's metrics.

    Args:
        metrics: ``{scenario: {controller: [metrics of member 0, member 1, ...]}}``; every
            controller of a scenario has the same members.

    Returns:
        ``{scenario: {controller: {<member 0's metrics>, "members": [...], "summary": {...},
        "paired": {other controller: {metric: {"mean_diff", "ci95", "win_rate", "n"}}}}}}``.
    """
    out: dict[str, dict[str, dict[str, Any]]] = {}
    for scenario, per in metrics.items():
        sizes = {c: len(m) for c, m in per.items()}
        if len(set(sizes.values())) > 1:
            raise ValueError(f"{scenario}: controllers have different members: {sizes}")
        columns = {
            c: {k: np.array([_number(m[k]) for m in ms]) for k in METRIC_NAMES}
            for c, ms in per.items()
        }
        out[scenario] = {}
        for c, ms in per.items():
            col = columns[c]
            summary: dict[str, Any] = {k: statistics.summary(col[k]) for k in SUMMARY_METRICS}
            summary["diverged"] = statistics.rate(col["diverged"].astype(bool))
            pairs = {
                other: {k: statistics.paired(col[k], columns[other][k]) for k in PAIRED_METRICS}
                for other in per
                if other != c
            }
            out[scenario][c] = {
                **dict(ms[0]),
                "members": [dict(m) for m in ms],
                "summary": summary,
                "paired": pairs,
            }
    return out


def _number(value: Any) -> float:
    return float("nan") if value is None else float(value)


def member_metrics(runs: Ensembles) -> dict[str, dict[str, list[dict[str, Any]]]]:
    """``{scenario: {controller: [metrics of each member]}}`` from :func:`run_ensembles`.

    A family's member also has its drawn values under ``"draw"``.
    """
    return {s: {c: [_with_draw(m) for m in ms] for c, ms in per.items()} for s, per in runs.items()}


def _with_draw(m: MemberRun) -> dict[str, Any]:
    return m.metrics if m.draw is None else {**m.metrics, "draw": m.draw}


def diverged_counts(
    results: Mapping[str, Mapping[str, Mapping[str, Any]]],
) -> list[tuple[str, str, int, int]]:
    """``(scenario, controller, diverged, members)`` where any member diverged (compare JSON in)."""
    out = []
    for scenario, per in results.items():
        for controller, entry in per.items():
            members = entry["members"]
            n = sum(bool(m["diverged"]) for m in members)
            if n:
                out.append((scenario, controller, n, len(members)))
    return out


def compare(
    scenarios: Sequence[Scenario],
    controllers: Sequence[str],
    *,
    members: int | None = None,
    engine: Engine | None = None,
    chunk: int = CHUNK,
) -> dict[str, dict[str, dict[str, Any]]]:
    """The compare JSON of every scenario's ensemble with every controller (one call).

    :func:`run_ensembles` then :func:`compare_results`; the arguments are theirs.
    """
    runs = run_ensembles(scenarios, controllers, members=members, engine=engine, chunk=chunk)
    return compare_results(member_metrics(runs))
