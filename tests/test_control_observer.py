"""Disturbance observer (22): convergence at the rate its gain predicts, and cancellation."""

from __future__ import annotations

import math

import numpy as np
import pytest

from wmr_mj.control import registry
from wmr_mj.control.observer import DisturbanceObserver
from wmr_mj.plants.ideal import BatchIdealPlant, IdealPlantParams
from wmr_mj.reference import ReferenceParams, make_reference
from wmr_mj.types import BatchRef, Pose, RobotParams

M_HAT, L, DT = 5.0, 30.0, 1e-3
LAM = L * DT / M_HAT  # per-step observer gain, 0.006
TAU = M_HAT / L  # predicted time constant, s


def _run_channel(d_of_t, n: int, substeps: int = 20) -> tuple[np.ndarray, np.ndarray]:
    """Observer on the v channel of ``M_HAT dz/dt = F + d(t)`` with an arbitrary held torque.

    The plant is integrated with ``substeps`` midpoint sub-steps per period, so ``d`` varies
    inside the period as in a real plant.
    """
    obs = DisturbanceObserver(l1=L, l2=L, dt=DT)
    z = 0.3
    obs.reset(z, 0.0)
    h = DT / substeps
    d_hat, d_true = np.empty(n), np.empty(n)
    for k in range(n):
        t = k * DT
        d_hat[k] = obs.estimate(z, 0.0)[0]
        d_true[k] = d_of_t(t)
        F = 4.0 * math.sin(3.0 * t) + 2.0 * math.cos(17.0 * t)  # unrelated excitation, N
        obs.update(z, 0.0, F, 0.0, M_HAT, M_HAT)
        for j in range(substeps):
            z += h * (F + d_of_t(t + (j + 0.5) * h)) / M_HAT
    return d_hat, d_true


def test_constant_disturbance_converges_with_time_constant_m_hat_over_l() -> None:
    d = 2.5
    n = 3000
    d_hat, _ = _run_channel(lambda t: d, n)
    t = np.arange(n) * DT
    # Discrete: exactly d (1 - (1 - lam)^k); the torque cancels to rounding.
    np.testing.assert_allclose(d_hat, d * (1 - (1 - LAM) ** np.arange(n)), atol=1e-9)
    # Continuous prediction d (1 - exp(-t/tau)): the Euler pole 1 - lam differs from
    # exp(-lam) by lam^2/2 a step: e^{-lam k} - (1-lam)^k ~ k lam^2/2 e^{-lam k}, largest at
    # k lam = 1 with lam/(2e) = 0.0011 of the initial error; the next order adds < lam of it.
    bound = d * LAM / (2 * math.e) * (1 + LAM)
    np.testing.assert_allclose(d_hat, d * (1 - np.exp(-t / TAU)), atol=bound)
    k_tau = round(TAU / DT)
    assert (d - d_hat[k_tau]) / d == pytest.approx(math.exp(-1), abs=LAM)
    assert d_hat[-1] == pytest.approx(d, abs=1e-7)  # no bias after 18 time constants


