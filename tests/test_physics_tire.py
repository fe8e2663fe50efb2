"""Physics of the MuJoCo plant with a tire model (``plant.mujoco.tire``), constant torques.

The plant gives the wheel contacts only a normal force and applies the Fiala or Magic Formula
force itself every physics step. These tests check, in simulation, what that force law
promises: a steady slip proportional (via the model's inverse) to the force a wheel carries,
spinning above the peak, the same traction limit as MuJoCo's own Coulomb contact, and a robot
at rest that stays at rest. Figures in comments were measured on this model (mujoco 4.0.1).
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from wmr_mj.plants import tire
from wmr_mj.plants.mujoco import MujocoParams, MujocoPlant
from wmr_mj.plants.terrain import Patch, Terrain
from wmr_mj.types import Pose, RobotParams

PAPER = RobotParams(torque_limit=10.0)  # the tests pick their torques; the limit must not cut
G = 9.81
DT = 0.002
CASTER_X = 0.45  # caster distance from the axle, m (assets/wmr.xml)
TIRES = ("fiala", "magic_formula")
TIERED = ("fiala", pytest.param("magic_formula", marks=pytest.mark.slow))
"""Both models; the fast tier checks Fiala here, the full run both."""
SPIN_INERTIA = 0.5 * (0.04 * PAPER.m) * PAPER.r**2  # a wheel, kg m^2


def params(tire_model: str) -> MujocoParams:
    # An ideal torque source: constant torque at any wheel speed.
    return MujocoParams(tire=tire_model, motor_no_load_speed=0.0)


def drive(
    tire_model: str, tau: float, duration: float, mu: float, ramp: float = 0.0
) -> tuple[MujocoPlant, dict[str, np.ndarray]]:
    """Equal torques on both wheels from rest, reaching ``tau`` linearly over ``ramp`` seconds
    (0: a step) and then constant; per-period truth channels."""
    plant = MujocoPlant(PAPER, Terrain(mu), params(tire_model), 1e-3)
    names = ("v", "slip_L", "slip_R", "normal_L", "normal_R", "Fx_L", "Fx_R", "Fy_L")
    rows = []
    for _ in range(round(duration / DT)):
        share = min(1.0, plant.time / ramp) if ramp > 0 else 1.0
        plant.apply(share * tau, share * tau)
        plant.advance(DT)
        tr = plant.truth()
        rows.append([plant.time, *(getattr(tr, n) for n in names)])
    assert plant.problem() is None
    table = np.array(rows)
    return plant, {n: table[:, i] for i, n in enumerate(("t", *names))}


def limit_torque(mu: float) -> float:
    """Torque per wheel at which the wheels break loose, N m, with the caster load transfer.

    The motors' reaction (equivalently the traction force at the floor, r below the centre of
    mass) moves ``2 F r / 0.45 m`` of the weight onto the rear caster, and the wheel needs
    ``tau = F r (1 + 2 J / (m r^2))`` to push with ``F`` while the robot accelerates. The limit
    is where ``F = mu (m g / 2 - F r / 0.45)``.
    """
    force = mu * PAPER.m * G / 2 / (1 + mu * PAPER.r / CASTER_X)
    return force * PAPER.r * (1 + 2 * SPIN_INERTIA / (PAPER.m * PAPER.r**2))


def inverse_slip(tire_model: str, force: float, fz: float, mu: float) -> float:
    """The slip ratio at which the model's pure longitudinal curve gives ``force``."""
    p = MujocoParams()
    c = p.tire_slip_stiffness
    if tire_model == "fiala":
        return tire.fiala_pure_inverse(force, mu * fz) / (c * fz)
    B = c / (p.mf_C_x * mu)
    return tire.mf_pure_inverse(force, B, p.mf_C_x, mu * fz, p.mf_E_x)


# ------------------------------------------------------------------ steady slip


