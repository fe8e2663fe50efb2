"""The MJCF robot and the MuJoCo plant's construction, parameters and API (no long physics)."""

from __future__ import annotations

import importlib.resources
import math

import mujoco
import numpy as np
import pytest

from wmr_mj.errors import ParamError
from wmr_mj.plants.mujoco import (
    MujocoParams,
    MujocoPlant,
    build_model,
    mu_rgba,
    patch_clearance,
    yaw_inertia_about_com,
)
from wmr_mj.plants.terrain import Patch, Terrain
from wmr_mj.types import Pose, RobotParams

PAPER = RobotParams()


def _forward(model: mujoco.MjModel) -> mujoco.MjData:
    data = mujoco.MjData(model)
    mujoco.mj_forward(model, data)
    return data


def test_xml_opens_unchanged_in_mujoco() -> None:
    # MuJoCo's own loader, on the file shipped inside the package: no Python edits needed.
    with importlib.resources.as_file(
        importlib.resources.files("wmr_mj") / "assets" / "wmr.xml"
    ) as path:
        model = mujoco.MjModel.from_xml_path(str(path))
    assert model.opt.cone == mujoco.mjtCone.mjCONE_ELLIPTIC
    assert model.opt.solver == mujoco.mjtSolver.mjSOL_NEWTON
    assert model.opt.impratio >= 10
    assert model.opt.timestep <= 1e-3
    for name in ("motor_L", "motor_R"):
        lim = PAPER.torque_limit  # types.RobotParams default
        assert model.actuator(name).ctrlrange.tolist() == [-lim, lim]
    # Left wheel at +y, right at -y, forward +x.
    data = _forward(model)
    assert data.xpos[model.body("wheel_L").id, 1] == pytest.approx(0.45)
    assert data.xpos[model.body("wheel_R").id, 1] == pytest.approx(-0.45)
    assert data.xpos[model.body("chassis").id, 2] == pytest.approx(0.2)


def test_compiled_mass_and_yaw_inertia_are_the_papers() -> None:
    model = build_model()
    data = _forward(model)
    # Within 1 % as the issue asks; the model is built to match exactly (1e-6 here).
    assert mujoco.mj_getTotalmass(model) == pytest.approx(5.0, rel=0.01)
    mass, yaw = yaw_inertia_about_com(model, data)
    assert mass == pytest.approx(5.0, rel=0.01)
    assert yaw == pytest.approx(4.0, rel=0.01)
    # Second, independent route: the free joint's yaw entry of the joint-space inertia
    # (about the chassis origin, which is the COM, see below; the wheels' spin DOFs are about
    # y and do not couple to yaw).
    M = np.zeros((model.nv, model.nv))
    mujoco.mj_fullM(model, data, M)
    yaw_dof = model.jnt_dofadr[model.joint("root").id] + 5
    assert M[yaw_dof, yaw_dof] == pytest.approx(4.0, rel=0.01)
    assert M[yaw_dof, yaw_dof] == pytest.approx(yaw, rel=1e-9)


def test_centre_of_mass_is_on_the_axle_centre() -> None:
    model = build_model()
    data = _forward(model)
    chassis = model.body("chassis").id
    # 1e-12 m: it is there by construction (symmetric bodies), only rounding remains.
    np.testing.assert_allclose(data.subtree_com[chassis], data.xpos[chassis], atol=1e-12)


