"""paper_tc's safeguards, one at a time, and against the runaway case in closed loop."""

from __future__ import annotations

import math

import numpy as np
import pytest

import wmr_mj
from wmr_mj.control.traction import PaperTCParams, TractionGuard, paper_family
from wmr_mj.types import Measurement, RefSample, RobotParams

DT = 0.002


def controller(params, robot=None):
    """A ``paper_tc`` controller for one member (the loop hands it floats)."""
    return paper_family([params], [robot or RobotParams()], DT)


def guard(**kw):
    kw.setdefault("spin_confirm", 0.0)  # one period: the debounce has its own test
    return TractionGuard(PaperTCParams(**kw), limit=4.0, dt=DT, min_speed=0.05)


def settle_torque(g, wheel, tau, periods=500):
    """Apply ``tau`` long enough (1 s) that the guard's 50 ms torque average equals it."""
    for _ in range(periods):
        g.limit(wheel, tau)


def test_rolling_wheel_is_trusted_and_uncapped():
    g = guard(hold_time=0.0)
    for _ in range(100):
        assert g.observe(0, 1.0, 0.98)  # 2 % slip
        assert g.limit(0, 3.9) == 3.9
    assert g.cap[0] == 4.0


def test_spin_onset_caps_torque_at_backoff_of_last_torque_and_distrusts():
    g = guard(backoff=0.8, hold_time=0.3)
    g.observe(0, 1.0, 1.0)
    settle_torque(g, 0, 2.5)  # torque carried just before the spin
    assert not g.observe(0, 1.0, 0.5)  # 50 % slip > 0.3: spinning
    assert g.cap[0] == pytest.approx(0.8 * 2.5)
    assert g.limit(0, 3.5) == pytest.approx(2.0)
    assert g.limit(0, -3.5) == pytest.approx(-2.0)
    # the other wheel is untouched
    assert g.cap[1] == 4.0 and not g.spinning[1]


def test_trust_returns_only_after_hold_time_and_cap_recovers_at_its_rate():
    g = guard(backoff=0.5, hold_time=0.1, cap_recovery=2.0)
    settle_torque(g, 0, 2.0)
    g.observe(0, 1.0, 0.2)  # spin: cap 1.0
    assert g.cap[0] == pytest.approx(1.0)
    trusted = [g.observe(0, 1.0, 1.0) for _ in range(100)]  # 0.2 s of rolling
    first = trusted.index(True)
    # trusted from the 51st rolling period: more than hold_time (0.1 s = 50 periods) after
    assert first == 50
    # 100 periods of recovery at 2 N m/s add 0.4 N m to the cap
    assert g.cap[0] == pytest.approx(1.0 + 2.0 * 100 * DT)


def test_cap_never_below_cap_min_and_never_above_limit():
    g = guard(backoff=0.1, cap_min=0.3, cap_recovery=100.0)
    settle_torque(g, 0, 0.5)
    g.observe(0, 1.0, 0.0)
    assert g.cap[0] == pytest.approx(0.3)
    for _ in range(1000):
        g.observe(0, 1.0, 1.0)
    assert g.cap[0] == 4.0


def test_spin_must_persist_for_spin_confirm_before_it_counts():
    g = guard(spin_confirm=0.01)  # 5 periods
    settle_torque(g, 0, 2.0)
    for _ in range(4):
        g.observe(0, 1.0, 0.5)  # 4 periods beyond the threshold: noise, not a spin
    g.observe(0, 1.0, 1.0)
    assert not g.spinning[0] and g.cap[0] == 4.0
    for _ in range(5):
        g.observe(0, 1.0, 0.5)
    assert g.spinning[0] and g.cap[0] == pytest.approx(0.8 * 2.0)


