"""The plant of a group of scenarios: batched for several, scalar for one.

:func:`wmr_mj.plants.structure_key` groups the scenarios; a group of several runs on the
batched plant of :func:`wmr_mj.plants.build_batch`, a lone member on its scalar plant
(:func:`wmr_mj.plants.build_plant`: the same code as a batch of one, on floats at its
interface).
"""

from __future__ import annotations

from collections.abc import Sequence

from ..plants import build_batch, build_plant, structure_key
from ..scenario import Scenario
from ..types import BatchPlant, Plant

__all__ = ["build_group", "structure_key"]


def build_group(scenarios: Sequence[Scenario]) -> tuple[BatchPlant | None, Plant | None]:
    """The plant of scenarios of one structure key.

    Returns:
        ``(batch, None)`` for several members, ``(None, single)`` for one: the member's scalar
        plant (the loop then runs on floats).
    """
    if len(scenarios) == 1:
        return None, build_plant(scenarios[0])
    return build_batch(scenarios), None