def test_non_default_robot_params_change_the_model() -> None:
    robot = RobotParams(r=0.15, b=0.3, m=8.0, I=2.5, torque_limit=2.0)
    model = build_model(robot)
    data = _forward(model)
    mass, yaw = yaw_inertia_about_com(model, data)
    assert mass == pytest.approx(8.0, rel=1e-9)
    assert yaw == pytest.approx(2.5, rel=1e-9)
    assert model.geom("wheel_L").size[0] == pytest.approx(0.15)
    assert data.xpos[model.body("wheel_L").id, 1] == pytest.approx(0.3)
    assert data.xpos[model.body("wheel_R").id, 1] == pytest.approx(-0.3)
    assert model.actuator("motor_L").ctrlrange.tolist() == [-2.0, 2.0]
    assert model.actuator("motor_R").forcerange.tolist() == [-2.0, 2.0]
    # Casters keep 1 mm of clearance under the new, smaller wheels.
    caster = model.geom("caster_B").id
    bottom = data.geom_xpos[caster, 2] - model.geom_size[caster, 0]
    assert bottom - (data.xpos[model.body("chassis").id, 2] - 0.15) == pytest.approx(1e-3)


def test_non_default_robot_really_drives_differently() -> None:
    # Same torque, double mass: half the acceleration (rolling, wheel inertia scales too).
    speeds = []
    for m in (5.0, 10.0):
        plant = MujocoPlant(RobotParams(m=m, I=4.0 * m / 5.0), Terrain(1.0))
        plant.apply(1.0, 1.0)
        for _ in range(100):
            plant.advance(0.002)
        speeds.append(plant.truth().v)
    # 1 %: both roll without slip; only the 0.05 % rolling-radius effect differs.
    assert speeds[1] == pytest.approx(speeds[0] / 2, rel=0.01)


def test_yaw_inertia_the_wheels_alone_exceed_is_rejected() -> None:
    with pytest.raises(ParamError) as info:
        build_model(RobotParams(I=0.05))
    assert info.value.key == "I"
    assert "kg m^2" in info.value.expected


def test_patches_become_visual_only_geoms_coloured_by_mu() -> None:
    terrain = Terrain(
        1.0,
        (
            Patch("rect", 0.4, label="wet", x=(1.0, 3.0), y=(-1.0, 1.0)),
            Patch("circle", 0.1, label="ice", center=(2.0, 0.0), radius=0.5),
            Patch("strip", 0.2, y=(2.0, 2.5)),
        ),
    )
    model = build_model(terrain=terrain)
    for i in range(3):
        g = model.geom(f"patch_{i}")
        assert g.contype[0] == 0 and g.conaffinity[0] == 0
    np.testing.assert_allclose(model.geom("patch_0").rgba, mu_rgba(0.4))
    np.testing.assert_allclose(model.geom("patch_1").rgba, mu_rgba(0.1))
    assert not np.allclose(mu_rgba(0.1), mu_rgba(1.0))
    np.testing.assert_allclose(model.geom("patch_0").size[:2], [1.0, 1.0])
    np.testing.assert_allclose(model.geom("patch_0").pos[:2], [2.0, 0.0])
    assert model.geom("patch_1").size[0] == pytest.approx(0.5)
    np.testing.assert_allclose(model.geom("patch_2").pos[1], 2.25)
    assert model.geom("patch_2").size[0] >= 50  # a strip is open along x
    # Later patches are drawn above earlier ones (the later one wins in Terrain.mu_at).
    assert model.geom("patch_1").pos[2] > model.geom("patch_0").pos[2]


def test_solver_settings_and_physics_step_come_from_the_params() -> None:
    params = MujocoParams(impratio=50.0, iterations=30, noslip_iterations=3, integrator="euler")
    plant = MujocoPlant(PAPER, Terrain(), params, physics_dt=5e-4)
    opt = plant.model.opt
    assert opt.timestep == 5e-4
    assert opt.impratio == 50.0
    assert opt.iterations == 30
    assert opt.noslip_iterations == 3
    assert opt.integrator == mujoco.mjtIntegrator.mjINT_EULER
    plant.advance(0.002)
    assert plant.physics_steps == 4