def test_spin_while_skidding_sets_no_cap_but_keeps_the_cap_in_force():
    # A wheel that spins while the body skids sideways is sliding because the cornering
    # force takes the friction budget: the torque it carried (0.3 N m here) measures nothing
    # about the longitudinal limit, so the cap is not lowered from it; a cap found before
    # the skid stays in force and recovers as usual; out of a skid the same spin caps.
    g = guard(backoff=0.8, hold_time=0.0, cap_recovery=5.0)
    settle_torque(g, 0, 0.3)
    assert not g.observe(0, 1.0, 0.5, True)  # spinning while skidding: not trusted ...
    assert g.spinning[0] and g.cap[0] == 4.0  # ... and not capped
    assert g.limit(0, 3.5) == 3.5
    for _ in range(10):
        g.observe(0, 1.0, 0.5, True)  # still spinning, still skidding
    assert g.cap[0] == 4.0
    g.observe(0, 1.0, 1.0, False)  # grips again
    settle_torque(g, 0, 2.5)
    assert not g.observe(0, 1.0, 0.5, False)  # a spin on its own: a traction measurement
    assert g.cap[0] == pytest.approx(0.8 * 2.5)
    g.observe(0, 1.0, 1.0, True)  # grips, the body skids: the cap recovers, never jumps
    assert g.cap[0] == pytest.approx(0.8 * 2.5 + 5.0 * DT)
    settle_torque(g, 0, 0.3)
    g.observe(0, 1.0, 0.5, True)  # a spin while skidding: held where it was, not lowered
    assert g.cap[0] == pytest.approx(0.8 * 2.5 + 5.0 * DT)


def test_spin_onset_cap_never_below_the_traction_the_body_showed():
    # At a spin's onset the 50 ms torque average lags a rising torque (wet_start: 0.81 N m
    # against the 1.5 N m the wet ground takes), so 0.8 of it throws away traction the
    # ground had just shown it gives. The cap is not set below the torque that traction
    # needed; it is never raised by it either.
    g = guard(backoff=0.8)
    settle_torque(g, 0, 1.0)
    g.show_traction(1.5, 0.2)
    g.observe(0, 1.0, 0.5)
    assert g.cap[0] == pytest.approx(1.5)
    off = guard(backoff=0.8, traction_floor=False)
    settle_torque(off, 0, 1.0)
    off.show_traction(1.5, 0.2)
    off.observe(0, 1.0, 0.5)
    assert off.cap[0] == pytest.approx(0.8)
    low = guard(backoff=0.8, cap_recovery=1e-9)
    low.cap[0] = 0.5  # a cap already in force below the traction shown stays
    settle_torque(low, 0, 1.0)
    low.show_traction(1.5, 0.2)
    low.observe(0, 1.0, 0.5)
    assert low.cap[0] == pytest.approx(0.5)


def test_traction_shown_comes_from_the_pose_rates_along_the_heading():
    # Accelerating straight at 2 m/s^2: each wheel's traction needs r m a / 2 = 1.0 N m
    # (nominal robot); turning steadily at the same speed, none of the acceleration is along
    # the heading, so no traction is shown for the drive (the friction is the turn's).
    robot = RobotParams()
    c = controller(PaperTCParams(), robot)
    ref = RefSample(0.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0)
    c.reset(_meas(5.0, 5.0, 1.0), ref)
    for k in range(500):  # 1 s: the 50 ms derivative has settled
        v = 1.0 + 2.0 * k * DT
        c.feedback.feedback_slip(0.0, 0.0, _meas(v / robot.r, v / robot.r, v))
    shown = c.feedback.guard.shown_tau
    assert shown[0] == pytest.approx(1.0, rel=1e-3) and shown[1] == pytest.approx(1.0, rel=1e-3)
    c.reset(_meas(5.0, 5.0, 1.0), ref)
    turning = Measurement(0.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.5, 0.0, 0.0, 5.0, 5.0)
    for _ in range(500):
        c.feedback.feedback_slip(0.0, 0.0, turning)
    assert c.feedback.guard.shown_tau == [0.0, 0.0]


def test_traction_control_reads_only_what_the_sensors_measure():
    # The policy judges grip from encoders, pose and rates: never from the ground's
    # friction, a normal load or the true slip. The Measurement type has no such field, and
    # the controller reads no attribute beyond it.
    fields = {
        "t",
        "x",
        "y",
        "theta",
        "xdot",
        "ydot",
        "yaw_rate",
        "phi_L",
        "phi_R",
        "psi_L",
        "psi_R",
    }
    assert set(Measurement._fields) == fields

    class Recording:
        def __init__(self, meas):
            self._meas, self.read = meas, set()

        def __getattr__(self, name):
            self.read.add(name)
            return getattr(self._meas, name)

    c = controller(PaperTCParams(spin_confirm=0.0))
    ref = RefSample(0.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0)
    c.reset(_meas(5.0, 5.0, 0.95), ref)
    for psi in (5.0, 10.0, 5.0, 5.0):  # rolling, spinning, gripping
        m = Recording(_meas(psi, psi, 0.5))
        c.step(m, ref)
        assert m.read <= fields, m.read - fields


