"""Batched plants: a member's numbers do not depend on the batch it is in, nor its place there.

Every member is driven by its own torque sequence; it is run alone (a batch of one) and inside
batches of other sizes and orders, and every measured and true channel must agree bit for bit.
"""

from __future__ import annotations

import math

import mujoco
import numpy as np
import pytest

from wmr_mj.plants.ideal import BatchIdealPlant, IdealPlantParams
from wmr_mj.plants.mujoco import BatchMujocoPlant, Member, MujocoParams, MujocoPlant
from wmr_mj.plants.mujoco.motor import torque_speed_limit
from wmr_mj.plants.terrain import Patch, Terrain
from wmr_mj.types import BatchMeasurement, BatchTruth, Pose, RobotParams

DT = 0.002
PERIODS = 150  # 0.3 s: long enough for the patchy members to cross their patch edges

PATCHY = Terrain(
    0.9,
    (
        Patch("rect", 0.3, x=(0.25, 2.0), y=(-1.0, 1.0)),
        Patch("circle", 0.05, center=(0.2, 0.5), radius=0.3),
        Patch("strip", 0.5, y=(-0.5, -0.42)),
    ),
)


def members(tire: str) -> list[Member]:
    base = MujocoParams(tire=tire)
    soft = MujocoParams(tire=tire, tire_slip_stiffness=12.0, tire_relaxation_y=0.04)
    return [
        Member(RobotParams(), Terrain(0.9), base, Pose()),
        Member(RobotParams(m=6.0, I=4.8), PATCHY, soft, Pose(-0.12, 0.0, 0.05)),
        Member(RobotParams(m=4.5, I=3.7), Terrain(0.3), base, Pose(-1.0, 2.0, -2.0)),
        Member(RobotParams(), PATCHY, base, Pose(0.0, 0.3, 0.0)),
    ]


