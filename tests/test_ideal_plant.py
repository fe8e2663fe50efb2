"""The ideal plant: (19) with the paper's Fbar, kinematics (6) with slip and skid, RK4."""

from __future__ import annotations

import math

import numpy as np
import pytest

from wmr_mj.errors import ParamError
from wmr_mj.kinematics import wheel_to_body
from wmr_mj.plants.ideal import IdealPlant, IdealPlantParams, ideal_dynamics, slip_profile
from wmr_mj.types import Pose, RobotParams

ROBOT = RobotParams(torque_limit=50.0)
SLIPPY = IdealPlantParams(
    slip_L=0.04, slip_R=0.02, slip_amp_L=0.02, slip_amp_R=0.03, slip_freq=1.3,
    slip_phase_R=0.5, skid_u=0.01, skid_amp=0.05, skid_freq=0.7,
)  # fmt: skip


def test_constant_torque_without_disturbance_is_uniform_acceleration() -> None:
    # Fbar = 0: v_w(t) = F t / m and omega_w(t) = M t / I exactly (RK4 is exact on these).
    plant = IdealPlant(ROBOT, IdealPlantParams(disturbance="none"), 1e-3, Pose())
    plant.apply(1.0, 2.0)
    plant.advance(0.5)
    F, M = (2.0 + 1.0) / ROBOT.r, ROBOT.b * (2.0 - 1.0) / ROBOT.r
    _, _, _, v_w, omega_w, _, _ = plant.state
    assert (v_w, omega_w) == pytest.approx((F / ROBOT.m * 0.5, M / ROBOT.I * 0.5), rel=1e-12)
    assert plant.time == pytest.approx(0.5) and plant.physics_steps == 500


def test_paper_disturbance_matches_fbar() -> None:
    # Mbar dz/dt + Fbar = Bbar tau with Fbar = (0.3 dv + omega + e^-t cos t, 0.2 domega + v
    # + e^-t sin t): check the residual of that equation at random states.
    rng = np.random.default_rng(1)
    p = IdealPlantParams(disturbance="paper")
    for _ in range(50):
        t = rng.uniform(0, 5)
        state = (0.0, 0.0, rng.uniform(-3, 3), rng.normal(0, 2), rng.normal(0, 2), 0.0, 0.0)
        tau_L, tau_R = rng.normal(0, 10, 2)
        d = ideal_dynamics(t, state, tau_L, tau_R, ROBOT, p)  # type: ignore[arg-type]
        v, omega, dv, domega = state[3], state[4], d[3], d[4]
        F, M = (tau_R + tau_L) / ROBOT.r, ROBOT.b * (tau_R - tau_L) / ROBOT.r
        fbar = (0.3 * dv + omega + math.exp(-t) * math.cos(t),
                0.2 * domega + v + math.exp(-t) * math.sin(t))  # fmt: skip
        assert ROBOT.m * dv + fbar[0] == pytest.approx(F, abs=1e-9)
        assert ROBOT.I * domega + fbar[1] == pytest.approx(M, abs=1e-9)


def test_kinematics_slip_and_skid_are_eq_6_and_10() -> None:
    # Body velocity = A(s) (v_L, v_R); lateral velocity in the body frame = u; encoders read
    # the unslipped wheel speeds; the truth reports exactly the prescribed profiles.
    plant = IdealPlant(ROBOT, SLIPPY, 1e-3, Pose(1.0, 2.0, 0.7))
    plant.apply(3.0, 4.0)
    for _ in range(1500):
        plant.advance(1e-3)
    m, tr = plant.measure(), plant.truth()
    s_L, s_R, u = slip_profile(m.t, SLIPPY)
    v_L, v_R = ROBOT.r * m.psi_L, ROBOT.r * m.psi_R
    v, omega = wheel_to_body(v_L, v_R, b=ROBOT.b, s_L=s_L, s_R=s_R)
    c, s = math.cos(m.theta), math.sin(m.theta)
    assert m.xdot * c + m.ydot * s == pytest.approx(v, abs=1e-12)
    assert -m.xdot * s + m.ydot * c == pytest.approx(u, abs=1e-12)
    assert m.yaw_rate == pytest.approx(omega, abs=1e-12)
    assert (tr.v, tr.omega, tr.skid_u, tr.slip_L, tr.slip_R) == pytest.approx(
        (v, omega, u, s_L, s_R), abs=1e-12
    )
    _, _, _, v_w, omega_w, _, _ = plant.state
    assert (v_L, v_R) == pytest.approx((v_w - ROBOT.b * omega_w, v_w + ROBOT.b * omega_w))
    assert tr.mu_L == SLIPPY.mu and tr.contact_L and tr.normal_L > 0


