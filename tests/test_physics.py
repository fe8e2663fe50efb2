"""Physics of the MuJoCo plant with the paper's robot, driven by constant wheel torques.

Every test drives :class:`MujocoPlant` directly (``apply`` + ``advance`` at 500 Hz control,
1 kHz physics) and checks a physical law, each tolerance with its reason. Figures quoted in
comments were measured on this model (mujoco 4.0.1).
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from wmr_mj.control.open_loop import OpenLoop, OpenLoopParams
from wmr_mj.plants.mujoco import MujocoParams, MujocoPlant
from wmr_mj.plants.terrain import Patch, Terrain
from wmr_mj.types import Pose, RefSample, RobotParams

PAPER = RobotParams()
G = 9.81
DT = 0.002  # control period, s
CASTER_X = 0.45  # caster distance from the axle in assets/wmr.xml, m
WHEEL_LOAD = PAPER.m * G / 2  # static normal load per wheel, N
WHEEL_SPIN_INERTIA = 0.5 * (0.04 * PAPER.m) * PAPER.r**2  # uniform disc, kg m^2
IDEAL_TORQUE = MujocoParams(motor_no_load_speed=0.0)  # constant torque whatever the speed
REF = RefSample(0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0)


def drive(
    tau_L: float,
    tau_R: float,
    duration: float,
    terrain: Terrain,
    params: MujocoParams | None = None,
    initial: Pose | None = None,
    robot: RobotParams = PAPER,
) -> tuple[MujocoPlant, dict[str, np.ndarray]]:
    """Run the open-loop controller; return the plant and per-period truth channels."""
    plant = MujocoPlant(robot, terrain, params, 1e-3, initial)
    ctrl = OpenLoop([OpenLoopParams(tau_L, tau_R)], [robot], DT)
    names = ("v", "omega", "skid_u", "slip_L", "slip_R", "normal_L", "normal_R", "theta")
    rows = []
    for _ in range(round(duration / DT)):
        plant.apply(*ctrl.step(plant.measure(), REF))
        plant.advance(DT)
        tr = plant.truth()
        rows.append([plant.time, *(getattr(tr, name) for name in names)])
    names = ("t", *names)
    assert plant.problem() is None
    table = np.array(rows)
    return plant, {name: table[:, i] for i, name in enumerate(names)}


def slope(t: np.ndarray, y: np.ndarray) -> float:
    """Least-squares slope of ``y(t)``."""
    return float(np.polyfit(t, y, 1)[0])


def pitch_deg(plant: MujocoPlant) -> float:
    """Chassis pitch, degrees (nose up negative)."""
    a = plant.qpos_adr["root"]
    qw, qx, qy, qz = plant.data.qpos[a + 3 : a + 7]
    return math.degrees(math.asin(max(-1.0, min(1.0, 2 * (qw * qy - qz * qx)))))


# ------------------------------------------------------------------ rest


@pytest.mark.parametrize("initial", [Pose(), Pose(1.5, -2.0, 2.5)])
def test_robot_at_rest_stays_at_rest(initial: Pose) -> None:
    plant, _ = drive(0.0, 0.0, 2.0, Terrain(0.4), initial=initial)
    meas = plant.measure()
    # 1e-6 (m, rad, m/s): nothing pushes; only rounding moves it (1e-13 measured).
    assert abs(meas.x - initial.x) < 1e-6
    assert abs(meas.y - initial.y) < 1e-6
    assert abs(meas.theta - initial.theta) < 1e-6
    assert math.hypot(meas.xdot, meas.ydot) < 1e-6
    assert abs(meas.phi_L) < 1e-6 and abs(meas.phi_R) < 1e-6


# ------------------------------------------------------------------ traction limit


@pytest.mark.parametrize("mu", [1.0, 0.4, 0.1])
def test_wheels_roll_below_the_traction_limit(mu: float) -> None:
    # Half the torque the static load can transmit: tau = 0.5 mu N r per wheel. An ideal
    # torque source: on dry ground the robot reaches 4.7 m/s, where the default motors'
    # torque-speed line would already cut the torque.
    tau = 0.5 * mu * WHEEL_LOAD * PAPER.r
    _, ch = drive(tau, tau, 1.0, Terrain(mu), IDEAL_TORQUE)
    steady = ch["t"] > 0.5
    for side in ("slip_L", "slip_R"):
        slip = ch[side][steady]
        # 0.2 %: the measured slip (0.054-0.063 %) is the 0.25 mm contact sag shortening the
        # rolling radius, the same on every mu; the issue asks for well under 1 %.
        assert np.abs(slip).max() < 2e-3, (mu, side, slip.max())
    # Rolling: the robot accelerates as a mass m plus the wheels' spin inertia (2 J / r^2).
    expected = 2 * tau / PAPER.r / (PAPER.m + 2 * WHEEL_SPIN_INERTIA / PAPER.r**2)
    # 1 %: the rolling-radius effect makes it 0.05 % faster (measured); the rest is margin
    # for the chassis settling onto a caster at the start.
    assert slope(ch["t"][steady], ch["v"][steady]) == pytest.approx(expected, rel=0.01)


@pytest.mark.parametrize("mu", [0.1, 0.2, 0.4])
def test_wheels_spin_above_the_traction_limit(mu: float) -> None:
    # 1.5 times what the static load can transmit, from an ideal torque source (constant
    # torque at any wheel speed), as the paper's model has it.
    tau = 1.5 * mu * WHEEL_LOAD * PAPER.r
    _, ch = drive(tau, tau, 0.5, Terrain(mu), IDEAL_TORQUE)
    window = ch["t"] > 0.1
    assert ch["slip_L"][window].min() > 0.5 and ch["slip_R"][window].min() > 0.5
    accel = slope(ch["t"][window], ch["v"][window])
    # Coulomb: the floor pushes with mu times the load the wheels carry. The motors'
    # reaction torque 2 tau pitches the chassis onto the rear caster, which takes
    # 2 tau / 0.45 m of the weight (load transfer), so the wheels carry less than m g.
    load = PAPER.m * G - 2 * tau / CASTER_X
    # 5 %: measured within 0.7 % at all three mu; the sliding wheels micro-bounce (MuJoCo's
    # convex contact), which makes the traction force noisy.
    assert accel == pytest.approx(mu * load / PAPER.m, rel=0.05), mu
    # The period-averaged wheel load reported by truth() is that load. 8 %: measured
    # within 1.4 %; the same bounce noise, sampled at 500 Hz.
    mean_load = float(np.mean(ch["normal_L"][window] + ch["normal_R"][window]))
    assert mean_load == pytest.approx(load, rel=0.08), mu
    if mu <= 0.2:
        # The check, about mu g within 15 %, holds where the load transfer is small
        # (0.94 mu g on ice, 0.87 mu g at mu 0.2). At mu 0.4 the wheels spin only above
        # 1.63 N m, which moves at least 15 % of the weight to the caster (0.73 mu g here):
        # physics, not a tolerance to widen.
        assert accel == pytest.approx(mu * G, rel=0.15), mu


def test_motor_speed_limit_bounds_a_wheel_spinning_on_ice() -> None:
    # Full torque on ice: the torque-speed line of the motors stops the spin-up at the
    # speed where the available torque equals what the ice transmits.
    plant, _ = drive(4.0, 4.0, 2.0, Terrain(0.1))
    psi0 = MujocoParams().motor_no_load_speed
    assert 0.8 * psi0 < plant.measure().psi_L < psi0
    # An ideal torque source spins the same wheel up without bound (1860 rad/s in 2 s).
    plant, _ = drive(4.0, 4.0, 2.0, Terrain(0.1), IDEAL_TORQUE)
    assert plant.measure().psi_L > 20 * psi0


def test_split_friction_yaws_toward_the_ice() -> None:
    # Left wheel (body +y) on an ice strip, right wheel on dry ground, equal torques above
    # the ice's traction limit (0.49 N m) and below the dry one (3.4 N m).
    terrain = Terrain(1.0, (Patch("strip", 0.1, label="ice", y=(0.2, 10.0)),))
    plant, ch = drive(1.0, 1.0, 1.0, terrain)
    first = plant.truth()
    assert (first.mu_L, first.mu_R) == (0.1, 1.0)  # still there after 1 s
    # The gripping right wheel pushes harder: a counter-clockwise yaw, toward +y (the ice).
    assert ch["omega"][-1] > 0.2  # rad/s (0.29 measured)
    assert ch["theta"][-1] > 0.1  # rad (0.145 measured)
    late = ch["t"] > 0.5
    assert ch["slip_L"][late].min() > 0.5  # the ice wheel spins
    # 1 %: the dry wheel rolls (0.2 % measured) while the ice wheel micro-bounces; with
    # MuJoCo's default friction damping the bounce shook it to 3 % (see assets/wmr.xml).
    assert np.abs(ch["slip_R"][late]).mean() < 0.01


# ------------------------------------------------------------------ kinematics on dry ground


def test_turning_in_place_follows_the_wheel_encoders() -> None:
    plant, _ = drive(-1.0, 1.0, 3.0, Terrain(1.0))
    meas = plant.measure()
    kinematic = PAPER.r * (meas.phi_R - meas.phi_L) / (2 * PAPER.b)
    # The heading is continuous past pi (5.0 rad here), not wrapped.
    assert meas.theta > math.pi
    # 2 % as the issue asks; measured 0.07 % (the rolling-radius effect again).
    assert meas.theta == pytest.approx(kinematic, rel=0.02)
    # In place: the axle centre stays put. 1 mm: only rounding moves it (1e-16 measured).
    assert math.hypot(meas.x, meas.y) < 1e-3


@pytest.mark.parametrize("theta0", [0.0, 0.7])
def test_driving_straight_keeps_the_heading(theta0: float) -> None:
    plant = MujocoPlant(PAPER, Terrain(1.0), initial=Pose(0.0, 0.0, theta0))
    plant.apply(0.3, 0.3)
    while math.hypot(plant.measure().x, plant.measure().y) < 5.0:
        plant.advance(DT)
    meas = plant.measure()
    # Half a degree over 5 m as the issue asks; measured 1e-13 degrees.
    assert abs(math.degrees(meas.theta - theta0)) < 0.5
    lateral = -math.sin(theta0) * meas.x + math.cos(theta0) * meas.y
    assert abs(lateral) < 0.01  # m, the path stays on the initial heading


# ------------------------------------------------------------------ no wheelie


@pytest.mark.parametrize("sign", [1.0, -1.0])
def test_wheels_stay_on_the_ground_at_the_torque_limit(sign: float) -> None:
    tau = sign * PAPER.torque_limit
    plant = MujocoPlant(PAPER, Terrain(1.0))
    z0 = float(plant.data.qpos[plant.qpos_adr["root"] + 2])
    rise, pitch, loads = 0.0, 0.0, []
    plant.apply(tau, tau)
    for _ in range(500):
        plant.advance(DT)
        z = float(plant.data.qpos[plant.qpos_adr["root"] + 2])
        rise, pitch = max(rise, z - z0), max(pitch, abs(pitch_deg(plant)))
        tr = plant.truth()
        loads.append(tr.normal_L + tr.normal_R)
    # The chassis rests on a caster at 1 mm / 0.45 m = 0.13 degrees; a wheelie pivots about
    # it and lifts the axle (50 mm measured at 11 N m). 0.5 degrees and 1 mm leave room for
    # the sub-millimetre bounce of a briefly spinning wheel (0.21 degrees, 0.5 mm measured).
    assert pitch < 0.5
    assert rise < 1e-3
    # The wheels keep at least the load the caster leaves them (m g - 2 |tau| / 0.45 m;
    # 5 % for the bounce noise): 40 N measured, 31 N predicted for 4 N m.
    assert np.mean(loads) > 0.95 * (PAPER.m * G - 2 * abs(tau) / CASTER_X)


def test_a_real_wheelie_is_detected() -> None:
    # Negative control for the test above: 12 N m per wheel exceeds the caster's
    # 0.45 m * m g / 2 = 11 N m, and the robot tips onto its rear caster.
    strong = RobotParams(torque_limit=12.0)
    plant = MujocoPlant(strong, Terrain(1.5), IDEAL_TORQUE)
    z0 = float(plant.data.qpos[plant.qpos_adr["root"] + 2])
    plant.apply(12.0, 12.0)
    for _ in range(250):
        plant.advance(DT)
    assert float(plant.data.qpos[plant.qpos_adr["root"] + 2]) - z0 > 5e-3
