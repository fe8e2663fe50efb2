"""Ensembles: a scenario's members, each a small, seeded perturbation of the nominal one.

Member 0 is the scenario itself. Member ``k >= 1`` draws its perturbations from a generator
seeded by ``numpy.random.SeedSequence(scenario.seed, spawn_key=(k,))`` alone, so every
controller meets the same members (a paired design) and one member can be rebuilt without
the others (``wmr-mj run SCENARIO --member K``). The draws come in a fixed order whatever
the standard deviations are, so switching one perturbation off leaves the others' draws
unchanged. The drawn values are overrides of the nominal scenario's keys
(``initial.x``, ``terrain.patches[0].mu``, ...), applied and checked by
:meth:`~wmr_mj.scenario.Scenario.with_overrides` as any override is.

What a member perturbs (the ``[ensemble]`` table,
:class:`~wmr_mj.config.ensemble.EnsembleParams`): the initial
pose, the friction of the base ground and of each patch (log-normal scale factors), each
patch's position, the sensor noise seed, and the true robot's mass and yaw inertia against
the nominal ones the controllers keep (``Scenario.true_robot``).
"""

from __future__ import annotations

import dataclasses
import math
from typing import TYPE_CHECKING, Any

import numpy as np

from ..config.ensemble import MAX_MEMBERS
from ..errors import ArgumentError, InputError
from ..plants.terrain import Patch

if TYPE_CHECKING:
    from ..scenario import Scenario

_BASE_DRAWS = 6
"""Standard normals every member draws first: x, y, theta, base mu, mass, inertia."""


def _shift(i: int, patch: Patch, dx: float, dy: float) -> dict[str, Any]:
    """The overrides moving patch ``i`` by ``(dx, dy)`` m (a strip only across its band)."""
    return {f"terrain.patches[{i}].{k}": v for k, v in patch.form.moved(dx, dy).items()}


def member(scenario: Scenario, k: int) -> Scenario:
    """Member ``k`` of ``scenario``'s ensemble; member 0 is ``scenario`` itself.

    Args:
        scenario: the nominal scenario (not itself a member ``k >= 1``).
        k: member index, ``0 <= k``; it need not be below ``ensemble.members``, so a larger
            ensemble extends a smaller one with the same first members.

    Raises:
        InputError: ``k`` is negative or ``scenario`` is already a perturbed member, or the
            member fails a load check (``SOURCE: member K: KEY: expected ...``: its draws
            took the true robot's inertia below what the wheels take, say).
    """
    if isinstance(k, bool) or not isinstance(k, int) or k < 0:
        raise InputError(f"{scenario.source}: member: expected an integer >= 0, got {k!r}")
    if scenario.member != 0:
        raise InputError(
            f"{scenario.source}: member {k}: expected the nominal scenario, got member "
            f"{scenario.member} (members are drawn from the nominal one)"
        )
    if k == 0:
        return scenario
    p = scenario.ensemble
    rng = np.random.default_rng(np.random.SeedSequence(scenario.seed, spawn_key=(k,)))
    z = rng.standard_normal(_BASE_DRAWS).tolist()  # Python floats, not numpy scalars
    sensor_seed = int(rng.integers(0, 2**31 - 1))
    patch_z = rng.standard_normal((len(scenario.terrain.patches), 3)).tolist()
    init = scenario.initial
    drawn: dict[str, Any] = {
        "initial.x": init.x + p.initial_x_sd * z[0],
        "initial.y": init.y + p.initial_y_sd * z[1],
        "initial.theta": init.theta + p.initial_theta_sd * z[2],
        "terrain.mu": scenario.terrain.mu * math.exp(p.mu_sd * z[3]),
    }
    for i, (patch, pz) in enumerate(zip(scenario.terrain.patches, patch_z, strict=True)):
        drawn.update(_shift(i, patch, p.patch_shift_sd * pz[1], p.patch_shift_sd * pz[2]))
        drawn[f"terrain.patches[{i}].mu"] = patch.mu * math.exp(p.patch_mu_sd * pz[0])
    if p.sensor_seed:
        drawn["seed"] = sensor_seed
    true_robot = scenario.true_robot
    if p.mass_sd or p.inertia_sd:
        nominal = scenario.plant_robot
        true_robot = dataclasses.replace(
            nominal,
            m=nominal.m * math.exp(p.mass_sd * z[4]),
            I=nominal.I * math.exp(p.inertia_sd * z[5]),
        )
    return scenario.with_overrides(
        drawn, f"{scenario.source}: member {k}", true_robot=true_robot, member=k
    )


def ensemble(scenario: Scenario, members: int | None = None) -> list[Scenario]:
    """The members of ``scenario``'s ensemble, member 0 first.

    Args:
        scenario: the nominal scenario.
        members: how many (default: the scenario's ``ensemble.members``).

    Raises:
        InputError: ``members`` is not a positive integer.
    """
    n = scenario.ensemble.members if members is None else members
    if isinstance(n, bool) or not isinstance(n, int) or not 1 <= n <= MAX_MEMBERS:
        raise ArgumentError("members", f"expected an integer in 1..{MAX_MEMBERS}, got {n!r}")
    return [member(scenario, k) for k in range(n)]