@pytest.mark.parametrize(
    ("kwargs", "key"),
    [
        ({"impratio": 0.5}, "impratio"),
        ({"tolerance": -1.0}, "tolerance"),
        ({"iterations": 0}, "iterations"),
        ({"iterations": 10.0}, "iterations"),
        ({"ls_iterations": True}, "ls_iterations"),
        ({"noslip_iterations": -1}, "noslip_iterations"),
        ({"integrator": "leapfrog"}, "integrator"),
        ({"contact_timeconst": 0.0}, "contact_timeconst"),
        ({"friction_timeconst": math.nan}, "friction_timeconst"),
        ({"motor_no_load_speed": -1.0}, "motor_no_load_speed"),
        ({"settle_time": -0.1}, "settle_time"),
    ],
)
def test_bad_mujoco_params_name_the_key(kwargs: dict, key: str) -> None:
    with pytest.raises(ParamError) as info:
        MujocoParams(**kwargs)
    assert info.value.key == key


@pytest.mark.parametrize(
    ("params", "physics_dt", "key"),
    [
        (MujocoParams(), 2e-3, "physics_dt"),
        (MujocoParams(), 0.0, "physics_dt"),
        (MujocoParams(contact_timeconst=1e-3), 1e-3, "contact_timeconst"),
        (MujocoParams(friction_timeconst=1e-3), 1e-3, "friction_timeconst"),
    ],
)
def test_plant_rejects_steps_it_cannot_resolve(
    params: MujocoParams, physics_dt: float, key: str
) -> None:
    with pytest.raises(ParamError) as info:
        MujocoPlant(PAPER, Terrain(), params, physics_dt)
    assert info.value.key == key


@pytest.mark.parametrize("dt", [0.0015, 0.0, -0.002, math.inf])
def test_advance_rejects_a_dt_that_is_not_whole_physics_steps(dt: float) -> None:
    plant = MujocoPlant(PAPER, Terrain())
    with pytest.raises(ParamError) as info:
        plant.advance(dt)
    assert info.value.key == "dt"
    assert plant.physics_steps == 0


def test_initial_pose_is_exact_after_settling() -> None:
    plant = MujocoPlant(PAPER, Terrain(), initial=Pose(1.5, -2.0, 2.5))
    meas = plant.measure()
    assert (meas.t, meas.x, meas.y, meas.theta) == (0.0, 1.5, -2.0, 2.5)
    assert (meas.phi_L, meas.phi_R, meas.psi_L, meas.psi_R) == (0.0, 0.0, 0.0, 0.0)
    assert plant.time == 0.0 and plant.physics_steps == 0
    # Settled on the wheels: 0.25 mm sag with the default contact (0.1-0.5 mm accepted).
    sag = PAPER.r - float(plant.data.qpos[2])
    assert 1e-4 < sag < 5e-4
    truth = plant.truth()
    assert truth.contact_L and truth.contact_R
    # The wheels carry the whole weight at rest; the casters hang 1 mm above the floor.
    assert truth.normal_L + truth.normal_R == pytest.approx(PAPER.m * 9.81, rel=1e-3)


def test_apply_saturates_at_the_torque_limit() -> None:
    plant = MujocoPlant(PAPER, Terrain())
    plant.apply(10.0, -10.0)
    plant.advance(0.002)
    lim = PAPER.torque_limit
    assert plant.torques == (lim, -lim)


def test_motor_torque_falls_with_speed() -> None:
    plant = MujocoPlant(PAPER, Terrain(1.0), MujocoParams(motor_no_load_speed=25.0))
    plant.data.qvel[plant.dof_adr["wheel_L"]] = 12.5  # half the no-load speed, forward
    plant.data.qvel[plant.dof_adr["wheel_R"]] = -12.5
    lim = PAPER.torque_limit
    plant.apply(lim, lim)
    plant.advance(0.001)
    tau_L, tau_R = plant.torques
    assert tau_L == pytest.approx(lim / 2)  # driving along the rotation: half the limit
    assert tau_R == pytest.approx(lim)  # against it (braking): the full limit


