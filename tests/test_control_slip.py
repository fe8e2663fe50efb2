"""Slip estimators: the printed (11) against the robust heading-projected form."""

from __future__ import annotations

import math

import numpy as np
import pytest

from wmr_mj.control.slip import SlipEstimator, slip_printed, slip_robust
from wmr_mj.kinematics import body_to_wheel
from wmr_mj.types import BatchMeasurement, Measurement

B, R = 0.45, 0.2


def _rates(v_L: float, v_R: float, s_L: float, s_R: float, u: float, theta: float):
    """Pose rates of the axle centre for wheel speeds, true slip and skid (model (6)/(10))."""
    g_L, g_R = (1 - s_L) * v_L, (1 - s_R) * v_R
    v, omega = 0.5 * (g_L + g_R), (g_R - g_L) / (2 * B)
    c, s = np.cos(theta), np.sin(theta)
    return v * c - u * s, v * s + u * c, omega


def _meas(theta: float, xdot: float, ydot: float, yaw: float, v_L: float, v_R: float):
    return Measurement(0.0, 0.0, 0.0, theta, xdot, ydot, yaw, 0.0, 0.0, v_L / R, v_R / R)


def test_both_forms_recover_the_true_slip_without_skid() -> None:
    # Exact algebra on rates from the model: only rounding, hence 1e-9 (cos(theta) >= 0.2).
    rng = np.random.default_rng(3)
    for _ in range(500):
        v, omega = rng.uniform(0.5, 3.0), rng.uniform(-1.0, 1.0)
        s_L, s_R = rng.uniform(-0.3, 0.3, 2)
        theta = rng.uniform(-math.pi, math.pi)
        if abs(math.cos(theta)) < 0.2:
            continue
        v_L, v_R = body_to_wheel(v, omega, b=B, s_L=s_L, s_R=s_R)
        xdot, ydot, yaw = _rates(v_L, v_R, s_L, s_R, 0.0, theta)
        assert slip_robust(xdot, ydot, theta, yaw, v_L, v_R, b=B) == pytest.approx(
            (s_L, s_R), abs=1e-9
        )
        assert slip_printed(xdot, theta, yaw, v_L, v_R, b=B) == pytest.approx((s_L, s_R), abs=1e-9)


def test_printed_form_fails_with_lateral_skid_near_cos_theta_zero() -> None:
    # A 5 cm/s skid (1 % of a 4 m/s reference) enters (11) as -u tan(theta) / v_L: at 1 degree
    # from theta = pi/2 that is an error of order 1 while the robust form stays exact.
    # Both headings as one batch of two members, as the batched loop evaluates the formulas.
    s_L, s_R, u = 0.05, 0.03, 0.05
    v_L, v_R = body_to_wheel(4.0, 3.0, b=B, s_L=s_L, s_R=s_R)
    theta = np.array([0.5 * math.pi - math.radians(1.0), -0.5 * math.pi + math.radians(0.5)])
    v_L, v_R = np.full(2, v_L), np.full(2, v_R)
    xdot, ydot, yaw = _rates(v_L, v_R, s_L, s_R, u, theta)
    robust = np.array(slip_robust(xdot, ydot, theta, yaw, v_L, v_R, b=B))
    printed = np.array(slip_printed(xdot, theta, yaw, v_L, v_R, b=B))
    np.testing.assert_allclose(robust, [[s_L, s_L], [s_R, s_R]], atol=1e-9)
    predicted_err = u * np.tan(theta) / np.array([v_L, v_R])
    np.testing.assert_allclose(printed - [[s_L], [s_R]], predicted_err, rtol=1e-6)
    assert np.all(np.minimum(abs(printed[0] - s_L), abs(printed[1] - s_R)) > 0.3)


