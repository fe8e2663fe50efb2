"""The batched closed loop, its trace and its plants (see :mod:`wmr_mj.sim.loop`)."""

from ..types import INTERNAL_CHANNELS
from .closed_loop import ClosedLoop
from .loop import simulate, simulate_batch
from .plant import structure_key
from .trace import CHANNELS, Run

__all__ = [
    "CHANNELS",
    "INTERNAL_CHANNELS",
    "ClosedLoop",
    "Run",
    "simulate",
    "simulate_batch",
    "structure_key",
]
