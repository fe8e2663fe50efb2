"""Engines: map a picklable function over work items, in input order, wherever they run.

An :class:`Engine` only decides *where* work runs, never how it is cut: callers cut their
work into fixed chunks (:func:`grouped_chunks`: members that share a model structure, of any
scenario and controller, the chunk size fixed by the command), so every engine, whatever its
worker count, returns bit-identical numbers for the same command. :class:`LocalEngine`
(worker processes of this machine, surviving a dead worker) lives in :mod:`.pool`; the Dask
engine in :mod:`.dask_engine`.
"""

from __future__ import annotations

from collections.abc import Callable, Hashable, Sequence
from typing import Any, Protocol, TypeVar

from ..errors import ArgumentError
from .pool import LocalEngine

T = TypeVar("T")
R = TypeVar("R")

__all__ = ["CHUNK", "Engine", "LocalEngine", "check_memory", "chunks", "grouped_chunks"]

CHUNK = 64
"""Members per unit of work (default of ``--chunk``), of any scenarios and controllers that
share a model structure.

A batch pays a fixed cost a control period for each numpy operation of its laws, shared by
its members: a member of 8 costs more than a lone run, of 32 about 2.9x bare ``mj_step``, of
64 about 2.2x (docs/performance.md). Fewer, larger chunks leave fewer workers busy on a small
comparison; ``--chunk`` trades the one for the other."""


class Engine(Protocol):
    """Runs ``fn`` on every item and returns the results in input order.

    ``fn`` is a picklable top-level function; an exception it raises (a ``WmrError``)
    propagates to the caller intact. ``on_done(index, result)`` is called in the caller's
    process as each item finishes.
    """

    def map(
        self,
        fn: Callable[[T], R],
        items: Sequence[T],
        on_done: Callable[[int, R], None] | None = None,
    ) -> list[R]:
        """``[fn(item) for item in items]``, computed wherever the engine runs work."""
        ...


def chunks(count: int, size: int) -> list[range]:
    """``range(count)`` cut into consecutive ranges of ``size`` (the last may be shorter).

    Args:
        count: number of items, >= 0.
        size: chunk size, >= 1; fixed by the command, never by the number of workers.
    """
    if isinstance(size, bool) or size < 1:
        raise ArgumentError("chunk", f"expected an integer >= 1, got {size}")
    return [range(i, min(i + size, count)) for i in range(0, count, size)]


def grouped_chunks(keys: Sequence[Hashable], size: int) -> list[list[int]]:
    """Item indices cut into fixed chunks, items of one key together, ``size`` at a time.

    Items keep their order within a key; keys come in the order they first appear. The
    chunks depend on the items and ``size`` alone, never on the number of workers.

    Args:
        keys: each item's key (the model structure its batch must share).
        size: chunk size, >= 1.
    """
    chunks(0, size)  # checks the size
    groups: dict[Hashable, list[int]] = {}
    for i, key in enumerate(keys):
        groups.setdefault(key, []).append(i)
    return [idx[j : j + size] for idx in groups.values() for j in range(0, len(idx), size)]


def check_memory(units: Sequence[Sequence[Any]], engine: object) -> None:
    """InputError unless the traces of the units a local engine runs at once fit in memory.

    A scenario alone is checked at load (its trace at most half the memory available); a
    unit of work holds the traces of all its members, and each worker process one unit.

    Args:
        units: each unit of work's scenarios.
        engine: where they will run; only a :class:`LocalEngine` shares this machine's memory.
    """
    from ..config import scale

    if not units or not isinstance(engine, LocalEngine):
        return
    sizes = [sum(scale.trace_bytes(s) for s in unit) for unit in units]
    at_once = min(engine.workers, len(units))
    biggest = max(range(len(units)), key=sizes.__getitem__)
    need, budget = sizes[biggest] * at_once, scale.trace_budget()
    if need > budget:
        raise ArgumentError(
            "chunk",
            f"{at_once} unit(s) of work at once of up to {len(units[biggest])} "
            f"members would hold {scale.gib(need)} of traces, over the budget of "
            f"{scale.gib(budget)} (half the memory available): expected a smaller chunk or "
            "fewer workers",
        )
