"""The plant kinds by name: each its parameter table, what its batches share, its builders.

A scenario's ``plant.kind`` names one of :data:`PLANTS`; what depends on the kind asks its
:class:`PlantKind`: the loader for the ``[plant.KIND]`` table's class, the batching for the
kind's part of the structure key, the loop for the plant of one scenario or of a batch, the
scale guards for the time it settles before ``t = 0``. A kind's modules are imported on use
(MuJoCo's is a heavy import the ideal model never needs).
"""

from __future__ import annotations

from collections.abc import Callable, Hashable, Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING

from ..errors import WmrError

if TYPE_CHECKING:
    from ..scenario import Scenario
    from ..types import Plant


@dataclass(frozen=True)
class PlantKind:
    """A plant kind.

    Attributes:
        name: ``plant.kind`` in a scenario; its parameters are the ``[plant.NAME]`` table.
        params_cls: the table's frozen dataclass (a function: imported on use).
        structure: what members of one batch must share beyond the time steps and wheel
            geometry (a hashable part of :func:`wmr_mj.plants.structure_key`).
        build: the scalar plant of one scenario, at its initial pose.
        build_batch: the batched plant of scenarios of one structure key.
        settle_time: the time a scenario's plant is simulated before ``t = 0``, s.
    """

    name: str
    params_cls: Callable[[], type]
    structure: Callable[[Scenario], Hashable]
    build: Callable[[Scenario], Plant]
    build_batch: Callable[[Sequence[Scenario]], Plant]
    settle_time: Callable[[Scenario], float]


PLANTS: dict[str, PlantKind] = {}
"""The registered kinds by name, in registration order."""


def register_plant(kind: PlantKind) -> None:
    """Add a plant kind; ValueError if its name is taken."""
    if kind.name in PLANTS:
        raise ValueError(f"plant kind {kind.name!r} is registered twice")
    PLANTS[kind.name] = kind


def plant_kind(name: str) -> PlantKind:
    """The kind called ``name``; WmrError naming the known ones otherwise."""
    try:
        return PLANTS[name]
    except KeyError:
        raise WmrError(
            f"unknown plant kind {name!r}; expected one of: {', '.join(PLANTS)}"
        ) from None


# --------------------------------------------------------------------------- MuJoCo


def _mujoco_params() -> type:
    from .mujoco import MujocoParams

    return MujocoParams


def _mujoco_plant(s: Scenario) -> Plant:
    from .mujoco import MujocoPlant

    p = s.plant
    return MujocoPlant(s.plant_robot, s.terrain, p.mujoco, p.physics_dt, s.initial)


def _mujoco_batch(scenarios: Sequence[Scenario]) -> Plant:
    from .mujoco import BatchMujocoPlant, Member

    members = [Member(s.plant_robot, s.terrain, s.plant.mujoco, s.initial) for s in scenarios]
    # The members' models leave out the textures: nobody renders a batch.
    return BatchMujocoPlant(members, scenarios[0].plant.physics_dt, textures=False)


register_plant(
    PlantKind(
        "mujoco",
        _mujoco_params,
        structure=lambda s: s.plant.mujoco.tire,
        build=_mujoco_plant,
        build_batch=_mujoco_batch,
        settle_time=lambda s: s.plant.mujoco.settle_time,
    )
)


# --------------------------------------------------------------------------- ideal


def _ideal_params() -> type:
    from .ideal import IdealPlantParams

    return IdealPlantParams


def _ideal_plant(s: Scenario) -> Plant:
    from .ideal import IdealPlant

    return IdealPlant(s.plant_robot, s.plant.ideal, s.plant.physics_dt, s.initial)


def _ideal_batch(scenarios: Sequence[Scenario]) -> Plant:
    from .ideal import BatchIdealPlant

    return BatchIdealPlant(
        [s.plant_robot for s in scenarios],
        [s.plant.ideal for s in scenarios],
        scenarios[0].plant.physics_dt,
        [s.initial for s in scenarios],
    )


register_plant(
    PlantKind(
        "ideal",
        _ideal_params,
        structure=lambda s: None,
        build=_ideal_plant,
        build_batch=_ideal_batch,
        settle_time=lambda s: 0.0,
    )
)