def torques(k: int, who: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Member ``who``'s torques at period ``k``: its own sequence, wherever it sits."""
    tau_L = 1.5 + 0.8 * np.sin(0.03 * k + who)
    tau_R = 1.8 + 0.8 * np.cos(0.021 * k + 2.0 * who)
    return tau_L, tau_R


def record(plant: BatchMujocoPlant | BatchIdealPlant, who: np.ndarray) -> np.ndarray:
    """Every channel of measure() and truth() over the run, (periods, channels, B)."""
    rows = []
    active = np.ones(plant.size, dtype=bool)
    for k in range(PERIODS):
        m, t = plant.measure(), plant.truth()
        rows.append(
            [getattr(m, f) for f in BatchMeasurement.__slots__[1:]]  # type: ignore[attr-defined]
            + [getattr(t, f) for f in BatchTruth._fields]
        )
        plant.apply(*torques(k, who))
        plant.advance(DT, active)
        assert plant.problems() == {}
    return np.array(rows)


def same(a: np.ndarray, b: np.ndarray) -> bool:
    return bool(np.array_equal(a, b, equal_nan=True))


@pytest.mark.parametrize(
    "tire",
    ["coulomb", *(pytest.param(t, marks=pytest.mark.slow) for t in ("fiala", "magic_formula"))],
)
def test_a_member_gives_the_same_numbers_alone_and_in_any_batch(tire: str) -> None:
    pool = members(tire)
    alone = [record(BatchMujocoPlant([m], 1e-3), np.array([i])) for i, m in enumerate(pool)]
    for order in ([3, 1, 0, 2], [2, 3]):
        batch = BatchMujocoPlant([pool[i] for i in order], 1e-3)
        got = record(batch, np.array(order))
        for pos, i in enumerate(order):
            assert same(got[:, :, pos], alone[i][:, :, 0]), (tire, order, i)
    # The patchy members really crossed patch edges (friction changed under a wheel).
    mu_L = alone[1][:, 10 + BatchTruth._fields.index("mu_L"), 0]
    assert len(set(mu_L.tolist())) > 1


def test_the_scalar_plant_is_the_batch_of_one() -> None:
    m = members("coulomb")[1]
    plant = MujocoPlant(m.robot, m.terrain, m.params, 1e-3, m.initial)
    batch = BatchMujocoPlant([m], 1e-3)
    for k in range(100):
        tau_L, tau_R = torques(k, np.array([1]))
        plant.apply(float(tau_L[0]), float(tau_R[0]))
        plant.advance(DT)
        batch.apply(tau_L, tau_R)
        batch.advance(DT, np.ones(1, dtype=bool))
    assert plant.truth().x == batch.truth().x[0] and plant.truth().y == batch.truth().y[0]
    assert plant.measure().theta == batch.measure().theta[0]


def test_a_stopped_member_keeps_its_state_and_leaves_the_others_alone() -> None:
    pool = members("fiala")[:3]
    ref = BatchMujocoPlant(pool, 1e-3)
    test = BatchMujocoPlant(pool, 1e-3)
    who = np.arange(3)
    for k in range(60):
        active = np.array([True, k < 20, True])
        for plant in (ref, test):
            plant.apply(*torques(k, who))
        ref.advance(DT, np.ones(3, dtype=bool))
        test.advance(DT, active)
        if k == 19:
            frozen = test.truth()
    got, want = test.truth(), ref.truth()
    for f in ("x", "y", "theta", "v", "normal_L", "Fx_R"):
        assert same(getattr(got, f)[[0, 2]], getattr(want, f)[[0, 2]]), f
        assert getattr(got, f)[1] == getattr(frozen, f)[1], f
    assert test.physics_steps.tolist() == [120, 40, 120]


def test_the_ideal_batch_gives_each_member_its_own_numbers() -> None:
    robots = [RobotParams(), RobotParams(m=6.0, I=4.5), RobotParams(torque_limit=1.0)]
    params = [
        IdealPlantParams(),
        IdealPlantParams(disturbance="none", slip_L=0.1, slip_amp_R=0.05, slip_freq=2.0),
        IdealPlantParams(skid_u=0.02, skid_amp=0.01, skid_freq=3.0, v0=0.5),
    ]
    poses = [Pose(), Pose(1.0, -1.0, 0.5), Pose(0.0, 2.0, -math.pi)]

    def run(order: list[int]) -> np.ndarray:
        plant = BatchIdealPlant(
            [robots[i] for i in order], [params[i] for i in order], 1e-3, [poses[i] for i in order]
        )
        return record(plant, np.array(order))

    alone = [run([i]) for i in range(3)]
    got = run([2, 0, 1])
    for pos, i in enumerate([2, 0, 1]):
        assert same(got[:, :, pos], alone[i][:, :, 0]), i


@pytest.mark.parametrize("caution", [3.0, 0.0])
def test_whole_periods_on_patchy_ground_are_exactly_single_steps_with_mu_below_the_hub(
    caution: float,
) -> None:
    # The reference: a copy of the settled member stepped one physics step at a time, the
    # pair friction set to Terrain.mu_at below each hub before every step. Caution 0 tries
    # every period whole, so the periods that cross an edge are rolled back and redone.
    m = members("coulomb")[1]
    plant = BatchMujocoPlant([m], 1e-3)
    plant.caution = caution
    model, data = plant.models[0], plant.datas[0]
    ref = mujoco.MjData(model)
    mujoco.mj_copyData(ref, model, data)
    a, b = plant.qpos_adr["root"], m.robot.b
    pairs = [model.pair("wheel_L_floor").id, model.pair("wheel_R_floor").id]
    wheels = [plant.dof_adr["wheel_L"], plant.dof_adr["wheel_R"]]
    one = np.ones(1, dtype=bool)
    for k in range(PERIODS):
        tau = np.array(torques(k, np.array([1]))).T  # (1, 2)
        plant.apply(tau[:, 0], tau[:, 1])
        plant.advance(DT, one)
        lim = np.array([[m.robot.torque_limit]])
        ref.ctrl[:] = torque_speed_limit(
            tau, ref.qvel[wheels][None, :], lim, np.array([[m.params.motor_no_load_speed]])
        )[0]
        for _ in range(2):
            x, y, _z, qw, qx, qy, qz = ref.qpos[a : a + 7]
            ex, ey = b * 2 * (qx * qy - qw * qz), b * (1 - 2 * (qx * qx + qz * qz))
            for pair, sign in zip(pairs, (1.0, -1.0), strict=True):
                model.pair_friction[pair, :2] = m.terrain.mu_at(x + sign * ex, y + sign * ey)
            mujoco.mj_step(model, ref)
        # model.pair_friction is shared: put back what the plant wrote for its next step.
        plant.worlds.gather([0])
        for side in (0, 1):
            plant.worlds.set_mu(0, side, float(plant.friction.mu[0, side]))
        w = plant.worlds  # the member steps as a row; Q, V as the period left it
        assert np.array_equal(ref.qpos, w.Q[0]) and np.array_equal(ref.qvel, w.V[0]), k
    counts = plant.counts
    assert counts["whole"] > 50 and counts["single"] > 5, counts  # measured 138 and 37
    assert (counts["rolled_back"] > 0) == (caution == 0.0), counts


@pytest.mark.parametrize("caution", [3.0, pytest.param(0.0, marks=pytest.mark.slow)])
def test_the_lone_float_plant_is_its_batch_of_one_bit_for_bit_on_patchy_ground(
    caution: float,
) -> None:
    # MujocoPlant steps a Coulomb member on floats: its own copy of the period logic (whole
    # periods, rollbacks at patch edges, single steps). Caution 0 forces rollbacks.
    m = members("coulomb")[1]
    lone = MujocoPlant(m.robot, m.terrain, m.params, 1e-3, m.initial)
    batch = BatchMujocoPlant([m], 1e-3)
    lone.caution = batch.caution = caution
    settled = dict(batch.counts)  # the batch counts its settling too
    one = np.ones(1, dtype=bool)
    for k in range(PERIODS):
        tau_L, tau_R = torques(k, np.array([1]))
        lone.apply(float(tau_L[0]), float(tau_R[0]))
        batch.apply(tau_L, tau_R)
        lone.advance(DT)
        batch.advance(DT, one)
        got, want = lone.truth(), batch.truth()
        for f in BatchTruth._fields:
            assert same(np.asarray(getattr(got, f), dtype=float), getattr(want, f)[0]), (k, f)
        meas, ref = lone.measure(), batch.measure()
        for f in BatchMeasurement.__slots__[1:]:  # type: ignore[attr-defined]
            assert same(np.asarray(getattr(meas, f)), getattr(ref, f)[0]), (k, f)
    since = {key: batch.counts[key] - settled[key] for key in settled}
    assert lone.counts == since, (lone.counts, since)
    assert (lone.counts["rolled_back"] > 0) == (caution == 0.0), lone.counts


def test_a_batch_settles_its_members_together(monkeypatch: pytest.MonkeyPatch) -> None:
    """Building B tyre members takes one settling's tyre steps, not B of them (each step's
    forces are computed for the whole batch), and members with other settle times settle
    for their own time."""
    from wmr_mj.plants.mujoco.contact import TireContact

    calls: list[int] = []
    step = TireContact.step

    def counted(self: TireContact, *args: object, **kwargs: object) -> object:
        calls.append(1)
        return step(self, *args, **kwargs)  # type: ignore[arg-type]

    monkeypatch.setattr(TireContact, "step", counted)
    one = members("fiala")
    short = Member(
        one[0].robot, one[0].terrain, MujocoParams(tire="fiala", settle_time=0.1), Pose()
    )
    plant = BatchMujocoPlant([*one, short], 0.001)
    settle = round(MujocoParams().settle_time / 0.001)
    assert len(calls) == settle + round(0.1 / 0.001)  # a run for each settle time
    alone = BatchMujocoPlant([short], 0.001)
    assert np.array_equal(alone.datas[0].qpos, plant.datas[len(one)].qpos)


def test_a_member_stepped_as_a_row_reports_its_own_mujoco_warning() -> None:
    # A batch steps its members as rows of one mujoco.batch.Batch: a warning raised in one
    # row (an infinite velocity: MuJoCo warns and resets that member) names that member only.
    plant = BatchMujocoPlant(members("coulomb")[:2], 1e-3)
    assert plant.worlds.rows is not None and plant.problems() == {}
    plant.worlds.rows.bind("qvel")[1, 0] = math.inf
    plant.apply(np.zeros(2), np.zeros(2))
    plant.advance(DT, np.ones(2, dtype=bool))
    problems = plant.problems()
    assert list(problems) == [1], problems
    assert "mjWARN_BADQVEL (1 times" in problems[1], problems