def test_truth_slip_guard_and_clip() -> None:
    plant = MujocoPlant(PAPER, Terrain())
    assert plant.truth().slip_L == 0.0  # at rest: 0 / (guard 0.01 m/s)
    # Chassis sliding forward at 0.5 m/s over locked wheels: (0 - 0.5) / 0.01, clipped.
    plant.data.qvel[plant.dof_adr["root"]] = 0.5
    plant.refresh()
    assert plant.truth().slip_L == -1.0
    # Wheel surface 1 m/s, hub 0.5 m/s: 0.5.
    plant.data.qvel[plant.dof_adr["wheel_L"]] = 1.0 / PAPER.r
    plant.refresh()
    assert plant.truth().slip_L == pytest.approx(0.5)
    # Wheel surface 5 mm/s, hub at rest: 0.005 / 0.01 (guarded denominator).
    plant.data.qvel[plant.dof_adr["root"]] = 0.0
    plant.data.qvel[plant.dof_adr["wheel_L"]] = 0.005 / PAPER.r
    plant.refresh()
    assert plant.truth().slip_L == pytest.approx(0.5)


def test_touch_sensors_match_mj_contact_force() -> None:
    plant = MujocoPlant(PAPER, Terrain(0.4))
    plant.apply(1.0, 2.0)
    plant.advance(0.001)
    model, data = plant.model, plant.data
    wheel = {model.geom("wheel_L").id: 0, model.geom("wheel_R").id: 1}
    normal = [0.0, 0.0]
    force = np.zeros(6)
    for i in range(data.ncon):
        for g in data.contact.geom[i]:
            if int(g) in wheel:
                mujoco.mj_contactForce(model, data, i, force)
                normal[wheel[int(g)]] += force[0]
    truth = plant.truth()
    # One physics step: the average is that step's value; 1e-9 relative is rounding.
    assert truth.normal_L == pytest.approx(normal[0], rel=1e-9)
    assert truth.normal_R == pytest.approx(normal[1], rel=1e-9)


def test_friction_under_each_wheel_is_written_before_the_step() -> None:
    terrain = Terrain(1.0, (Patch("strip", 0.1, y=(0.2, 10.0)),))
    plant = MujocoPlant(PAPER, terrain)
    truth = plant.truth()
    assert (truth.mu_L, truth.mu_R) == (0.1, 1.0)
    plant.advance(0.002)
    model, data = plant.model, plant.data
    mu_of_geom = {}
    for i in range(data.ncon):
        g1, g2 = (int(g) for g in data.contact.geom[i])
        mu_of_geom[model.geom(g1 if g1 != 0 else g2).name] = data.contact.friction[i, 0]
    # MuJoCo clamps friction at mjMINMU = 1e-5 at most; these are far from it.
    assert mu_of_geom["wheel_L"] == pytest.approx(0.1)
    assert mu_of_geom["wheel_R"] == pytest.approx(1.0)


def test_problem_reports_bad_commands_state_and_warnings() -> None:
    plant = MujocoPlant(PAPER, Terrain())
    assert plant.problem() is None
    plant.apply(math.nan, 1.0)
    assert "tau_L" in (plant.problem() or "")

    plant = MujocoPlant(PAPER, Terrain())
    plant.data.qvel[0] = math.inf
    plant.refresh()
    assert "non-finite" in (plant.problem() or "")

    plant = MujocoPlant(PAPER, Terrain())
    plant.data.warning[mujoco.mjtWarning.mjWARN_BADQACC].number = 1
    assert "mjWARN_BADQACC" in (plant.problem() or "")


PATCHY = Terrain(
    1.0,
    (
        Patch("rect", 0.4, x=(0.5, 2.0), y=(-1.0, 0.2)),
        Patch("circle", 0.1, center=(1.2, 0.6), radius=0.5),
        Patch("strip", 0.6, x=(1.0, 1.1)),
        Patch("strip", 0.2, y=(0.9, 1.0)),
    ),
)


