"""The ``[ensemble]`` table: how many members a scenario's ensemble has, how each is perturbed.

What the draws do with it is :mod:`wmr_mj.experiments.ensemble`.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass

from ..errors import require

MAX_MEMBERS = 100_000
"""Largest ensemble a scenario may ask for."""


@dataclass(frozen=True)
class EnsembleParams:
    """The ``[ensemble]`` table: how many members and how each is perturbed.

    The defaults describe repeating one experiment on a real testbed: the robot placed by
    hand, friction and patch edges known to a few per cent and centimetres, the payload
    and its placement to a few per cent. ``members = 1`` (the default) runs the nominal
    scenario alone.

    Attributes:
        members: number of members, member 0 being the unperturbed scenario.
        initial_x_sd, initial_y_sd: standard deviation of the initial position, m.
        initial_theta_sd: standard deviation of the initial heading, rad.
        mu_sd: standard deviation of the log of the base friction's scale factor (a
            relative standard deviation for small values), -.
        patch_mu_sd: the same for each patch's friction, drawn per patch, -.
        patch_shift_sd: standard deviation of each patch's shift along x and along y, m
            (a strip moves across its band only).
        mass_sd, inertia_sd: standard deviation of the log of the true robot's mass and yaw
            inertia scale against the controllers' nominal ``robot``, -.
        sensor_seed: whether each member draws its own sensor noise seed (else all share
            the scenario's ``seed``).
    """

    members: int = 1
    initial_x_sd: float = 0.005
    initial_y_sd: float = 0.005
    initial_theta_sd: float = 0.005
    mu_sd: float = 0.03
    patch_mu_sd: float = 0.05
    patch_shift_sd: float = 0.02
    mass_sd: float = 0.03
    inertia_sd: float = 0.05
    sensor_seed: bool = True

    def __post_init__(self) -> None:
        require(
            1 <= self.members <= MAX_MEMBERS,
            "members",
            f"an integer in 1..{MAX_MEMBERS}",
            self.members,
        )
        for f in dataclasses.fields(self):
            if f.name.endswith("_sd"):
                value = getattr(self, f.name)
                require(math.isfinite(value) and value >= 0, f.name, "a number >= 0", value)
