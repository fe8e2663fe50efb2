"""A :class:`~wmr_mj.types.BatchPlant` over B scalar plants, stepped one after another.

The batched loop's stand-in for plants that run one robot each (``types.Plant``): every call
loops over the members. Each member is its own plant, so its numbers cannot depend on the
batch.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import fields

import numpy as np

from ..types import BatchMeasurement, BatchTruth, Measurement, Plant, Truth

_MEAS = tuple(f.name for f in fields(Measurement))[1:]  # every field but t
_TRUTH = tuple(f.name for f in fields(Truth))


class ScalarPlants:
    """B scalar plants behind the batch protocol.

    Args:
        plants: one plant a member, all with the same control period.
    """

    def __init__(self, plants: Sequence[Plant]) -> None:
        self.plants = list(plants)

    @property
    def size(self) -> int:
        """B, the number of members."""
        return len(self.plants)

    @property
    def physics_steps(self) -> np.ndarray:
        """Physics steps each member has taken so far, (B,) int64."""
        return np.array([p.physics_steps for p in self.plants], dtype=np.int64)

    def apply(self, tau_L: np.ndarray, tau_R: np.ndarray) -> None:
        """Command wheel torques, (B,) N m each."""
        for p, tl, tr in zip(self.plants, tau_L.tolist(), tau_R.tolist(), strict=True):
            p.apply(tl, tr)

    def advance(self, dt: float, active: np.ndarray) -> None:
        """Integrate one control period for the members where ``active``."""
        for p, on in zip(self.plants, active.tolist(), strict=True):
            if on:
                p.advance(dt)

    def measure(self) -> BatchMeasurement:
        """Ideal sensor readings of every member now."""
        ms = [p.measure() for p in self.plants]
        cols = np.array([[getattr(m, f) for f in _MEAS] for m in ms], dtype=np.float64).T
        return BatchMeasurement(ms[0].t, *cols)

    def truth(self) -> BatchTruth:
        """Ground truth of every member now."""
        ts = [p.truth() for p in self.plants]
        cols = np.array([[getattr(t, f) for f in _TRUTH] for t in ts], dtype=np.float64).T
        return BatchTruth(*cols)

    def problems(self) -> dict[int, str]:
        """Members that must stop now, with the reason."""
        out = {}
        for i, p in enumerate(self.plants):
            issue = p.problem()
            if issue is not None:
                out[i] = issue
        return out