@pytest.mark.parametrize("tire_model", TIERED)
@pytest.mark.parametrize("mu", [0.9, 0.4])
@pytest.mark.parametrize("fraction", [0.25, pytest.param(0.5, marks=pytest.mark.slow)])
def test_steady_slip_matches_the_models_inverse(
    tire_model: str, mu: float, fraction: float
) -> None:
    # The torque that makes each wheel carry `fraction` of its peak force mu N.
    force = fraction * mu * PAPER.m * G / 2 / (1 + fraction * mu * PAPER.r / CASTER_X)
    tau = force * PAPER.r * (1 + 2 * SPIN_INERTIA / (PAPER.m * PAPER.r**2))
    _, ch = drive(tire_model, tau, 1.5, mu)
    steady = ch["t"] > 0.5  # many relaxation lengths rolled (0.05 m at > 1 m/s)
    # The force the floor really gives, from Newton on the whole robot (frictionless casters):
    # m dv/dt = F_L + F_R. And the load the wheel carries, from the touch sensors.
    traction = PAPER.m * float(np.polyfit(ch["t"][steady], ch["v"][steady], 1)[0]) / 2
    fz = float(np.mean(ch["normal_L"][steady]))
    expected = inverse_slip(tire_model, traction, fz, mu)
    slip = float(np.mean(ch["slip_L"][steady]))
    print(f"{tire_model} mu={mu} {fraction:.2f} of peak: slip {slip:.5f}, inverse {expected:.5f}")
    # 10 % as the issue asks; measured within 0.2 %: the slip the plant computes from
    # MuJoCo's state is the kinematic slip (9) the trace reports, once relaxed.
    assert slip == pytest.approx(expected, rel=0.10)
    assert float(np.std(ch["slip_L"][steady])) < 0.02 * slip  # steady, no chatter
    np.testing.assert_allclose(ch["slip_R"][steady], ch["slip_L"][steady], rtol=1e-6)
    # The force the plant reports is the one that moved the robot (1 %: the wheels' share
    # of the mass in m dv/dt is exact; the rest is the fit).
    assert float(np.mean(ch["Fx_L"][steady])) == pytest.approx(traction, rel=0.01)


@pytest.mark.parametrize("tire_model", TIERED)
def test_slip_is_a_tires_not_coulombs(tire_model: str) -> None:
    # The point of the tire models: at half the peak force a wheel slips by percent, where
    # MuJoCo's native contact creeps by 0.06 % (tests/test_physics.py).
    tau = 0.5 * limit_torque(0.4)
    _, ch = drive(tire_model, tau, 1.0, 0.4)
    _, coulomb = drive("coulomb", tau, 1.0, 0.4)
    steady = ch["t"] > 0.5
    assert ch["slip_L"][steady].mean() > 0.01
    assert ch["slip_L"][steady].mean() > 20 * coulomb["slip_L"][steady].mean()


def test_coulomb_reports_mujocos_friction_force() -> None:
    # Under native contact Fx comes from mj_contactForce: the force that moves the robot.
    _, ch = drive("coulomb", 1.0, 1.0, 0.9)
    steady = ch["t"] > 0.3
    traction = PAPER.m * float(np.polyfit(ch["t"][steady], ch["v"][steady], 1)[0]) / 2
    # 1 %: rolling, so the contact force is steady (no bounce); the fit is the rest.
    assert float(np.mean(ch["Fx_L"][steady])) == pytest.approx(traction, rel=0.01)
    assert np.abs(ch["Fy_L"]).max() < 1e-3  # straight ahead: no side force


@pytest.mark.parametrize("tire_model", TIERED)
@pytest.mark.parametrize("fraction", [0.25, pytest.param(0.4, marks=pytest.mark.slow)])
def test_cornering_slip_angle_matches_the_models_inverse(tire_model: str, fraction: float) -> None:
    # A steady left turn at 2 m/s demanding `fraction` of mu g sideways, held by a speed loop
    # on each wheel (tau = K (psi_ref - psi)); references ramped over 1 s. 2 m/s keeps the
    # inner wheel rolling at 1-1.5 m/s (at 1 m/s and 0.25 mu g it would nearly stand).
    robot, mu, v = RobotParams(), 0.9, 2.0
    omega = fraction * mu * G / v
    p = MujocoParams(tire=tire_model)
    plant = MujocoPlant(robot, Terrain(mu), p, 1e-3)
    rows = []
    for _ in range(round(3.0 / DT)):
        ramp = min(1.0, plant.time)
        meas = plant.measure()
        plant.apply(
            (ramp * (v - robot.b * omega) / robot.r - meas.psi_L),
            (ramp * (v + robot.b * omega) / robot.r - meas.psi_R),
        )
        plant.advance(DT)
        tr = plant.truth()
        rows.append((plant.time, tr.Fy_L, tr.Fy_R, tr.slip_angle_L, tr.normal_L, tr.v * tr.omega))
    t, fy_L, fy_R, alpha_L, fz_L, a_lat = np.array(rows).T
    hold = t > 2.0
    # The floor supplies the centripetal force through the tires alone (0.1 % measured).
    side = float(np.mean(fy_L[hold] + fy_R[hold]))
    assert side == pytest.approx(robot.m * float(np.mean(a_lat[hold])), rel=0.01)
    # The hub's kinematic slip angle is the model's inverse at the force the wheel carries
    # (combined slip is negligible: the wheels push forward with 0.1 N). 10 % as for the
    # longitudinal slip; measured within 0.2 %. Outward slide: alpha < 0, F_y > 0.
    force, load = float(np.mean(fy_L[hold])), float(np.mean(fz_L[hold]))
    c = p.tire_cornering_stiffness
    if tire_model == "fiala":
        expected = -math.atan(tire.fiala_pure_inverse(force, mu * load) / (c * load))
    else:
        B = c / (p.mf_C_y * mu)
        expected = -tire.mf_pure_inverse(force, B, p.mf_C_y, mu * load, p.mf_E_y)
    assert float(np.mean(alpha_L[hold])) == pytest.approx(expected, rel=0.10)
    assert force > 0


