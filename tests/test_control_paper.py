"""The composed paper controller, its variants and the registry; baseline smoke on the same loop."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

import wmr_mj
from wmr_mj.control import registry
from wmr_mj.errors import ParamError
from wmr_mj.plants.ideal import IdealPlant, IdealPlantParams
from wmr_mj.reference import ReferenceParams, make_reference
from wmr_mj.types import INTERNAL_CHANNELS, Pose, RobotParams

DT = 1e-3

PaperParams = registry.get("paper").params_cls
PaperController = registry.get("paper").factory


def _loop(ctrl, plant: IdealPlant, ref, seconds: float) -> dict[str, np.ndarray]:
    rows = []
    for k in range(round(seconds / DT)):
        meas = plant.measure()
        r = ref.at(meas.t)
        if k == 0:
            ctrl.reset(meas, r)
        tau_L, tau_R = ctrl.step(meas, r)
        rows.append((meas.t, math.hypot(r.x_r - meas.x, r.y_r - meas.y), tau_L, tau_R,
                     ctrl.internals.get("d_hat_v", math.nan),
                     ctrl.internals.get("d_hat_omega", math.nan)))  # fmt: skip
        plant.apply(tau_L, tau_R)
        plant.advance(DT)
    a = np.array(rows)
    return {"t": a[:, 0], "e": a[:, 1], "tau_L": a[:, 2], "tau_R": a[:, 3], "d_v": a[:, 4],
            "d_omega": a[:, 5]}  # fmt: skip


def test_registry_has_the_papers_variants_with_their_own_defaults() -> None:
    specs = registry.controllers()
    for name in ("paper", "uncompensated", "no_dob", "kanayama_pi", "open_loop"):
        assert name in specs
    assert len({specs[n].params_cls for n in ("paper", "uncompensated", "no_dob")}) == 3
    base = dataclasses.asdict(PaperParams())
    differ = {
        "uncompensated": {"compensate_slip": False},
        "no_dob": {"use_observer": False},
    }
    for name, changed in differ.items():
        got = dataclasses.asdict(specs[name].params_cls())
        assert {k: v for k, v in got.items() if base[k] != v} == changed
    # the CLI contract: gains by these names
    for key in ("kx", "ky", "k1", "k2", "gamma", "l1", "l2"):
        assert key in base


@pytest.mark.parametrize(
    "name",
    [
        "paper",
        *(
            pytest.param(n, marks=pytest.mark.slow)
            for n in ("uncompensated", "no_dob", "kanayama_pi", "open_loop")
        ),
    ],
)
def test_every_controller_runs_on_the_ideal_plant(name: str) -> None:
    robot = RobotParams(torque_limit=4.0)
    spec = registry.get(name)
    ctrl = spec.factory([spec.params_cls()], [robot], DT)
    plant = IdealPlant(robot, IdealPlantParams(slip_L=0.05, skid_amp=0.02, skid_freq=1.0), DT,
                       Pose(-0.2, -0.1, 0.1))  # fmt: skip
    ref = make_reference(ReferenceParams(v=1.0, omega=0.5, ramp_time=2.0))
    out = _loop(ctrl, plant, ref, 2.0)
    assert np.all(np.isfinite(out["tau_L"])) and np.all(np.isfinite(out["tau_R"]))
    assert np.max(np.abs(out["tau_L"])) <= 4.0 and np.max(np.abs(out["tau_R"])) <= 4.0
    assert set(ctrl.internals) <= set(INTERNAL_CHANNELS)
    assert plant.problem() is None


@pytest.mark.parametrize(
    ("kwargs", "key"),
    [
        ({"k1": -1.0}, "k1"),
        ({"kx": 0.0}, "kx"),
        ({"gamma": math.nan}, "gamma"),
        ({"switching": "bang"}, "switching"),
        ({"slip_estimator": "magic"}, "slip_estimator"),
        ({"adaptation_error": "e_x"}, "adaptation_error"),
        ({"slip_bound": 1.0}, "slip_bound"),
        ({"m_bounds_rel": (2.0, 1.0)}, "m_bounds_rel"),
        ({"I_bounds_rel": (0.5,)}, "I_bounds_rel"),
        ({"m_hat0_rel": 3.0}, "m_hat0_rel"),
        ({"use_observer": 1}, "use_observer"),
        ({"boundary_layer": 0.0}, "boundary_layer"),
    ],
)
def test_bad_parameters_name_the_key(kwargs: dict, key: str) -> None:
    with pytest.raises(ParamError) as info:
        PaperParams(**kwargs)
    assert info.value.key == key


def test_observer_gain_too_large_for_the_control_period_is_refused() -> None:
    # l dt / m_hat must stay < 1 for every m_hat the projection can reach (~0.29 m_min)
    with pytest.raises(ParamError) as info:
        PaperController([PaperParams(l1=2000.0)], [RobotParams()], 1e-3)
    assert info.value.key == "l1"


def test_observer_is_fed_the_applied_torque_under_saturation() -> None:
    # No disturbance, no slip, m_hat = m and I_hat = I exactly: the true d is zero. With a
    # 1 N m limit the law saturates most of the time; fed the applied torque, d_hat stays
    # zero to rounding (the plant is then exactly the observer's model; RK4 is exact for the
    # piecewise-constant acceleration). Fed the unclipped torque it would read the clipped
    # part as a disturbance of tens of newtons.
    robot = RobotParams(torque_limit=1.0)
    params = PaperParams(use_adaptation=False)
    ctrl = PaperController([params], [robot], DT)
    plant = IdealPlant(robot, IdealPlantParams(disturbance="none"), DT, Pose(0.0, -0.5, 0.0))
    ref = make_reference(ReferenceParams(v=1.0, omega=0.5))
    out = _loop(ctrl, plant, ref, 3.0)
    saturated = np.mean(np.maximum(np.abs(out["tau_L"]), np.abs(out["tau_R"])) >= 1.0)
    assert saturated > 0.3
    assert np.max(np.abs(out["d_v"])) < 1e-9 and np.max(np.abs(out["d_omega"])) < 1e-9


def _steady_error(controller: str, overrides: dict) -> float:
    run = wmr_mj.simulate(wmr_mj.load_scenario("paper_ideal", overrides), controller)
    return float(run.metrics["rms_position_error_m"])


@pytest.mark.slow
def test_slip_compensation_removes_the_steady_error_of_constant_slip() -> None:
    # Constant slip 4 % / 2 %, no skid, paper disturbance: uncompensated, the wheels track
    # z_c but the body moves at about (1 - s) of it, and the proportional kinematic law
    # needs a standing error to make up the loss (about v_r s / kx = 3 cm along track);
    # compensated, the robust estimate is exact on the ideal model and the error vanishes.
    no_variation = {"plant.ideal.slip_amp_L": 0.0, "plant.ideal.slip_amp_R": 0.0,
                    "plant.ideal.skid_amp": 0.0}  # fmt: skip
    compensated = _steady_error("paper", no_variation)
    uncompensated = _steady_error("uncompensated", no_variation)
    assert uncompensated > 0.01, uncompensated
    assert compensated < 0.05 * uncompensated, (compensated, uncompensated)