@pytest.mark.slow
def test_on_thinner_ice_the_safeguards_cost_nothing_the_compensation_does():
    # icy_patch with its ice at mu 0.02 (x0.5) is where paper_tc stays worse than
    # uncompensated (+3.1 mm [2.9, 3.4] over 16 members). With the same trust gate and cap
    # but A(0) fed back (compensate_slip = false) it tracks exactly as uncompensated: no cap
    # binds there. What costs is the compensation of the first 0.1 s of the skid, before the
    # skid angle reaches skid_threshold (docs/paper-tc.md).
    ov = {"terrain.patches[0].mu": 0.02}
    s = wmr_mj.load_scenario("icy_patch", ov)
    unc = wmr_mj.simulate(s, "uncompensated").metrics["rms_position_error_m"]
    off = wmr_mj.load_scenario("icy_patch", {**ov, "controller.paper_tc.compensate_slip": False})
    assert wmr_mj.simulate(off, "paper_tc").metrics["rms_position_error_m"] == unc


def test_skid_reaches_the_guard_from_the_controller():
    # In closed loop the controller hands the guard its skid test: wheels spinning while
    # the body skids (u/v = 0.21) are distrusted but not capped.
    c = controller(PaperTCParams(spin_confirm=0.0))
    ref = RefSample(0.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0)
    c.reset(_meas(5.0, 5.0, 0.95), ref)
    settle_torque(c.feedback.guard, 0, 1.0)
    skid_spin = Measurement(0.0, 0.0, 0.0, 0.0, 0.95, 0.2, 0.0, 0.0, 0.0, 10.0, 10.0)
    c.feedback.feedback_slip(0.5, 0.5, skid_spin)
    assert c.feedback.guard.spinning[0] and c.feedback.guard.cap[0] == RobotParams().torque_limit
    spin = Measurement(0.0, 0.0, 0.0, 0.0, 0.95, 0.0, 0.0, 0.0, 0.0, 10.0, 10.0)
    c.reset(_meas(5.0, 5.0, 0.95), ref)
    settle_torque(c.feedback.guard, 0, 1.0)
    c.feedback.feedback_slip(0.5, 0.5, spin)
    assert c.feedback.guard.cap[0] == pytest.approx(0.8 * 1.0)


def test_lateral_skid_distrusts_both_wheels():
    c = controller(PaperTCParams(hold_time=0.0, blend_rate=1e9))
    ref = RefSample(0.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0)
    c.reset(_meas(5.0, 5.0, 0.95), ref)
    rolling = Measurement(0.0, 0.0, 0.0, 0.0, 0.95, 0.04, 0.0, 0.0, 0.0, 5.0, 5.0)
    skidding = Measurement(0.0, 0.0, 0.0, 0.0, 0.95, 0.2, 0.0, 0.0, 0.0, 5.0, 5.0)
    assert c.feedback.feedback_slip(0.05, 0.05, rolling) == (0.05, 0.05)  # u/v = 0.042 < 0.05
    assert c.feedback.feedback_slip(0.05, 0.05, skidding) == (0.0, 0.0)  # u/v = 0.21


def test_locked_wheel_on_moving_hub_counts_as_spinning():
    g = guard()
    assert not g.observe(0, 0.0, 0.5)
    assert g.spinning[0]
    g2 = guard(hold_time=0.0)
    assert g2.observe(0, 0.0, 0.0)  # at rest: fine


def _meas(psi_L, psi_R, v_fwd):
    return Measurement(0.0, 0.0, 0.0, 0.0, v_fwd, 0.0, 0.0, 0.0, 0.0, psi_L, psi_R)


def test_slip_estimate_is_bounded_and_rate_limited():
    robot = RobotParams()
    c = controller(PaperTCParams(), robot)
    ref = RefSample(0.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0)
    c.reset(_meas(5.0, 5.0, 1.0), ref)
    # wheels at 2 m/s surface speed, hub at 0.8 m/s: true slip 0.6
    history = []
    for _ in range(200):
        c.step(_meas(10.0, 10.0, 0.8), ref)
        history.append(c.internals["slip_L_hat"])
    h = np.array(history)
    assert h.max() <= 0.5 + 1e-12  # bound
    assert np.max(np.abs(np.diff(h))) <= 25.0 * DT + 1e-12  # rate limit 25 /s
    assert h[0] < 0.5  # the rate limit really acted: the first sample did not jump