# ------------------------------------------------------------------ traction limit


@pytest.mark.parametrize("tire_model", TIERED)
@pytest.mark.parametrize("mu", [0.4, pytest.param(0.15, marks=pytest.mark.slow)])
def test_wheels_spin_above_the_peak(tire_model: str, mu: float) -> None:
    _, ch = drive(tire_model, 1.5 * limit_torque(mu), 1.0, mu)
    late = ch["t"] > 0.5
    assert ch["slip_L"][late].min() > 0.5 and ch["slip_R"][late].min() > 0.5
    # The force a spinning tire keeps: Fiala mu N exactly; the Magic Formula less, past its
    # peak (its value at the slip reached). 3 %: N is the period mean of a steady load.
    force = float(np.mean(ch["Fx_L"][late]))
    load = float(np.mean(ch["normal_L"][late]))
    if tire_model == "fiala":
        assert force == pytest.approx(mu * load, rel=0.03)
    else:
        assert 0.5 * mu * load < force < 0.8 * mu * load


@pytest.mark.parametrize("tire_model", TIERED)
@pytest.mark.parametrize("mu", [0.4, pytest.param(0.15, marks=pytest.mark.slow)])
def test_traction_limit_agrees_with_coulomb(tire_model: str, mu: float) -> None:
    # The same torques for the tire model and for MuJoCo's Coulomb contact: 10 % below the
    # predicted limit (load transfer included) both roll, 10 % above both spin. The torque is
    # ramped up over 0.3 s: a step pitches the chassis back onto its caster so hard that the
    # wheels briefly unload (0 N at 80 ms, with either contact) and spin up; Coulomb
    # stiction then grabs them back, while a Magic Formula tire past its peak grips less
    # than the torque needs and keeps spinning at 90 % of the limit, as a real tire would.
    limit = limit_torque(mu)
    for model in (tire_model, "coulomb"):
        _, below = drive(model, 0.9 * limit, 1.5, mu, ramp=0.3)
        _, above = drive(model, 1.1 * limit, 1.5, mu, ramp=0.3)
        late = below["t"] > 1.0
        # Rolling: the slip stays below the tire's peak slip (Fiala 3 mu / c = 0.08 on mu 0.4;
        # 0.04 measured at 90 % of the peak) and steady.
        assert below["slip_L"][late].max() < 3 * mu / MujocoParams().tire_slip_stiffness, model
        assert np.ptp(below["slip_L"][late]) < 0.01, model
        assert above["slip_L"][late].min() > 0.3, model


# ------------------------------------------------------------------ rest and loads


@pytest.mark.slow
@pytest.mark.parametrize("tire_model", TIERED)
def test_robot_at_rest_stays_at_rest(tire_model: str) -> None:
    initial = Pose(1.5, -2.0, 2.5)
    plant = MujocoPlant(PAPER, Terrain(0.9), MujocoParams(tire=tire_model), 1e-3, initial)
    plant.apply(0.0, 0.0)
    for _ in range(round(10.0 / DT)):
        plant.advance(DT)
    meas = plant.measure()
    # 1 mm in 10 s as the issue asks; measured 0 (nothing pushes a relaxed contact).
    assert math.hypot(meas.x - initial.x, meas.y - initial.y) < 1e-3
    assert abs(meas.theta - initial.theta) < 1e-4
    assert abs(meas.psi_L) < 1e-6 and abs(meas.psi_R) < 1e-6  # no jitter