def test_measured_rates_are_the_derivatives_of_the_measured_pose() -> None:
    # Under a held torque the state is smooth: central differences over 2 ms of the sampled
    # pose and wheel angles match the measured rates to O(h^2 x''') ~ 1e-5 (x''' < 20 here).
    plant = IdealPlant(ROBOT, SLIPPY, 1e-4, Pose(0.0, 0.0, 0.3))
    plant.apply(2.0, 3.0)
    samples = []
    for _ in range(3):
        samples.append(plant.measure())
        plant.advance(1e-3)
    a, m, b = samples
    h = 2e-3
    assert (b.x - a.x) / h == pytest.approx(m.xdot, abs=1e-4)
    assert (b.y - a.y) / h == pytest.approx(m.ydot, abs=1e-4)
    assert (b.theta - a.theta) / h == pytest.approx(m.yaw_rate, abs=1e-4)
    assert (b.phi_L - a.phi_L) / h == pytest.approx(m.psi_L, abs=1e-4)
    assert (b.phi_R - a.phi_R) / h == pytest.approx(m.psi_R, abs=1e-4)


@pytest.mark.slow
def test_rk4_converges_at_fourth_order() -> None:
    # Halving the step must shrink the error by ~16 against a fine reference solution.
    def final(h: float) -> np.ndarray:
        plant = IdealPlant(ROBOT, SLIPPY, h, Pose(0.0, 0.0, 0.0))
        for k in range(100):
            plant.apply(5.0 * math.sin(0.3 * k), 5.0 * math.cos(0.2 * k))
            plant.advance(0.02)
        return np.array(plant.state)

    ref = final(0.02 / 64)
    e1 = np.max(np.abs(final(0.02 / 2) - ref))
    e2 = np.max(np.abs(final(0.02 / 4) - ref))
    assert 12.0 < e1 / e2 < 20.0, (e1, e2)


def test_apply_saturates_advance_checks_the_step_and_problem_reports_nan() -> None:
    plant = IdealPlant(RobotParams(torque_limit=4.0), IdealPlantParams(), 1e-3, Pose())
    plant.apply(10.0, -10.0)
    assert plant.applied == (4.0, -4.0)
    with pytest.raises(ValueError):
        plant.advance(1.5e-3)
    plant.advance(2e-3)
    assert plant.physics_steps == 2 and plant.problem() is None
    plant.apply(math.nan, 0.0)
    plant.advance(1e-3)
    assert plant.problem() is not None and "non-finite" in plant.problem()  # type: ignore[operator]


@pytest.mark.parametrize(
    ("kwargs", "key"),
    [
        ({"disturbance": "wind"}, "disturbance"),
        ({"slip_L": 0.8, "slip_amp_L": 0.3}, "slip_amp_L"),
        ({"slip_R": -0.9, "slip_amp_R": 0.2}, "slip_amp_R"),
        ({"skid_amp": math.inf}, "skid_amp"),
        ({"mu": -0.1}, "mu"),
    ],
)
def test_bad_parameters_name_the_key(kwargs: dict, key: str) -> None:
    with pytest.raises(ParamError) as info:
        IdealPlantParams(**kwargs)
    assert info.value.key == key
