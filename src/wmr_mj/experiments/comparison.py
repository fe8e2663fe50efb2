"""Ensemble comparisons: every member of every scenario (or family) with every controller.

:func:`run_ensembles` cuts the work into fixed chunks (:func:`~.chunk.work_chunks`: members
of any scenario and controller that share a model structure, controller by controller),
hands them to an :class:`~wmr_mj.experiments.engine.Engine`, and collects per member a
:class:`~.chunk.MemberRun`. :func:`compare` runs them and returns the compare JSON of
``docs/formats.md`` (:func:`~.results.compare_results`).
"""

from __future__ import annotations

import threading
from collections.abc import Callable, Sequence
from typing import Any

from ..errors import InputError
from ..scenario import Scenario
from .chunk import Chunk, MemberRun, simulate_chunk, work_chunks
from .engine import CHUNK, Engine, LocalEngine, check_memory
from .ensemble import ensemble
from .family import Family
from .results import compare_results

__all__ = ["Ensembles", "Watch", "compare", "member_metrics", "run_ensembles"]

Ensembles = dict[str, dict[str, list[MemberRun]]]
"""``{scenario name: {controller: [member 0, member 1, ...]}}``."""


Watch = Callable[[Scenario, str], Sequence[Any]]
"""``watch(nominal scenario, controller)``: the loop observers of a nominal member."""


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


def member_metrics(runs: Ensembles) -> dict[str, dict[str, list[dict[str, Any]]]]:
    """``{scenario: {controller: [metrics of each member]}}`` from :func:`run_ensembles`.

    A family's member also has its drawn values under ``"draw"``.
    """
    return {s: {c: [_with_draw(m) for m in ms] for c, ms in per.items()} for s, per in runs.items()}


def _with_draw(m: MemberRun) -> dict[str, Any]:
    return m.metrics if m.draw is None else {**m.metrics, "draw": m.draw}


def compare(
    scenarios: Sequence[Scenario | Family],
    controllers: Sequence[str],
    *,
    members: int | None = None,
    engine: Engine | None = None,
    chunk: int = CHUNK,
) -> dict[str, dict[str, dict[str, Any]]]:
    """The compare JSON of every scenario's ensemble with every controller (one call).

    :func:`run_ensembles` then :func:`~.results.compare_results`, as ``wmr-mj compare``
    does; ``wmr_mj.compare`` is this function.

    Args:
        scenarios: nominal scenarios or families, each with its own name.
        controllers: registered controller names.
        members: members per scenario (default: each scenario's ``ensemble.members``, each
            family's ``members``).
        engine: where to run (default: :class:`LocalEngine` on every core).
        chunk: members per unit of work; fixes the numbers' grouping, never the workers.

    Returns:
        ``{scenario: {controller: {<member 0's metrics>, "members", "summary", "paired"}}}``
        (``docs/formats.md``).

    Raises:
        InputError: as :func:`run_ensembles`.
    """
    runs = run_ensembles(scenarios, controllers, members=members, engine=engine, chunk=chunk)
    return compare_results(member_metrics(runs))
