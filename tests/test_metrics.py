"""Metrics over a (B, n) batch equal each member's metrics alone, bit for bit."""

from __future__ import annotations

import math

import numpy as np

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
