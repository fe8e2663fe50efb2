"""Observers of a running closed loop: a hook every few control periods, not every period.

A live stream, a camera or an interactive viewer needs to see the run while it goes. The loop
calls each :class:`Observer` every ``observer.every`` control periods (and once before the
first period) with the number of periods done, the plant and the trace so far; the loop's
cost between calls is one integer comparison a period. An observer that returns True ends
the run there (a closed viewer window): the trace keeps the periods done and the run is not
marked diverged.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping, Sequence
from typing import Any, Protocol

import numpy as np

NEVER = -1
"""``Schedule.fire``'s answer when an observer asked to stop."""


class Observer(Protocol):
    """A hook the loop calls every :attr:`every` control periods."""

    every: int
    """Control periods between calls (>= 1)."""

    def __call__(self, k: int, plant: Any, trace: Mapping[str, np.ndarray]) -> bool:
        """Look at the run after ``k`` control periods (simulated time ``k * control_dt``).

        Args:
            k: periods done; ``trace`` holds samples ``0 .. k-1``.
            plant: the plant, in its state at time ``k * control_dt``.
            trace: channel -> the samples so far (views: copy what is kept).

        Returns:
            True to end the run here.

        """
        ...


class Schedule:
    """When each observer is due, and the calls themselves.

    Each observer watches one member of the batch (member 0 of a lone run).
    """

    def __init__(
        self,
        observers: Sequence[Observer],
        channels: Sequence[str],
        members: Sequence[int] | None = None,
    ) -> None:
        """Schedule ``observers`` (watching ``members``) over trace buffers of ``channels``."""
        for obs in observers:
            if int(obs.every) < 1:
                raise ValueError(f"observer {obs!r}: every = {obs.every}, expected >= 1")
        self.observers = tuple(observers)
        self.channels = tuple(channels)
        self.members = tuple(members) if members is not None else (0,) * len(self.observers)
        self.due = [0] * len(self.observers)

    def fire(self, k: int, plant: Any, buf: np.ndarray) -> int:
        """Call the observers due at period ``k``; return the next due period (or ``NEVER``).

        Args:
            k: periods done.
            plant: the plant.
            buf: the trace buffer, one row a channel, columns ``0 .. k-1`` filled.

        Returns:
            The next period at which an observer is due; ``NEVER`` if one asked to stop, and a
            period no run reaches when there are no observers.

        """
        due, ended = self.fire_members(k, plant, lambda _member: buf)
        return NEVER if ended else due

    def fire_members(
        self, k: int, plant: Any, buffer: Callable[[int], np.ndarray | None]
    ) -> tuple[int, set[int]]:
        """Call the observers due at period ``k``, each with its member's trace so far.

        Args:
            k: periods done.
            plant: the plant (a batched plant for a batch of several members).
            buffer: a member's trace buffer (one row a channel, columns ``0 .. k-1`` filled),
                or None for a member no longer looked at (its observers are dropped).

        Returns:
            ``(next due period, members whose observer asked to end them)``; the period is one
            no run reaches when no observer is left.

        """
        ended: set[int] = set()
        traces: dict[int, Mapping[str, np.ndarray] | None] = {}
        for i, obs in enumerate(self.observers):
            if self.due[i] != k:
                continue
            member = self.members[i]
            if member not in traces:
                buf = buffer(member)
                traces[member] = (
                    None if buf is None else {c: buf[j, :k] for j, c in enumerate(self.channels)}
                )
            trace = traces[member]
            if trace is None:
                self.due[i] = _LATER
                continue
            if obs(k, plant, trace):
                ended.add(member)
            self.due[i] = k + int(obs.every)
        return min(self.due, default=_LATER), ended


_LATER = 1 << 62
"""A period no run reaches."""
