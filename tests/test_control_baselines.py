"""Kanayama's law on wheel-speed PI loops: the law, anti-windup, tracking on the ideal model."""

from __future__ import annotations

import math

import numpy as np
import pytest

from wmr_mj.control import registry
from wmr_mj.errors import ParamError
from wmr_mj.plants.ideal import IdealPlant, IdealPlantParams
from wmr_mj.reference import ReferenceParams, make_reference
from wmr_mj.types import Measurement, Pose, RefSample, RobotParams

DT = 2e-3
SPEC = registry.get("kanayama_pi")


def _meas(x: float, y: float, theta: float, psi_L: float = 0.0, psi_R: float = 0.0):
    return Measurement(0.0, x, y, theta, 0.0, 0.0, 0.0, 0.0, 0.0, psi_L, psi_R)


def test_velocity_command_is_kanayamas_law() -> None:
    p = SPEC.params_cls(kx=2.0, ky=4.0, ktheta=3.0)
    ctrl = SPEC.factory([p], [RobotParams()], DT)
    ref = RefSample(0.0, 1.0, 0.5, 0.3, 1.2, 0.4, 0.0, 0.0)
    ctrl.reset(_meas(0.0, 0.0, 0.1), ref)
    ctrl.step(_meas(0.0, 0.0, 0.1), ref)
    c, s = math.cos(0.1), math.sin(0.1)
    e_x, e_y, e_th = c * 1.0 + s * 0.5, -s * 1.0 + c * 0.5, 0.2
    assert ctrl.internals["v_c"] == pytest.approx(1.2 * math.cos(e_th) + 2.0 * e_x)
    assert ctrl.internals["omega_c"] == pytest.approx(
        0.4 + 1.2 * (4.0 * e_y + 3.0 * math.sin(e_th))
    )


def test_integrator_does_not_wind_up_while_saturated() -> None:
    # A wheel blocked far below its target for 5 s at a 1 N m limit: the integral term stays
    # within its clamp and is frozen while saturated, so as soon as the wheel reaches its
    # target speed the torque returns inside the limit instead of staying pinned there.
    robot = RobotParams(torque_limit=1.0)
    ctrl = SPEC.factory([SPEC.params_cls()], [robot], DT)
    ref = RefSample(0.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0)  # on the reference: v_c = v_r
    ctrl.reset(_meas(0.0, 0.0, 0.0), ref)
    for _ in range(round(5.0 / DT)):
        tau = ctrl.step(_meas(0.0, 0.0, 0.0), ref)  # wheels stalled
        assert tau == (1.0, 1.0)
    target = 1.0 / robot.r
    tau = ctrl.step(_meas(0.0, 0.0, 0.0, target, target), ref)
    assert max(map(abs, tau)) < 1.0


@pytest.mark.slow
def test_tracks_a_feasible_circle_on_the_ideal_model() -> None:
    # No slip, no disturbance, 1 m/s circle with a smooth start: the cascade tracks to
    # millimetres (the PI loops' integral action removes the steady wheel-speed error).
    robot = RobotParams(torque_limit=4.0)
    ctrl = SPEC.factory([SPEC.params_cls()], [robot], DT)
    plant = IdealPlant(robot, IdealPlantParams(disturbance="none"), 1e-3, Pose(-0.2, -0.1, 0.1))
    ref = make_reference(ReferenceParams(v=1.0, omega=0.5, ramp_time=2.0))
    errs = []
    for k in range(round(15.0 / DT)):
        meas = plant.measure()
        r = ref.at(meas.t)
        if k == 0:
            ctrl.reset(meas, r)
        plant.apply(*ctrl.step(meas, r))
        plant.advance(DT)
        errs.append(math.hypot(r.x_r - meas.x, r.y_r - meas.y))
    assert errs[0] > 0.2
    assert np.max(errs[round(10.0 / DT) :]) < 5e-3


def test_bad_gain_is_refused() -> None:
    with pytest.raises(ParamError) as info:
        SPEC.params_cls(kp=-1.0)
    assert info.value.key == "kp"
