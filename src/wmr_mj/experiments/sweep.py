"""Sweeps: a grid of scenario overrides, each point an ensemble run with every controller.

The work is cut into fixed batches (``chunk`` members that share a model structure, of any
grid points and controllers, controller by controller), the same for every engine and worker count,
so one command gives one set of numbers wherever it runs. An engine maps :func:`run_batch`
over the batches; finished batches go to the resume cache as they arrive. The result is the
sweep JSON of ``docs/formats.md``: ``{"axes": {key: values}, "points": [{"overrides": {...},
"results": <the compare JSON of that point>}, ...]}``. Wall-clock times are left out of it:
they differ from run to run and are not a result.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from typing import Any

from ..errors import ArgumentError
from ..scenario import Scenario
from .cache import Cache, cache_key
from .chunk import Chunk, simulate_chunk, work_chunks
from .engine import CHUNK, Engine, check_memory, chunks
from .ensemble import ensemble
from .grid import Axis, points, validate
from .results import compare_results

UNTIMED = ("wall_time_s",)
"""Metrics a sweep leaves empty (``null``): they measure the machine, not the controller."""


@dataclass(frozen=True)
class Batch:
    """One unit of work: members that share a model structure, each with its controller.

    Attributes:
        labels: ``(grid point, controller, member)`` of each member.
        scenarios: the members' scenarios.
    """

    labels: tuple[tuple[int, str, int], ...]
    scenarios: tuple[Scenario, ...]

    def key(self) -> str:
        """The cache key: the members' full specification, controllers, the version."""
        return cache_key((tuple(c for _, c, _ in self.labels), self.scenarios))


def run_batch(batch: Batch) -> list[dict[str, Any]]:
    """Run every member of ``batch`` as one chunk: a metrics dict a member, timings empty."""
    runs = simulate_chunk(Chunk(batch.scenarios, tuple(c for _, c, _ in batch.labels)))
    return [{**r.metrics, **dict.fromkeys(UNTIMED)} for r in runs]


@dataclass(frozen=True)
class Plan:
    """A validated sweep: its axes, points, member scenarios and batches."""

    scenario: str
    axes: tuple[Axis, ...]
    points: tuple[dict[str, Any], ...]
    members: tuple[tuple[Scenario, ...], ...]
    controllers: tuple[str, ...]
    batches: tuple[Batch, ...]


def plan(
    scenario: str,
    axes: Sequence[Axis],
    controllers: Sequence[str],
    members: int | None = None,
    overrides: Mapping[str, Any] | None = None,
    chunk: int = CHUNK,
) -> Plan:
    """Validate the whole sweep and cut it into batches; nothing runs.

    Args:
        scenario: a scenario path or bundled name.
        axes: the grid (see :mod:`wmr_mj.experiments.grid`).
        controllers: registered controller names.
        members: ensemble members a point (default: the scenario's own count).
        overrides: ``--set`` overrides applied to every point before the grid's.
        chunk: members a batch; fixed by the command, never by the workers.

    Raises:
        InputError: a bad point (named), controller, member count or chunk size.
    """
    from ..control import registry

    if not controllers:
        raise ArgumentError("controllers", "expected names like paper,uncompensated")
    for i, c in enumerate(controllers):
        registry.get(c)
        if c in controllers[:i]:
            raise ArgumentError("controllers", f"{c} is given twice")
    grid = points(axes)
    loaded = validate(scenario, dict(overrides or {}), grid)
    chunks(0, chunk)  # checks the size
    ensembles = tuple(tuple(ensemble(s, members)) for s in loaded)
    labels = [
        (p, c, k) for c in controllers for p, e in enumerate(ensembles) for k in range(len(e))
    ]
    parts = work_chunks(labels, [ensembles[p][k] for p, _, k in labels], chunk)
    batches = tuple(
        Batch(
            tuple(labels[i] for i in part),
            tuple(ensembles[labels[i][0]][labels[i][2]] for i in part),
        )
        for part in parts
    )
    return Plan(scenario, tuple(axes), tuple(grid), ensembles, tuple(controllers), batches)


def run(
    sweep: Plan,
    engine: Engine,
    cache: Cache | None = None,
    resume: bool = False,
    progress: Callable[[int, int], None] | None = None,
) -> dict[str, Any]:
    """Run a planned sweep on ``engine``; the sweep JSON (as Python values).

    Args:
        sweep: from :func:`plan`.
        engine: a local or Dask engine.
        cache: where finished batches are stored as they arrive (None: nowhere).
        resume: take batches already in ``cache`` instead of running them again.
        progress: called as ``progress(done, total)`` in batches, cached ones included.

    Raises:
        InputError: the batches a local engine runs at once would not fit in memory.
    """
    batches = sweep.batches
    check_memory([b.scenarios for b in batches], engine)
    keys = [b.key() for b in batches]
    results: list[list[dict[str, Any]] | None] = [None] * len(batches)
    if resume and cache is not None:
        for i, key in enumerate(keys):
            results[i] = cache.get(key)
    todo = [i for i, r in enumerate(results) if r is None]
    done = len(batches) - len(todo)
    if progress is not None:
        progress(done, len(batches))

    def finished(j: int, value: list[dict[str, Any]]) -> None:
        nonlocal done
        i = todo[j]
        results[i] = value
        if cache is not None:
            cache.put(keys[i], value)
        done += 1
        if progress is not None:
            progress(done, len(batches))

    engine.map(run_batch, [batches[i] for i in todo], on_done=finished)
    got: dict[tuple[int, str], list[tuple[int, dict[str, Any]]]] = {}
    for b, value in zip(batches, results, strict=True):
        for (p, c, k), metrics in zip(b.labels, value or [], strict=False):
            got.setdefault((p, c), []).append((k, metrics))
    out_points = []
    for p, point in enumerate(sweep.points):
        per = {
            c: [m for _, m in sorted(got.get((p, c), []), key=lambda km: km[0])]
            for c in sweep.controllers
        }
        name = sweep.members[p][0].name
        out_points.append({"overrides": dict(point), "results": compare_results({name: per})})
    return {"axes": {a.key: list(a.values) for a in sweep.axes}, "points": out_points}
