"""Metrics: hand-computed values on a made-up trace, and a batch equal to its members alone."""

from __future__ import annotations

import math

import numpy as np
import pytest

from wmr_mj.metrics import METRIC_NAMES, compute, compute_batch

CHANNELS = ("x", "y", "x_r", "y_r", "e_theta", "tau_L", "tau_R", "slip_L", "slip_R")


def _batch(B: int, n: int) -> dict[str, np.ndarray]:
    rng = np.random.default_rng(5)
    trace = {c: rng.normal(0, 1, (B, n)) for c in CHANNELS}
    trace["t"] = np.tile(np.arange(n) * 0.002, (B, 1))
    trace["tau_L"] = np.clip(3 * trace["tau_L"], -3.0, 3.0)  # some samples at the limit
    trace["slip_L_hat"] = trace["slip_L"] + rng.normal(0, 0.01, (B, n))
    trace["slip_R_hat"] = trace["slip_R"] + rng.normal(0, 0.01, (B, n))
    trace["slip_L_hat"][1] = math.nan  # a controller without estimates
    trace["slip_R_hat"][2, :7] = math.nan  # estimates missing at the start
    trace["x"][3] = trace["x_r"][3]  # a member that tracks exactly: settles at once
    trace["y"][3] = trace["y_r"][3]
    return trace


def test_batch_metrics_equal_each_member_alone() -> None:
    B, n = 5, 1001
    trace = _batch(B, n)
    kw = {"eval_window": (0.3, 1.8), "control_dt": 0.002, "torque_limit": 3.0}
    kw["settling_threshold"] = 0.05
    got = compute_batch(
        trace, **kw, diverged=[False, True, False, False, False],
        wall_time_s=[1.0] * B, physics_steps=[2002] * B,
    )  # fmt: skip
    for i in range(B):
        alone = compute(
            {c: a[i] for c, a in trace.items()}, **kw, diverged=i == 1, wall_time_s=1.0,
            physics_steps=2002,
        )  # fmt: skip
        assert set(alone) == set(METRIC_NAMES)
        for key in METRIC_NAMES:
            assert np.array_equal(alone[key], got[i][key], equal_nan=True), (i, key)
    assert got[3]["settling_time_s"] == 0.0
    assert not math.isnan(got[2]["slip_estimate_rms_error"])  # the finite samples count


# ------------------------------------------------------------- a made-up trace, by hand
#
# Six samples 0.5 s apart (t = 0 .. 2.5 s), evaluation window [0.5, 2.0] s: samples 1-4.
# The reference runs along x; the robot is off it by (dx, dy) = ref - position:
#   sample     0       1      2      3      4      5
#   (dx, dy)  (6, 8)  (3, 0)  (0, 0)  (0, 4)  (0, 0)  (0.3, 0)
#   error      10      3      0      4      0      0.3      m
# In the window: RMS = sqrt((9 + 0 + 16 + 0) / 4) = 2.5 m, max = 4 m (not sample 0's 10).
# Settling (band 0.5 m, over the whole run): the last sample outside is 3, so 2.0 s.
# Final error: the last sample's, 0.3 m.
# e_theta = (1, 0.3, -0.4, 0, 0, 2) rad: RMS in the window sqrt((0.09 + 0.16) / 4) = 0.25.
# Torques (limit 2 N m), window samples: tau_L = (2, 1, 0, -2), tau_R = (0, 1, -2, 1):
#   effort = (4 + 1 + 0 + 4 + 0 + 1 + 4 + 1) N^2 m^2 * 0.5 s = 7.5 N^2 m^2 s;
#   saturated (either wheel at the limit): samples 1, 3, 4 -> 3 / 4 = 0.75.
#   Samples 0 and 5 (9 N m, outside the window) count in neither.
# Slip estimate errors in the window: left (0.2, 0, 0, 0), right (0, 0, 0, 0): the RMS over
#   both wheels' 8 samples is sqrt(0.04 / 8).
# sim_time_s = last t + control_dt = 3.0 s.

DT = 0.5
HAND = {
    "eval_window": (0.5, 2.0),
    "control_dt": DT,
    "torque_limit": 2.0,
    "settling_threshold": 0.5,
}


