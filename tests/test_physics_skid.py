"""Lateral skid of the MuJoCo plant in steady turns, below and above the friction limit.

A steady turn needs wheel speeds, not torques, so these tests close a bare proportional loop on
each wheel's encoder rate (``tau = K (psi_ref - psi)``) around :class:`MujocoPlant` and ramp
the references up smoothly: a turn at forward speed ``v`` and yaw rate ``omega`` demands the
lateral acceleration ``v omega``, which Coulomb friction can supply up to ``mu g`` (casters are
frictionless; the centre of mass is on the axle).

MuJoCo's rolling contact also drifts sideways in a turn at ``a_lat / B`` (``B`` the friction
rows' damping, ``2 / (0.95 friction_timeconst)``): the velocity-product term of the contact
point is integrated semi-implicitly. The first test measures that drift; a skid is lateral
velocity beyond it.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np
import pytest

from wmr_mj.plants.mujoco import MujocoParams, MujocoPlant
from wmr_mj.plants.terrain import Terrain
from wmr_mj.types import RobotParams

PAPER = RobotParams()
G = 9.81
DT = 0.002
GAIN = 1.0  # wheel speed loop, N m per rad/s
SPEED = 1.0  # forward speed of every turn, m/s
DRIFT = 0.95 * MujocoParams().friction_timeconst / 2  # 1 / B, s


def turn(mu: float, omega_of: Callable[[float], float], duration: float) -> dict[str, np.ndarray]:
    """Drive a turn at ``SPEED`` (reached over 1 s) and yaw rate ``omega_of(t)``.

    Returns:
        Per-period channels: ``t``, ``u`` (true lateral velocity), ``a_lat`` (true lateral
        acceleration of the axle centre from the measured world velocity, 0.1 s mean) and
        ``v_omega`` (the lateral acceleration a circle at the true ``v`` and ``omega`` needs).
    """
    plant = MujocoPlant(PAPER, Terrain(mu))
    rows = []
    for _ in range(round(duration / DT)):
        t = plant.time
        v, omega = SPEED * min(1.0, t), omega_of(t)
        meas = plant.measure()
        plant.apply(
            GAIN * ((v - PAPER.b * omega) / PAPER.r - meas.psi_L),
            GAIN * ((v + PAPER.b * omega) / PAPER.r - meas.psi_R),
        )
        plant.advance(DT)
        meas, truth = plant.measure(), plant.truth()
        rows.append(
            (plant.time, meas.xdot, meas.ydot, meas.theta, truth.skid_u, truth.v, truth.omega)
        )
    assert plant.problem() is None
    t, xdot, ydot, theta, u, v_true, omega_true = np.array(rows).T
    lateral = -np.gradient(xdot, t) * np.sin(theta) + np.gradient(ydot, t) * np.cos(theta)
    window = round(0.1 / DT)
    a_lat = np.convolve(lateral, np.ones(window) / window, mode="same")
    return {"t": t, "u": u, "a_lat": a_lat, "v_omega": v_true * omega_true}


def steady_turn(mu: float, demand: float) -> dict[str, np.ndarray]:
    """A turn demanding ``demand * mu g`` of lateral acceleration, its yaw rate ramped over 1 s."""
    omega = demand * mu * G / SPEED
    return turn(mu, lambda t: omega * min(1.0, t), 4.0)


@pytest.mark.parametrize("mu", [0.4, 0.1])
def test_a_turn_below_mu_g_does_not_skid(mu: float) -> None:
    ch = steady_turn(mu, 0.5)
    hold = ch["t"] > 2.5
    u, a_lat = ch["u"][hold], ch["v_omega"][hold]
    # Steady: the lateral velocity does not grow over the last 1.5 s. 5 mm/s: it moves by
    # 0.4-0.5 mm/s here (the speed loop is still settling).
    assert abs(u[-1] - u[0]) < 5e-3
    # It is MuJoCo's rolling drift and nothing more: u = -a_lat / B. 5 %: the law holds to
    # 0.2 % (wet: 46 mm/s at 1.9 m/s^2; ice: 12 mm/s at 0.49 m/s^2).
    np.testing.assert_allclose(-u, DRIFT * a_lat, rtol=0.05)


@pytest.mark.parametrize("mu", [0.4, 0.1])
def test_a_turn_above_mu_g_skids(mu: float) -> None:
    ch = steady_turn(mu, 1.5)
    end = ch["t"] > 3.5
    # The floor cannot push sideways harder than mu m g: the true lateral acceleration peaks
    # at 0.95 (wet) and 0.93 (ice) mu g and ends near 0.88 mu g while the wheels ask for
    # 1.5 mu g. 5 % above mu g for the finite-difference noise of the 0.1 s mean.
    assert ch["a_lat"][10:-10].max() < 1.05 * mu * G
    # So the robot slides outward: lateral velocity beyond the rolling drift. 0.05 m/s (a
    # 3 degree sideslip at 1 m/s) where the turns below mu g show under 0.1 mm/s: measured
    # 0.11 m/s (wet) and 0.22 m/s (ice), 0.22 and 0.32 m/s in all.
    excess = np.abs(ch["u"][end]) - DRIFT * np.abs(ch["v_omega"][end])
    assert excess.min() > 0.05


@pytest.mark.parametrize("mu", [0.4, pytest.param(0.1, marks=pytest.mark.slow)])
def test_skid_onset_is_at_mu_g(mu: float) -> None:
    # Ramp the demanded lateral acceleration slowly (0.1 mu g per second after the 1 s speed
    # ramp) and find the largest the floor sustains.
    rate = 0.1 * mu * G / SPEED
    ch = turn(mu, lambda t: max(0.0, t - 1.0) * rate, 14.0)
    peak = ch["a_lat"][10:-10].max()
    # 5 %: Coulomb's bound is exactly mu g; measured 0.984 (wet) and 0.986 (ice) mu g, the
    # shortfall being the longitudinal force the speed loop spends near the limit.
    assert peak == pytest.approx(mu * G, rel=0.05)
