"""Both lane kinds give one member the same values: every method of ``Lanes`` on both.

A lone robot (:class:`FloatLanes`, floats) and a batch of one (:class:`ArrayLanes`, (1,) and
(1, 2) arrays) are built from one member and driven alike; each method of the protocol is
called on both, in one order (some change the state), and must give the same bits.
"""

from __future__ import annotations

import dataclasses
import inspect
from collections.abc import Callable
from typing import Any

import numpy as np
import pytest

from wmr_mj.plants.mujoco import BatchMujocoPlant, Member, MujocoParams, MujocoPlant
from wmr_mj.plants.mujoco.float_lanes import FloatLanes
from wmr_mj.plants.mujoco.lanes import ArrayLanes, Lanes
from wmr_mj.plants.mujoco.robots import MujocoRobots
from wmr_mj.plants.terrain import Patch, Terrain
from wmr_mj.types import Pose, RobotParams, Truth

DT = 0.002
PATCHY = Terrain(0.9, (Patch("rect", 0.3, x=(0.05, 2.0), y=(-1.0, 1.0)),))


def plants() -> tuple[MujocoRobots, MujocoRobots]:
    """A lone robot and a batch of one of the same member, 40 periods into a run."""
    member = Member(RobotParams(), PATCHY, MujocoParams(), Pose(0.0, 0.1, 0.2))
    lone = MujocoPlant(member.robot, member.terrain, member.params, 1e-3, member.initial)
    batch = BatchMujocoPlant([member], 1e-3)
    for k in range(40):
        tau_L, tau_R = 1.5 + 0.01 * k, 2.0 - 0.02 * k
        lone.apply(tau_L, tau_R)
        lone.advance(DT)
        batch.apply(np.array([tau_L]), np.array([tau_R]))
        batch.advance(DT, np.array([True]))
    assert isinstance(lone.lanes, FloatLanes) and isinstance(batch.lanes, ArrayLanes)
    return lone, batch


def bits(x: Any) -> Any:
    """A value in one shape for both kinds, as its bits: a lane (1, 2), a member's value (1,)."""
    if dataclasses.is_dataclass(x) or hasattr(x, "_fields"):  # records of either kind
        names = (
            [f.name for f in dataclasses.fields(x)] if dataclasses.is_dataclass(x) else x._fields
        )
        return {n: bits(getattr(x, n)) for n in names}
    if isinstance(x, list) and len(x) == 2 and not isinstance(x[0], np.ndarray | list):
        return raw(np.array([x], dtype=float))  # FloatLanes: a float a wheel
    if isinstance(x, list) and len(x) == 1 and isinstance(x[0], np.ndarray):
        return raw(np.asarray(x[0], dtype=float))  # ArrayLanes: one (B, 2) lane
    if isinstance(x, tuple | list):
        return [bits(v) for v in x]
    return raw(np.atleast_1d(np.asarray(x, dtype=float)))


def raw(a: np.ndarray) -> np.ndarray:
    """The float64 array's bits (so that -0.0 is not 0.0 and NaN equals itself)."""
    return np.ascontiguousarray(a).view(np.uint64)


def wrench(L: Lanes, p: MujocoRobots) -> Any:
    """Write a wrench through ``wrench_rows``, step it, return the state it led to."""
    for c in range(6):
        for row, value in zip(L.wrench_rows(), L.pair(0.5 + c, -0.25 * c), strict=True):
            row[c] = value
    L.step_wrenched([0])
    L.gather([0])
    return L.body()


def rows(L: Lanes, p: MujocoRobots) -> Any:
    """The wrench rows as (1, 2, 6): a lane's ``row[c]`` its component ``c``."""
    got = L.wrench_rows()
    if isinstance(L, ArrayLanes):
        return np.moveaxis(np.asarray(got[0]), 0, 2)
    return np.array([got])


def cleared(L: Lanes, p: MujocoRobots) -> Any:
    lane = L.pair(L.members([1.0]), L.members([2.0]))
    L.clear(lane, 0)
    return lane


