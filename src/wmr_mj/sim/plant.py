"""The plants of a batch: which scenarios may share one, and building it.

Until the plants are batched themselves, a batch is B scalar plants behind
:class:`~wmr_mj.sim.adapter.ScalarPlants`; a batch of one runs its scalar plant directly.
"""

from __future__ import annotations

from collections.abc import Hashable, Sequence
from typing import Any

from ..scenario import Scenario
from ..types import Plant
from .adapter import ScalarPlants


def structure_key(scenario: Scenario) -> Hashable:
    """Scenarios with equal keys can share one batch (same plant kind and time steps)."""
    p = scenario.plant
    return (p.kind, p.physics_dt, p.control_dt)


def build_plant(scenario: Scenario) -> Plant:
    """The scalar plant a scenario names, at its initial pose."""
    p = scenario.plant
    if p.kind == "ideal":
        from ..plants.ideal import IdealPlant

        return IdealPlant(scenario.plant_robot, p.ideal, p.physics_dt, scenario.initial)
    from ..plants.mujoco import MujocoPlant

    return MujocoPlant(
        scenario.plant_robot, scenario.terrain, p.mujoco, p.physics_dt, scenario.initial
    )


def build_group(scenarios: Sequence[Scenario]) -> tuple[Any, Plant | None]:
    """The batch plant of scenarios of one structure key, and the scalar plant of a lone one.

    Returns:
        ``(batch, single)``: ``single`` is the member's own scalar plant when there is one
        member (the loop then runs on floats), else None.
    """
    plants = [build_plant(s) for s in scenarios]
    return ScalarPlants(plants), plants[0] if len(plants) == 1 else None