def test_spinning_wheel_falls_back_to_encoder_feedback():
    robot = RobotParams()
    c = controller(PaperTCParams(), robot)
    ref = RefSample(0.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0)
    c.reset(_meas(5.0, 5.0, 1.0), ref)
    for _ in range(10):  # 20 ms > spin_confirm
        c.step(_meas(10.0, 10.0, 1.0), ref)  # spinning: slip 0.5
    assert c.feedback.feedback_slip(0.2, 0.2, _meas(10.0, 10.0, 1.0)) == (0.0, 0.0)
    assert c.feedback.feedback_slip(0.1, 0.1, _meas(10.0, 10.0, 1.0)) == (0.0, 0.0)


def test_compensation_kept_under_moderate_slip():
    robot = RobotParams()
    c = controller(PaperTCParams(hold_time=0.0, blend_rate=2.0), robot)
    ref = RefSample(0.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0)
    c.reset(_meas(5.0, 5.0, 0.95), ref)
    used = [c.feedback.feedback_slip(0.05, 0.05, _meas(5.0, 5.0, 0.95))[0] for _ in range(30)]
    # 5 % slip is trusted; the used slip slews there at 2 /s (0.004 a period), then stays
    np.testing.assert_allclose(used[:12], 0.004 * np.arange(1, 13))
    assert used[-1] == 0.05


def test_guard_on_a_batch_matches_each_member_alone():
    # Two members with different thresholds, hold times and back-offs in one guard: each
    # follows the same states, bit for bit, as a guard of its own.
    kws = [
        {"spin_confirm": 0.0, "hold_time": 0.01, "backoff": 0.5},
        {"spin_confirm": 0.004, "hold_time": 0.0, "backoff": 0.9, "spin_threshold": 0.3},
    ]
    alone = [TractionGuard(PaperTCParams(**kw), 4.0, DT, 0.05) for kw in kws]
    both = TractionGuard([PaperTCParams(**kw) for kw in kws], np.array([4.0, 4.0]), DT, 0.05)
    rng = np.random.default_rng(3)
    for _ in range(300):
        v_wheel = rng.uniform(-1.0, 2.0, 2)
        v_ground = v_wheel * rng.uniform(0.4, 1.1, 2)
        tau = rng.uniform(-4.0, 4.0, 2)
        skid = rng.uniform(size=2) < 0.3
        for wheel in (0, 1):
            got = both.observe(wheel, v_wheel, v_ground, skid)
            lim = both.limit(wheel, tau)
            for i, g in enumerate(alone):
                alone_got = g.observe(wheel, float(v_wheel[i]), float(v_ground[i]), bool(skid[i]))
                assert got[i] == alone_got
                assert lim[i] == g.limit(wheel, float(tau[i]))
                assert both.cap[wheel][i] == g.cap[wheel]


def test_compensate_slip_false_is_honoured_and_keeps_the_cap():
    c = controller(PaperTCParams(compensate_slip=False, hold_time=0.0, blend_rate=1e9))
    ref = RefSample(0.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0)
    c.reset(_meas(5.0, 5.0, 0.95), ref)
    assert c.feedback.feedback_slip(0.05, 0.05, _meas(5.0, 5.0, 0.95)) == (0.0, 0.0)
    on = controller(PaperTCParams(hold_time=0.0, blend_rate=1e9))
    on.reset(_meas(5.0, 5.0, 0.95), ref)
    assert on.feedback.feedback_slip(0.05, 0.05, _meas(5.0, 5.0, 0.95)) == (0.05, 0.05)
    assert c.limiter is c.feedback  # the traction cap still limits the torques


@pytest.mark.slow
@pytest.mark.parametrize("mu", [0.2, 0.3])
def test_runaway_case_paper_tc_never_diverges_where_uncompensated_does_not(mu):
    s = wmr_mj.load_scenario("wet_start", {"terrain.mu": mu})
    unc = wmr_mj.simulate(s, "uncompensated")
    tc = wmr_mj.simulate(s, "paper_tc")
    assert not unc.metrics["diverged"], unc.diverged_reason
    assert not tc.metrics["diverged"], tc.diverged_reason
    # no worse than uncompensated by more than 20 % + 1 cm on the runaway case
    assert tc.metrics["rms_position_error_m"] <= 1.2 * unc.metrics["rms_position_error_m"] + 0.01
    # and the wheel spin is brought back: no sustained spin at the end of the run
    assert math.isfinite(tc.trace["slip_L"][-1]) and abs(tc.trace["slip_L"][-1]) < 0.3
