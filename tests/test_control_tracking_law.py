"""Kinematic law (15): analytic derivative and the Lyapunov identity (29)-(30)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from wmr_mj.control.tracking_law import (
    kinematic_law,
    kinematic_law_rates,
    lyapunov_rate,
    lyapunov_v2,
)
from wmr_mj.kinematics import error_rates, tracking_error
from wmr_mj.reference import ReferenceParams, make_reference

KX, KY = 5.0, 5.0


def test_law_rates_match_finite_differences_along_a_trajectory() -> None:
    # The robot drives a figure-eight, the reference a blended profile (non-zero dv_r and
    # domega_r); both are exact unicycle paths, so (14) holds and z_c(t) is smooth away from
    # the profile's knots. Central differences, h = 1e-5 s: truncation ~ h^2 |z_c'''| < 1e-8,
    # rounding ~ 1e-16 |z_c| / h ~ 1e-10; 1e-6 still flags any missing O(1) term.
    robot = make_reference(
        ReferenceParams(kind="figure_eight", x0=0.3, y0=-0.2, theta0=0.2, eight_size=1.5,
                        eight_period=9.0, ramp_time=1.0)
    )  # fmt: skip
    target = make_reference(
        ReferenceParams(kind="profile", ramp_time=1.5,
                        segments=((0.0, 1.0, 0.4), (2.0, 1.5, -0.6), (4.0, 0.7, 0.9)))
    )  # fmt: skip
    knots = [0.0, 1.0, 1.5, 2.0, 3.5, 4.0, 5.5]
    h = 1e-5

    def z_c(t: float) -> np.ndarray:
        q, r = robot.at(t), target.at(t)
        e = tracking_error(q.x_r, q.y_r, q.theta_r, r.x_r, r.y_r, r.theta_r)
        return np.array(kinematic_law(*e, r.v_r, r.omega_r, kx=KX, ky=KY))

    checked = 0
    for t in np.linspace(0.05, 7.0, 300):
        if min(abs(t - k) for k in knots) < 1e-3:
            continue
        q, r = robot.at(t), target.at(t)
        e = tracking_error(q.x_r, q.y_r, q.theta_r, r.x_r, r.y_r, r.theta_r)
        analytic = kinematic_law_rates(
            *e, q.v_r, q.omega_r, r.v_r, r.omega_r, r.dv_r, r.domega_r, kx=KX, ky=KY
        )
        fd = (z_c(t + h) - z_c(t - h)) / (2 * h)
        np.testing.assert_allclose(analytic, fd, atol=1e-6, err_msg=f"t = {t:.3f} s")
        checked += 1
    assert checked > 250


def _v2_rate_from_dynamics(e: tuple, v_r, omega_r):
    # dV2/dt = grad V2 . de/dt with de/dt from (14) at z = z_c (perfect velocity tracking)
    e_x, e_y, e_theta = e
    v_c, omega_c = kinematic_law(e_x, e_y, e_theta, v_r, omega_r, kx=KX, ky=KY)
    de_x, de_y, de_theta = error_rates(e_x, e_y, e_theta, v_c, omega_c, v_r, omega_r)
    return e_x * de_x + e_y * de_y + np.sin(0.5 * e_theta) * de_theta


def test_lyapunov_identity_on_random_states() -> None:
    # The identity is exact algebra (sin e = 2 sin(e/2) cos(e/2)): only rounding of O(10)
    # terms remains, hence 1e-11.
    # Evaluated on a batch of 2000 states at once: the laws as the batched loop runs them.
    rng = np.random.default_rng(7)
    n = 2000
    e = (rng.normal(0, 2, n), rng.normal(0, 2, n), rng.uniform(-math.pi, math.pi, n))
    v_r, omega_r = rng.uniform(-4, 4, n), rng.uniform(-3, 3, n)
    got = _v2_rate_from_dynamics(e, v_r, omega_r)
    want = lyapunov_rate(e[0], e[2], kx=KX, ky=KY)
    bad = np.flatnonzero(np.abs(got - want) > 1e-11)
    assert bad.size == 0, f"first failing state: {[a[bad[0]] for a in e]}"


def test_lyapunov_identity_along_a_closed_loop_trajectory() -> None:
    # Integrate (14) with z = z_c by RK4 (dt = 1 ms) and difference V2 numerically: V2 falls
    # and its rate is the corrected (30). The central difference errs by dt^2 |V2'''| / 6
    # (RK4's own error, ~dt^4, is far smaller); the bound below is that term, with V2'''
    # taken from the samples' third differences, times 2 for that estimate's own error.
    v_r, omega_r, dt = 1.0, 0.5, 1e-3

    def f(e: np.ndarray) -> np.ndarray:
        v_c, omega_c = kinematic_law(*e, v_r, omega_r, kx=KX, ky=KY)
        return np.array(error_rates(*e, v_c, omega_c, v_r, omega_r))

    e = np.array([0.8, -1.2, 2.5])
    traj = [e]
    for _ in range(3000):
        k1 = f(e)
        k2 = f(e + 0.5 * dt * k1)
        k3 = f(e + 0.5 * dt * k2)
        k4 = f(e + dt * k3)
        e = e + dt / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
        traj.append(e)
    v2 = np.array([lyapunov_v2(*x) for x in traj])
    assert np.all(np.diff(v2) <= 1e-12), "V2 must not increase"
    fd = (v2[2:] - v2[:-2]) / (2 * dt)
    predicted = np.array([lyapunov_rate(x[0], x[2], kx=KX, ky=KY) for x in traj[1:-1]])
    third = np.abs(np.diff(v2, 3)) / dt**3
    local = np.maximum(np.r_[third, third[-1]], np.r_[third[0], third])
    bound = 2 * dt**2 / 6 * local + 1e-9
    assert np.all(np.abs(fd - predicted) <= bound)
    # the printed (30) is off by far more than that bound
    printed = np.array(
        [-KX * x[0] ** 2 - KY * x[1] ** 2 - math.sin(x[2] / 2) ** 2 for x in traj[1:-1]]
    )
    assert np.max(np.abs(fd - printed)) > 100 * np.max(bound)
    assert v2[-1] < 1e-3 * v2[0]


def test_printed_eq_30_is_not_the_derivative() -> None:
    # Printed: -kx e_x^2 - ky e_y^2 - sin^2(e_theta/2). At e = (0, 1, 0) the true rate is 0
    # (e_y alone does not decrease V2 instantly) while the printed one says -ky.
    e = (0.0, 1.0, 0.0)
    true_rate = _v2_rate_from_dynamics(e, 1.0, 0.5)
    printed = -KX * e[0] ** 2 - KY * e[1] ** 2 - math.sin(e[2] / 2) ** 2
    assert true_rate == pytest.approx(0.0, abs=1e-12)
    assert printed == pytest.approx(-KY)
    # and on random states it is wrong almost everywhere
    rng = np.random.default_rng(8)
    wrong = 0
    for _ in range(500):
        e = (rng.normal(0, 1), rng.normal(0, 1), rng.uniform(-3, 3))
        printed = -KX * e[0] ** 2 - KY * e[1] ** 2 - math.sin(e[2] / 2) ** 2
        wrong += abs(printed - _v2_rate_from_dynamics(e, 1.0, 0.5)) > 1e-3
    assert wrong > 490