def _hand_trace() -> dict[str, np.ndarray]:
    t = np.arange(6) * DT
    x_r = 1.0 * t
    dx = np.array([6.0, 3.0, 0.0, 0.0, 0.0, 0.3])
    dy = np.array([8.0, 0.0, 0.0, 4.0, 0.0, 0.0])
    slip = np.full(6, 0.1)
    return {
        "t": t,
        "x_r": x_r,
        "y_r": np.zeros(6),
        "x": x_r - dx,
        "y": -dy,
        "e_theta": np.array([1.0, 0.3, -0.4, 0.0, 0.0, 2.0]),
        "tau_L": np.array([9.0, 2.0, 1.0, 0.0, -2.0, 9.0]),
        "tau_R": np.array([9.0, 0.0, 1.0, -2.0, 1.0, 9.0]),
        "slip_L": slip,
        "slip_R": slip,
        "slip_L_hat": slip + np.array([5.0, 0.2, 0.0, 0.0, 0.0, 5.0]),
        "slip_R_hat": slip.copy(),
    }


def _hand(trace: dict[str, np.ndarray], diverged: bool = False) -> dict[str, float | bool]:
    return compute(trace, **HAND, diverged=diverged, wall_time_s=0.25, physics_steps=3000)


def test_metrics_of_a_made_up_trace_are_the_hand_computed_values() -> None:
    got = _hand(_hand_trace())
    assert got["rms_position_error_m"] == pytest.approx(2.5, rel=1e-12)
    assert got["max_position_error_m"] == pytest.approx(4.0, rel=1e-12)
    assert got["final_position_error_m"] == pytest.approx(0.3, rel=1e-12)
    assert got["settling_time_s"] == 2.0
    assert got["rms_heading_error_rad"] == pytest.approx(0.25, rel=1e-12)
    assert got["effort_Nm2s"] == pytest.approx(7.5, rel=1e-12)
    assert got["saturation_fraction"] == 0.75
    assert got["slip_estimate_rms_error"] == pytest.approx(math.sqrt(0.04 / 8), rel=1e-12)
    assert got["sim_time_s"] == 3.0
    assert got["diverged"] is False
    assert (got["wall_time_s"], got["physics_steps"]) == (0.25, 3000)


def test_a_torque_just_under_the_limit_is_not_saturated() -> None:
    trace = _hand_trace()
    trace["tau_L"][1] = 2.0 * (1 - 1e-6)  # sample 1 was saturated by tau_L alone
    assert _hand(trace)["saturation_fraction"] == 0.5
    trace["tau_R"][1] = -2.0  # either wheel, either sign
    assert _hand(trace)["saturation_fraction"] == 0.75


def test_settling_is_nan_when_the_error_never_stays_in_the_band_or_the_run_diverged() -> None:
    trace = _hand_trace()
    assert math.isnan(_hand(trace, diverged=True)["settling_time_s"])
    trace["x"][5] = trace["x_r"][5] - 0.6  # the last sample outside the 0.5 m band
    assert math.isnan(_hand(trace)["settling_time_s"])
    inside = _hand_trace()
    inside["x"], inside["y"] = inside["x_r"] - 0.1, inside["y_r"].copy()  # always in the band
    assert _hand(inside)["settling_time_s"] == 0.0  # settled from the first sample


def test_slip_error_is_over_the_finite_estimates_and_nan_without_any() -> None:
    trace = _hand_trace()
    trace["slip_R_hat"][2] = math.nan  # 7 finite samples in the window, the same 0.2 among them
    assert _hand(trace)["slip_estimate_rms_error"] == pytest.approx(math.sqrt(0.04 / 7))
    trace["slip_L_hat"][:] = math.nan
    trace["slip_R_hat"][:] = math.nan  # a controller without estimates
    assert math.isnan(_hand(trace)["slip_estimate_rms_error"])


def test_an_empty_window_gives_nan_figures() -> None:
    got = compute(
        _hand_trace(), **{**HAND, "eval_window": (10.0, 20.0)},
        diverged=False, wall_time_s=0.0, physics_steps=0,
    )  # fmt: skip
    for key in ("rms_position_error_m", "max_position_error_m", "rms_heading_error_rad"):
        assert math.isnan(got[key]), key
    assert math.isnan(got["saturation_fraction"])
    assert got["effort_Nm2s"] == 0.0  # no torque applied inside the window
    assert got["final_position_error_m"] == pytest.approx(0.3)  # the last sample's, always