def test_printed_form_amplifies_velocity_noise_by_one_over_cos_theta() -> None:
    # 1 mm/s of error on xdot: the robust form's slip error is at most that over v_wheel
    # (~4e-4); the printed form divides it by cos(theta) as well.
    v_L, v_R = body_to_wheel(2.0, 1.0, b=B)
    delta = 1e-3
    for theta in (0.0, 1.2, 1.55, math.pi / 2 - 1e-4):
        xdot, ydot, yaw = _rates(v_L, v_R, 0.0, 0.0, 0.0, theta)
        robust = slip_robust(xdot + delta, ydot, theta, yaw, v_L, v_R, b=B)
        printed = slip_printed(xdot + delta, theta, yaw, v_L, v_R, b=B)
        assert max(map(abs, robust)) <= delta / min(v_L, v_R) * (1 + 1e-6)
        expected = delta / (math.cos(theta) * np.array([v_L, v_R]))
        np.testing.assert_allclose(-np.array(printed), expected, rtol=1e-5)
    assert abs(printed[0]) > 5.0  # at 1e-4 rad from pi/2 the printed estimate is meaningless


def _estimator(method: str | list[str] = "robust", **kw: float) -> SlipEstimator:
    args = {"r": R, "b": B, "dt": 1e-3, "min_speed": 0.05, "bound": 0.5, "filter_tau": 0.0,
            "rate_limit": 0.0} | kw  # fmt: skip
    return SlipEstimator(method, **args)  # type: ignore[arg-type]


@pytest.mark.slow
def test_estimator_on_a_circle_with_skid_printed_spikes_robust_follows() -> None:
    # A full lap of the paper's circle (v = 4, omega = 3) with s = (0.05, 0.03) and a 5 cm/s
    # skid: the guarded, bounded printed estimator still hits its bound near cos(theta) = 0,
    # the robust one equals the truth to rounding over the whole lap.
    s_L, s_R, u = 0.05, 0.03, 0.05
    v_L, v_R = body_to_wheel(4.0, 3.0, b=B, s_L=s_L, s_R=s_R)
    # one estimator running both forms, member 0 robust and member 1 printed
    both = _estimator(["robust", "printed"])  # type: ignore[arg-type]
    err_robust, err_printed = [], []
    two = np.ones(2)
    for theta in np.linspace(0, 2 * math.pi, 20001):
        xdot, ydot, yaw = _rates(v_L, v_R, s_L, s_R, u, theta)
        m = BatchMeasurement(
            0.0, 0 * two, 0 * two, theta * two, xdot * two, ydot * two, yaw * two, 0 * two,
            0 * two, v_L / R * two, v_R / R * two,
        )  # fmt: skip
        est = np.abs(np.array(both.update(m)) - [[s_L], [s_R]]).max(axis=0)
        err_robust.append(est[0])
        err_printed.append(est[1])
    assert max(err_robust) < 1e-9
    assert max(err_printed) > 0.4  # reached the +-0.5 bound
    assert np.mean(np.array(err_printed) > 0.01) > 0.05  # and is off for a good part of a lap


def test_estimator_guard_bound_filter_and_rate_limit() -> None:
    est = _estimator(min_speed=0.1)
    est.reset(0.02, -0.01)
    # wheels barely turning: the estimate holds
    assert est.update(_meas(0.0, 0.01, 0.0, 0.0, 0.05, 0.05)) == (0.02, -0.01)
    # a wheel spinning in place (v' = 0, v_wheel = 1): raw slip 1, clipped to the bound
    assert est.update(_meas(0.0, 0.0, 0.0, 0.0, 1.0, 1.0)) == (0.5, 0.5)
    # NaN rates: the estimate holds rather than propagating NaN
    assert est.update(_meas(0.0, math.nan, 0.0, 0.0, 1.0, 1.0)) == (0.5, 0.5)

    # first-order filter: after one time constant of a constant input, 1 - 1/e of the way
    tau, dt = 0.05, 1e-3
    filt = _estimator(filter_tau=tau, dt=dt)
    m = _meas(0.0, 0.9, 0.0, 0.0, 1.0, 1.0)  # true slip 0.1 on both wheels
    for _ in range(round(tau / dt)):
        s = filt.update(m)
    assert s[0] == pytest.approx(0.1 * (1 - math.exp(-1)), rel=1e-9)  # exact discretisation

    # rate limit: 2 /s at 1 kHz moves at most 0.002 a step
    lim = _estimator(rate_limit=2.0)
    assert lim.update(m)[0] == pytest.approx(0.002)