@pytest.mark.parametrize("tire_model", TIERED)
def test_a_small_push_settles_without_ringing(tire_model: str) -> None:
    # Low-speed regularisation: a torque pulse below the limit, then nothing. The contact
    # spring (the relaxation model at a standstill) is damped, so the wheel comes to rest.
    plant = MujocoPlant(PAPER, Terrain(0.9), MujocoParams(tire=tire_model), 1e-3)
    plant.apply(0.5, 0.5)
    for _ in range(25):
        plant.advance(DT)
    plant.apply(0.0, 0.0)
    pitch_rate = plant.dof_adr["root"] + 4  # the chassis' angular velocity about its y axis
    spin = []
    for _ in range(500):
        plant.advance(DT)
        # The wheel's spin over the floor: its joint rate plus the chassis' pitch rate (the
        # chassis pitches freely between its casters: its centre of mass is on the axle).
        rate = plant.measure().psi_L + float(plant.data.qvel[pitch_rate])
        spin.append(rate - plant.truth().v / PAPER.r)
    late = np.abs(spin[-100:])
    # The wheel rolls on with the robot (no force, no slip): its spin minus v / r is the
    # slip velocity over r. 1e-4 rad/s: 2e-5 m/s of slip velocity, nothing left ringing.
    assert late.max() < 1e-4


@pytest.mark.parametrize("tire_model", TIERED)
def test_one_steps_normal_load_is_usable(tire_model: str) -> None:
    # With condim 1 a contact has no friction rows, so a spinning wheel does not bounce as a
    # native sliding contact does: each step's load is within 1 % of the period's mean.
    plant = MujocoPlant(PAPER, Terrain(0.1), params(tire_model), 1e-3)
    plant.apply(1.0, 1.0)  # twice the ice's limit
    loads = []
    for _ in range(250):
        plant.advance(1e-3)
        loads.append(plant.truth().normal_L)
    assert plant.truth().slip_L > 0.5
    # After the start (the chassis settles onto its caster in 0.15 s): from one step to the
    # next the load changes by under 1 % of its mean.
    loads = np.array(loads[150:])
    assert np.abs(np.diff(loads)).max() < 0.01 * loads.mean()  # 0.005 N measured


def test_native_sliding_contact_bounces() -> None:
    # The negative control: the same spin with MuJoCo's own friction reads 0 N in one step
    # and several times the weight in another (87 N measured), hence the plant's period mean.
    plant = MujocoPlant(PAPER, Terrain(0.1), params("coulomb"), 1e-3)
    plant.apply(1.0, 1.0)
    loads = []
    for _ in range(250):
        plant.advance(1e-3)
        loads.append(plant.truth().normal_L)
    loads = np.array(loads[150:])
    assert loads.min() < 0.5 * loads.mean() < loads.max() / 2


def test_split_friction_with_a_tire_model() -> None:
    # The friction field reaches the tire model: left wheel on ice, right on dry ground.
    terrain = Terrain(1.0, (Patch("strip", 0.1, label="ice", y=(0.2, 10.0)),))
    plant = MujocoPlant(RobotParams(), terrain, MujocoParams(tire="fiala"), 1e-3)
    plant.apply(1.0, 1.0)
    for _ in range(500):
        plant.advance(DT)
    tr = plant.truth()
    assert (tr.mu_L, tr.mu_R) == (0.1, 1.0)
    assert tr.slip_L > 0.5 and tr.slip_R < 0.05
    assert tr.omega > 0.1  # yaws toward the ice, as with Coulomb contact
    # The spinning ice wheel uses all its friction (part of it sideways: the robot yaws).
    assert math.hypot(tr.Fx_L, tr.Fy_L) == pytest.approx(0.1 * tr.normal_L, rel=0.03)


@pytest.mark.parametrize("tire_model", TIERED)
def test_a_sideways_slide_stops_as_coulomb_and_springs_back_elastically(tire_model: str) -> None:
    # Shoved sideways at 1 m/s from rest: the wheels slide, the robot stops, then the patch's
    # elastic deflection unloads. The plant holds the deformation at the peak's while the
    # patch slides, so what springs back is that deflection, sigma_y tan(alpha_peak), not the
    # whole slide (a relaxation model without that limit would return the robot to its start).
    p = MujocoParams(tire=tire_model)
    mu = 0.9
    plant = MujocoPlant(RobotParams(), Terrain(mu), p, 1e-3)
    plant.data.qvel[plant.dof_adr["root"] + 1] = 1.0
    ys = []
    for _ in range(1000):
        plant.advance(DT)
        ys.append(plant.measure().y)
    ys = np.array(ys)
    coulomb = 1.0**2 / (2 * mu * G)  # sliding distance against mu m g, m
    if tire_model == "fiala":
        # Fiala slides at exactly mu N: 1 %, the time to deflect the patch first.
        assert ys.max() == pytest.approx(coulomb, rel=0.01)
        peak = 3 * mu / p.tire_cornering_stiffness  # tan(alpha) at full sliding
    else:
        # The Magic Formula slides at less than its peak: farther (measured 6 %).
        assert coulomb < ys.max() < 1.2 * coulomb
        peak = math.tan(
            tire.mf_peak_argument(p.mf_C_y, p.mf_E_y) * p.mf_C_y * mu / p.tire_cornering_stiffness
        )
    back = ys.max() - ys[-1]
    # 10 %: the deflection at the peak is reached while the slide ends (8.1 mm measured).
    assert back == pytest.approx(p.tire_relaxation_y * peak, rel=0.1)


