"""Observers of a running closed loop: a hook every few control periods, not every period.

A live stream, a camera or an interactive viewer needs to see the run while it goes. The loop
calls each :class:`Observer` every ``observer.every`` control periods (and once before the
first period) with the number of periods done, the plant and the trace so far; the loop's
cost between calls is one integer comparison a period. An observer that returns True ends
the run there (a closed viewer window): the trace keeps the periods done and the run is not
marked diverged.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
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
    """When each observer is due, and the calls themselves."""

    def __init__(self, observers: Sequence[Observer], channels: Sequence[str]) -> None:
        """Schedule ``observers`` over a trace buffer whose rows are ``channels``."""
        for obs in observers:
            if int(obs.every) < 1:
                raise ValueError(f"observer {obs!r}: every = {obs.every}, expected >= 1")
        self.observers = tuple(observers)
        self.channels = tuple(channels)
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
        if not self.observers:
            return 1 << 62
        trace = {c: buf[i, :k] for i, c in enumerate(self.channels)}
        stop = False
        for i, obs in enumerate(self.observers):
            if self.due[i] == k:
                stop = bool(obs(k, plant, trace)) or stop
                self.due[i] = k + int(obs.every)
        return NEVER if stop else min(self.due)
