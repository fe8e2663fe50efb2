"""Plants: the MuJoCo robot on a friction field, and the paper's ideal model.

The kinds are registered by name in :mod:`.kinds` (:data:`PLANTS`).
:func:`build_plant` builds a scenario's scalar plant (a :class:`wmr_mj.types.Plant` of
one); :func:`structure_key` tells which scenarios can share one batch; :func:`build_batch`
builds the :class:`wmr_mj.types.Plant` for them (each member from ``scenario.plant_robot``,
at its own initial pose, on its own terrain, with its own plant parameters).
"""

from __future__ import annotations

from collections.abc import Hashable, Sequence
from typing import TYPE_CHECKING

from ..errors import WmrError
from .kinds import PLANTS, PlantKind, plant_kind, register_plant

if TYPE_CHECKING:
    from ..scenario import Scenario
    from ..types import Plant


def build_plant(scenario: Scenario) -> Plant:
    """The scalar plant a scenario names, at its initial pose (a plant of one)."""
    return plant_kind(scenario.plant.kind).build(scenario)


def structure_key(scenario: Scenario) -> Hashable:
    """What scenarios must share to run in one batch.

    The plant kind, physics and control step, the robot's geometry (``r``, ``b``) and the
    kind's own part (:attr:`PlantKind.structure`: for MuJoCo, the tyre kind). Everything else
    (mass, inertia, torque limit, terrain, initial pose, solver and tyre parameters) may
    differ between members.
    """
    p = scenario.plant
    robot = scenario.plant_robot
    own = plant_kind(p.kind).structure(scenario)
    return (p.kind, p.physics_dt, p.control_dt, robot.r, robot.b, own)


def build_batch(scenarios: Sequence[Scenario]) -> Plant:
    """The batched plant of ``scenarios``, member ``i`` built from ``scenarios[i]``.

    The MuJoCo members' models leave out the textures (nobody renders a batch; the scalar
    plant a lone run or a viewer uses keeps them).

    Raises:
        WmrError: if the scenarios are empty or their :func:`structure_key` differ.
    """
    if not scenarios:
        raise WmrError("build_batch: no scenarios")
    keys = {structure_key(s) for s in scenarios}
    if len(keys) != 1:
        raise WmrError(f"build_batch: scenarios of different structures {sorted(map(str, keys))}")
    return plant_kind(scenarios[0].plant.kind).build_batch(scenarios)


__all__ = [
    "PLANTS",
    "PlantKind",
    "build_batch",
    "build_plant",
    "plant_kind",
    "register_plant",
    "structure_key",
]
