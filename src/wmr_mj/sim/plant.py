"""The plant of a group of scenarios: batched for several, scalar for one.

:func:`wmr_mj.plants.structure_key` groups the scenarios; a group of several runs on the
batched plant of :func:`wmr_mj.plants.build_batch`, a lone member on its scalar plant
(:func:`wmr_mj.plants.build_plant`): a :class:`~wmr_mj.types.Plant` of one on floats (the
same code as a batch of one).
"""

from __future__ import annotations

from collections.abc import Sequence

from ..plants import build_batch, build_plant, structure_key
from ..scenario import Scenario
from ..types import Plant

__all__ = ["build_group", "structure_key"]


def build_group(scenarios: Sequence[Scenario]) -> Plant:
    """The plant of scenarios of one structure key: a lone member's on floats."""
    if len(scenarios) == 1:
        return build_plant(scenarios[0])
    return build_batch(scenarios)