@pytest.mark.parametrize(
    ("point", "expected"),
    [
        ((1.2, 0.6), 0.1),  # circle centre: 0.5 to its rim, but the x strip's edge is 0.1 away
        ((0.6, -0.5), 0.1),  # inside the rect, 0.1 from its left edge
        ((0.0, 0.0), 0.5),  # outside everything, 0.5 from the rect's left edge
        ((3.0, 1.5), 0.5),  # outside everything, 0.5 above the y strip
    ],
)
def test_patch_clearance_is_the_distance_to_the_nearest_boundary(
    point: tuple[float, float], expected: float
) -> None:
    assert patch_clearance(PATCHY, *point) == pytest.approx(expected)
    assert patch_clearance(Terrain(0.3), *point) == math.inf


def test_patch_clearance_is_conservative() -> None:
    # Within the clearance, mu_at cannot change: seeded random points and moves.
    rng = np.random.default_rng(7)
    for _ in range(2000):
        px, py = rng.uniform(-0.5, 3.0, 2)
        clear = patch_clearance(PATCHY, px, py)
        angle, frac = rng.uniform(0, 2 * math.pi), rng.uniform(0, 0.999)
        qx, qy = px + frac * clear * math.cos(angle), py + frac * clear * math.sin(angle)
        assert PATCHY.mu_at(qx, qy) == PATCHY.mu_at(px, py), (px, py, qx, qy)


def test_friction_written_every_step_is_mu_below_the_hub() -> None:
    # A turn across rects, a circle and strips, one physics step per advance: before each
    # step the pair friction must equal Terrain.mu_at below each hub.
    plant = MujocoPlant(PAPER, PATCHY, physics_dt=1e-3, initial=Pose(0.2, -0.3, 0.3))
    changes = 0
    last = None
    for _ in range(1500):
        a = plant.qpos_adr["root"]
        x, y, _z, qw, qx, qy, qz = plant.data.qpos[a : a + 7]
        ex = PAPER.b * 2 * (qx * qy - qw * qz)
        ey = PAPER.b * (1 - 2 * (qx * qx + qz * qz))
        plant.apply(1.0, 1.4)
        plant.advance(1e-3)
        mu = plant.model.pair_friction[:, 0].tolist()
        assert mu == [PATCHY.mu_at(x + ex, y + ey), PATCHY.mu_at(x - ex, y - ey)]
        changes += mu != last
        last = mu
        # And truth() reports mu below the hubs where they are now.
        x, y, _z, qw, qx, qy, qz = plant.data.qpos[a : a + 7]
        ex = PAPER.b * 2 * (qx * qy - qw * qz)
        ey = PAPER.b * (1 - 2 * (qx * qx + qz * qz))
        truth = plant.truth()
        assert (truth.mu_L, truth.mu_R) == (
            PATCHY.mu_at(x + ex, y + ey),
            PATCHY.mu_at(x - ex, y - ey),
        )
    assert changes > 5  # the path really crosses patch boundaries


def test_a_whole_periods_normal_load_is_the_mean_of_its_single_steps() -> None:
    # The plant takes a Coulomb period in one mj_step(m, d, n) call and reads the steps'
    # normal loads from the touch sensors' history: they must be the single steps' values.
    plant = MujocoPlant(PAPER, Terrain(0.4))
    model, data = plant.model, plant.data
    ref = mujoco.MjData(model)
    touch = [model.sensor_adr[model.sensor(f"touch_{side}").id] for side in "LR"]
    for _ in range(30):
        mujoco.mj_copyData(ref, model, data)
        plant.apply(2.5, 3.0)
        plant.advance(0.005)  # five steps in one call
        ref.ctrl[:] = data.ctrl  # the torques after the motor limit
        loads = []
        for _ in range(5):
            mujoco.mj_step(model, ref)
            loads.append(ref.sensordata[touch])
        assert np.array_equal(ref.qpos, data.qpos)
        total = np.zeros(2)
        for f in loads:
            total += f
        truth = plant.truth()
        assert (truth.normal_L, truth.normal_R) == tuple((total / 5).tolist())