# ------------------------------------------------------------------ bundled scenarios


def test_tire_scenarios_and_their_suite() -> None:
    # Each tire scenario is its Coulomb original with only the plant's tire (and the drive's
    # wheel inertia) changed, and the tires suite gates paper_tc on every one of them.
    import wmr_mj
    from wmr_mj.experiments.suites import load_suite

    suite = load_suite("tires")
    for name in suite.scenarios:
        scenario = wmr_mj.load_scenario(name)
        base = wmr_mj.load_scenario(name.rsplit("_", 1)[0])
        expected = {"fiala": "fiala", "mf": "magic_formula"}[name.rsplit("_", 1)[1]]
        assert scenario.plant.mujoco.tire == expected
        assert scenario.plant.mujoco.wheel_armature > 0
        assert base.plant.mujoco.tire == "coulomb"
        for part in ("terrain", "reference", "initial", "robot", "duration", "eval_window"):
            assert getattr(scenario, part) == getattr(base, part), (name, part)
        assert any(e.scenario == name and e.controller == "paper_tc" for e in suite.expectations)
    assert all(e.why for e in suite.expectations)


@pytest.mark.slow
def test_encoder_feedback_chatters_on_a_bare_wheels_spin_mode() -> None:
    # A finding, kept as a test. On a tire the wheel sits on a compliant contact (the spring
    # c_kappa F_z / sigma_x against the bare wheel's 0.004 kg m^2: a 56 Hz mode). The
    # uncompensated controller feeds back encoder rates through the paper's observer (L = 30)
    # and boundary layer (k2 / 0.05 = 100): at high frequency those see the light wheel, not
    # the 5 kg robot, and the loop chatters at the torque limit. A drive train's reflected
    # inertia (0.02 kg m^2) ends it. Native contact ties the wheel to the robot: no chatter.
    import wmr_mj

    def run(tire_model: str, armature: float) -> dict[str, float | bool]:
        s = wmr_mj.load_scenario(
            "dry_circle",
            {
                "duration": 4.0,
                "eval_window": [2.0, 4.0],
                "plant.mujoco.tire": tire_model,
                "plant.mujoco.wheel_armature": armature,
            },
        )
        return wmr_mj.simulate(s, "uncompensated").metrics

    assert run("fiala", 0.0)["saturation_fraction"] > 0.5  # 1.0 measured
    for tire_model, armature in (("fiala", 0.02), ("coulomb", 0.0)):
        metrics = run(tire_model, armature)
        assert metrics["saturation_fraction"] < 0.05, tire_model
        assert metrics["rms_position_error_m"] < 0.05, tire_model


@pytest.mark.parametrize("tire_model", TIERED)
@pytest.mark.parametrize(("mu", "speed"), [(0.04, 0.3), (0.9, 3.0)])
def test_a_sliding_patch_is_held_at_the_peak(tire_model: str, mu: float, speed: float) -> None:
    # Shoved sideways past the peak: after a step the patch's stored deformation (the one the
    # next step relaxes from) must sit exactly at the law's peak, utilisation 1 (rounding).
    plant = MujocoPlant(RobotParams(), Terrain(mu), MujocoParams(tire=tire_model), 1e-3)
    plant.data.qvel[plant.dof_adr["root"] + 1] = speed
    for _ in range(10):  # 10 ms: past the peak's deformation (8 mm at mu 0.9), still sliding
        plant.advance(1e-3)
    contact = plant.batch.contact
    assert contact is not None
    law = contact.law
    ux, uy = plant.patch_deformation
    kappa = np.array(ux) / law.sig_x
    alpha = np.arctan(np.array(uy) / law.sig_y)
    rho = law.utilisation(kappa, alpha, np.full((1, 2), mu))
    np.testing.assert_allclose(rho, 1.0, rtol=1e-12)
