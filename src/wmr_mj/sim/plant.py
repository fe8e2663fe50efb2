"""The plants of a batch: which scenarios may share one, and building it.

:func:`wmr_mj.plants.structure_key` groups the scenarios; a group of several runs on the
batched plant of :func:`wmr_mj.plants.build_batch`, a lone member on its scalar plant: a
:class:`~wmr_mj.types.Plant` of one on floats (the same code as a batch of one).
"""

from __future__ import annotations

from collections.abc import Sequence

from ..plants import build_batch, plant_kind, structure_key
from ..scenario import Scenario
from ..types import Plant

__all__ = ["build_group", "build_plant", "structure_key"]


def build_plant(scenario: Scenario) -> Plant:
    """The scalar plant a scenario names, at its initial pose."""
    return plant_kind(scenario.plant.kind).build(scenario)


def build_group(scenarios: Sequence[Scenario]) -> Plant:
    """The plant of scenarios of one structure key: a lone member's on floats."""
    if len(scenarios) == 1:
        return build_plant(scenarios[0])
    return build_batch(scenarios)
