"""Units of work: members that share a model structure, simulated as one batch.

A :class:`Chunk` holds members of any scenarios and controllers (:func:`work_chunks` cuts
them, fixed by the command, never by the workers); :func:`simulate_chunk`, the function
every engine maps, hands back a :class:`MemberRun` per member: its metrics and, when asked,
its path and the nominal member's full run. ``compare``, ``sweep`` and ``tune`` all run
their members this way.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from ..plants import structure_key
from ..scenario import Scenario
from .engine import grouped_chunks

PATH_EVERY = 10
"""A member's path keeps every PATH_EVERY-th sample of its trace (x, y)."""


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