def loads(L: Lanes, p: MujocoRobots, k: int, ids: list[int]) -> Any:
    sums, hit = L.pair(L.members([1.0]), L.members([2.0])), L.falses()
    L.add_period_loads(k, ids, sums, hit)
    return sums, hit


def copied(L: Lanes, p: MujocoRobots) -> Any:
    source = np.array([[1.0, 2.0]])
    lane = L.of(source)
    source[:] = 7.0  # a copy: the lane keeps its values
    return lane


def quiet(L: Lanes, p: MujocoRobots) -> Any:
    with L.quiet() as inside:
        return inside is None or isinstance(inside, np.errstate)


def torques(L: Lanes, p: MujocoRobots) -> Any:
    L.set_torques([0], L.pair(L.members([0.5]), L.members([-0.25])))
    return p.worlds.torques() if isinstance(L, ArrayLanes) else p.datas[0].ctrl[None, [0, 1]]


def record(L: Lanes, p: MujocoRobots) -> Any:
    values = [L.members([0.5 * i]) for i in range(len(Truth._fields))]
    flags = [i for i, f in enumerate(Truth._fields) if f.startswith("contact_")]
    for i in flags:
        values[i] = values[i] > 0.0
    return L.record(*values)


CASES: dict[str, Callable[[Lanes, MujocoRobots], Any]] = {
    "sides": lambda L, p: np.concatenate([np.atleast_1d(s) for s in L.sides]).tolist(),
    "size": lambda L, p: L.size,
    "worlds": lambda L, p: L.worlds is p.worlds,
    "members": lambda L, p: L.members([0.25]),
    "each": lambda L, p: L.each(L.members([0.25])),
    "zeros": lambda L, p: L.zeros(),
    "falses": lambda L, p: L.falses(),
    "of": copied,
    "pair": lambda L, p: L.pair(L.members([1.0]), L.members([-2.0])),
    "columns": lambda L, p: L.columns(L.pair(L.members([1.0]), L.members([2.0])), L.zeros()),
    "clear": cleared,
    "mask": lambda L, p: L.mask([0]),
    "quiet": quiet,
    "gather": lambda L, p: (L.gather([0]), L.body())[1],
    "start_speeds": lambda L, p: L.start_speeds(),
    "body": lambda L, p: L.body(),
    "hub_arrays": lambda L, p: L.hub_arrays(),
    "wheel_speeds": lambda L, p: L.wheel_speeds(),
    "touch": lambda L, p: L.touch(),
    "contact_forces": lambda L, p: L.contact_forces(),
    "add_period_loads": lambda L, p: (loads(L, p, 2, [0]), loads(L, p, 2, [])),
    "measurement": lambda L, p: L.measurement(0.25, L.body(), L.members([0.3])),
    "record": record,
    "finite": lambda L, p: L.finite(),
    "live_mu": lambda L, p: L.live_mu(p.friction),
    "sample_mu": lambda L, p: L.sample_mu(p.friction, L.body(), [0]),
    "set_torques": torques,
    "wrench_rows": rows,
    "step_wrenched": wrench,
}
"""Each member of the protocol -> what it gives (or does) on a lane kind, in calling order."""


def protocol_members() -> set[str]:
    methods = {n for n, v in vars(Lanes).items() if inspect.isfunction(v) and n[0] != "_"}
    return methods | set(Lanes.__annotations__)


def test_every_member_of_the_protocol_has_a_case() -> None:
    assert set(CASES) == protocol_members()


@pytest.fixture(scope="module")
def pair() -> tuple[MujocoRobots, MujocoRobots]:
    return plants()


def test_both_lane_kinds_give_the_same_bits(pair: tuple[MujocoRobots, MujocoRobots]) -> None:
    lone, batch = pair
    for name, case in CASES.items():
        a, b = bits(case(lone.lanes, lone)), bits(case(batch.lanes, batch))
        np.testing.assert_equal(a, b, err_msg=name)
        assert not isinstance(a, np.ndarray) or a.size, name
    # the plants stepped alike through the lanes: the robots end where they end
    np.testing.assert_equal(bits(lone.truth()), bits(batch.truth()))