def test_slow_disturbance_tracked_as_a_first_order_lag() -> None:
    # d = A sin(w t): the continuous lag's response from d_hat(0) = 0 is
    # A/(1+(w tau)^2) (sin wt - w tau cos wt + w tau e^{-t/tau}). Discrete vs continuous:
    # O(lam) of A from the pole and half a period of delay (w dt / 2 = 5e-4 A); 3e-3 A bounds both.
    A, w = 3.0, 1.0
    n = 6000
    d_hat, d_true = _run_channel(lambda t: A * math.sin(w * t), n)
    t = np.arange(n) * DT
    wt = w * TAU
    predicted = A / (1 + wt**2) * (np.sin(w * t) - wt * np.cos(w * t) + wt * np.exp(-t / TAU))
    np.testing.assert_allclose(d_hat, predicted, atol=3e-3 * A)
    # steady-state error amplitude A w tau / sqrt(1 + (w tau)^2): 16 % of A at these gains
    tail = slice(n // 2, n)
    amp = np.max(np.abs(d_true[tail] - d_hat[tail]))
    assert amp == pytest.approx(A * wt / math.sqrt(1 + wt**2), rel=0.02)


def test_estimate_is_independent_of_the_torque_signal() -> None:
    # Two very different torque histories, same disturbance: same estimate (the observer
    # subtracts exactly the torque it is given).
    d_a, _ = _run_channel(lambda t: 1.0, 500)
    obs = DisturbanceObserver(l1=L, l2=L, dt=DT)
    obs.reset(0.0, 0.0)
    z = 0.0
    for k in range(500):
        if k == 499:
            assert obs.estimate(z, 0.0)[0] == pytest.approx(d_a[499], abs=1e-9)
        F = 50.0 if k % 7 else -80.0
        obs.update(z, 0.0, F, 0.0, M_HAT, M_HAT)
        z += DT * (F + 1.0) / M_HAT


class _FlippedSign:
    """Wraps an observer so the torque law adds its estimate (the printed sign slip) for the
    members where ``sign`` is -1."""

    def __init__(self, inner: DisturbanceObserver, sign: np.ndarray) -> None:
        self.inner = inner
        self.sign = sign

    def reset(self, *args: float) -> None:
        self.inner.reset(*args)

    def estimate(self, v: np.ndarray, omega: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        d_v, d_o = self.inner.estimate(v, omega)
        return self.sign * d_v, self.sign * d_o

    def update(self, *args: np.ndarray) -> None:
        self.inner.update(*args)


def _closed_loop_errors() -> np.ndarray:
    """RMS position error over 4-8 s on the ideal plant with the paper's Fbar (a near-constant
    3 N force and 4 N m moment on this circle), with k2 = 0 so only the observer rejects it.

    One batched controller runs three members: the observer cancelling (the code's sign), no
    observer, and the observer added (the printed sign).
    """
    robot = RobotParams(torque_limit=100.0)
    spec = registry.get("paper")
    params = [
        spec.params_cls(k2=0.0, switching="sat"),
        spec.params_cls(k2=0.0, switching="sat", use_observer=False),
        spec.params_cls(k2=0.0, switching="sat"),
    ]
    ctrl = spec.factory(params, [robot] * 3, DT)
    ctrl.observer = _FlippedSign(ctrl.observer, np.array([1.0, 1.0, -1.0]))  # type: ignore[attr-defined]
    plants = BatchIdealPlant(
        [robot] * 3, [IdealPlantParams(disturbance="paper")] * 3, DT, [Pose(0.0, -0.1, 0.0)] * 3
    )
    ref = make_reference(ReferenceParams(kind="circle", v=1.0, omega=0.5, ramp_time=1.0))
    t = np.arange(8000) * DT
    cols = ref.table(t)
    errs = []
    for k in range(8000):
        meas = plants.measure()
        r = BatchRef(t[k], *(np.full(3, c[k]) for c in cols))
        if k == 0:
            ctrl.reset(meas, r)
        tau = ctrl.step(meas, r)
        if k * DT >= 4.0:
            errs.append(np.hypot(r.x_r - meas.x, r.y_r - meas.y))
        plants.apply(*tau)
        plants.advance(DT, np.ones(3, dtype=bool))
    return np.sqrt(np.mean(np.square(errs), axis=0))


@pytest.mark.slow
def test_closed_loop_cancels_the_disturbance_instead_of_doubling_it() -> None:
    cancel, none, flipped = _closed_loop_errors()
    # Without the observer the steady error is set by the disturbance over the loop gains;
    # the flipped sign doubles the disturbance (error about twice as large, the loop being
    # near-linear here); the correct sign removes it to well under a tenth.
    assert cancel < 0.1 * none, (cancel, none)
    assert flipped == pytest.approx(2.0 * none, rel=0.25), (flipped, none)
