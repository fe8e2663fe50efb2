"""The robot's MuJoCo model: ``assets/wmr.xml`` edited with :class:`mujoco.MjSpec`.

The spec takes a robot's wheel radius, track, mass, yaw inertia and torque limit, the solver
settings, visual-only geoms for the terrain's patches and, for the plant's batched stepping,
sensor histories (MuJoCo ``nsample``) of the wheels' normal loads and hub positions, so that
one call of ``n`` steps (``mj_step(m, d, n)``, or ``Batch.step`` for a batch) leaves every
physics step's values behind.
"""

from __future__ import annotations

import functools
import importlib.resources

import mujoco
import numpy as np

from ...errors import require
from ...types import RobotParams
from ..ground import ground_of
from ..shapes import Disc
from ..terrain import Patch, Terrain
from .params import INTEGRATORS, MAX_PHYSICS_DT, MujocoParams

PATCH_THICKNESS = 5e-4
"""Half thickness of a patch's visual geom, m (it sits on the floor, collides with nothing)."""

PATCH_STRIP_HALF_LENGTH = 100.0
"""Half length of a strip's visual geom along its open direction, m."""

CONTACT_SENSOR_NETFORCE = 3
"""MuJoCo contact sensor ``reduce="netforce"``: one synthetic contact, its force in world axes."""

HISTORY = 8
"""Physics steps of sensor history kept (the most one ``mj_step(m, d, n)`` call may take)."""

PATCH_GEOMS = 32
"""Most patches drawn as geoms in the plant's own model: MuJoCo poses every geom every step
(10,000 visual geoms made a step 17 times slower), so a larger terrain is drawn by viewers
from the :class:`~wmr_mj.plants.terrain.Terrain` instead (``build_spec(patch_geoms=True)``)."""


def asset_xml() -> str:
    """Return the bundled robot model, ``assets/wmr.xml``, as text."""
    return (importlib.resources.files("wmr_mj") / "assets" / "wmr.xml").read_text(encoding="utf-8")


@functools.cache
def wheel_geometry() -> tuple[float, float]:
    """``(wheel mass fraction, wheel half width m)`` of the bundled robot: what the XML fixes."""
    spec = mujoco.MjSpec.from_string(asset_xml())
    wheel, chassis = spec.body("wheel_L"), spec.body("chassis")
    return wheel.mass / (chassis.mass + 2 * wheel.mass), float(spec.geom("wheel_L").size[1])


def wheels_yaw(robot: RobotParams) -> float:
    """Yaw inertia the two wheels take of ``robot.I`` (uniform discs at ``+-b``), kg m^2."""
    frac, half_width = wheel_geometry()
    m_w = frac * robot.m
    r, b = robot.r, robot.b
    return 2 * (m_w * b * b + m_w * (3 * r * r + 4 * half_width * half_width) / 12)


def spin_mass(robot: RobotParams, params: MujocoParams) -> float:
    """A wheel's spin inertia (its motor's armature included) at its rim, kg."""
    m_w = wheel_geometry()[0] * robot.m
    return (0.5 * m_w * robot.r * robot.r + params.wheel_armature) / robot.r**2


def check_robot(robot: RobotParams) -> None:
    """Raise ParamError ``b`` or ``I`` for a robot the wheels of the XML cannot make.

    The track must be wider than a wheel, and the wheels alone must not take all of ``I``.
    """
    half_width = wheel_geometry()[1]
    b = robot.b
    require(b > 2 * half_width, "b", f"a half track > {2 * half_width} m (the wheel width)", b)
    yaw = wheels_yaw(robot)
    require(
        yaw < robot.I,
        "I",
        f"a yaw inertia > {yaw:.4g} kg m^2 (the wheels' own share at m = {robot.m}, b = {b}, "
        f"r = {robot.r})",
        robot.I,
    )


def mu_rgba(mu: float) -> list[float]:
    """Colour of a friction patch: pale blue for ice (mu 0) to dark brown for mu >= 1.

    Args:
        mu: friction coefficient.

    Returns:
        ``[r, g, b, a]`` in 0..1.

    """
    t = min(max(mu, 0.0), 1.0)
    ice, dry = (0.78, 0.92, 1.0), (0.36, 0.28, 0.2)
    return [ice[i] + t * (dry[i] - ice[i]) for i in range(3)] + [0.85]


def _add_patch_geom(spec: mujoco.MjSpec, index: int, patch: Patch) -> None:
    # Later patches win in Terrain.mu_at, so they are drawn a little higher.
    z = PATCH_THICKNESS * (1.0 + 0.2 * index)
    geom = spec.worldbody.add_geom()
    geom.name = f"patch_{index}"
    geom.contype = 0
    geom.conaffinity = 0
    geom.mass = 0.0
    geom.rgba = mu_rgba(patch.mu)
    far = (-PATCH_STRIP_HALF_LENGTH, PATCH_STRIP_HALF_LENGTH) * 2  # a strip's open direction
    drawn = patch.form.footprint(far)
    if isinstance(drawn, Disc):
        geom.type = mujoco.mjtGeom.mjGEOM_CYLINDER
        geom.size = [drawn.radius, PATCH_THICKNESS, 0.0]
        geom.pos = [drawn.cx, drawn.cy, z]
        return
    geom.type = mujoco.mjtGeom.mjGEOM_BOX
    geom.size = [(drawn.x_hi - drawn.x_lo) / 2, (drawn.y_hi - drawn.y_lo) / 2, PATCH_THICKNESS]
    geom.pos = [(drawn.x_hi + drawn.x_lo) / 2, (drawn.y_hi + drawn.y_lo) / 2, z]


def build_spec(
    robot: RobotParams,
    terrain: Terrain,
    params: MujocoParams,
    physics_dt: float,
    history: int = HISTORY,
    patch_geoms: bool | None = None,
) -> mujoco.MjSpec:
    """Load ``assets/wmr.xml`` with ``robot``'s parameters and ``terrain``'s patches applied.

    Wheel mass stays the XML's fraction of the total mass (4 % each); the wheels are uniform
    discs of the XML's width; the chassis takes the remaining mass and yaw inertia, keeping
    the XML's ratio of pitch and roll to yaw inertia. Casters keep their distance from the
    axle and their clearance, and scale their radius with the wheel radius.

    Args:
        robot: physical robot parameters.
        terrain: friction field; each patch becomes a visual-only geom coloured by its mu.
        params: solver settings.
        physics_dt: physics step, s.
        history: physics steps of history of the touch and hub sensors.
        patch_geoms: add the patches' visual geoms; None: if there are at most
            :data:`PATCH_GEOMS` of them.

    Returns:
        The edited (uncompiled) spec.

    Raises:
        ParamError: if the wheels alone would exceed ``robot.I``, or the track is narrower
            than a wheel.

    """
    spec = mujoco.MjSpec.from_string(asset_xml())

    # What the XML fixes and the robot parameters scale.
    wheel_L = spec.body("wheel_L")
    chassis = spec.body("chassis")
    mass0 = chassis.mass + 2 * wheel_L.mass
    wheel_frac = wheel_L.mass / mass0
    r0 = float(spec.geom("wheel_L").size[0])
    half_width = float(spec.geom("wheel_L").size[1])
    caster = spec.geom("caster_F")
    caster_ratio = float(caster.size[0]) / r0
    caster_x = abs(float(caster.pos[0]))
    clearance = float(caster.pos[2]) + r0 - float(caster.size[0])
    tilt_ratio = float(chassis.inertia[0]) / float(chassis.inertia[2])

    check_robot(robot)
    r, b = robot.r, robot.b
    m_w = wheel_frac * robot.m
    Iw_spin = 0.5 * m_w * r * r
    Iw_tilt = m_w * (3 * r * r + 4 * half_width * half_width) / 12
    Ic_yaw = robot.I - wheels_yaw(robot)

    ground = ground_of(terrain)
    chassis.pos = ground.place(0.0, 0.0, 0.0, r)[:3]  # the model's reference pose
    chassis.mass = robot.m - 2 * m_w
    chassis.inertia = [tilt_ratio * Ic_yaw, tilt_ratio * Ic_yaw, Ic_yaw]
    for side, sign in (("L", 1.0), ("R", -1.0)):
        body = spec.body(f"wheel_{side}")
        body.pos = [0.0, sign * b, 0.0]
        body.mass = m_w
        body.inertia = [Iw_tilt, Iw_spin, Iw_tilt]
        spec.geom(f"wheel_{side}").size = [r, half_width, r]
        spec.geom(f"wheel_{side}_visual").size = [r, half_width, 0.0]
        spec.geom(f"wheel_{side}_mark").size = [0.75 * r, half_width + 0.002, 0.075 * r]
        pair = spec.pair(f"wheel_{side}_floor")
        pair.solref = [params.contact_timeconst, 1.0]
        pair.solreffriction = [params.friction_timeconst, 1.0]
        if params.tire != "coulomb":
            pair.condim = 1  # normal force only: the tire model supplies the tangential force
        mu = terrain.mu
        pair.friction = [mu, mu, *(float(f) for f in pair.friction[2:])]
        wheel = spec.geom(f"wheel_{side}")
        wheel.friction = [mu, float(wheel.friction[1]), float(wheel.friction[2])]
        spec.joint(f"wheel_{side}").armature = params.wheel_armature
        motor = spec.actuator(f"motor_{side}")
        motor.ctrlrange = [-robot.torque_limit, robot.torque_limit]
        motor.forcerange = [-robot.torque_limit, robot.torque_limit]
    rc = caster_ratio * r
    for name in ("F", "B"):
        geom = spec.geom(f"caster_{name}")
        geom.size = [rc, 0.0, 0.0]
        geom.pos = [float(geom.pos[0]), 0.0, -(r - rc) + clearance]
        fork = spec.geom(f"fork_{name}")
        x = float(fork.fromto[0])
        fork.fromto = [x, 0.0, 0.01, x, 0.0, -(r - 2 * rc)]
    spec.geom("axle").fromto = [0.0, -(b - half_width), 0.0, 0.0, b - half_width, 0.0]
    deck = spec.geom("deck")
    deck.size = [caster_x - 0.05, max(0.05, b - 2 * half_width - 0.04), float(deck.size[2])]

    ground.emit(spec)

    opt = spec.option
    opt.timestep = physics_dt
    opt.impratio = params.impratio
    opt.tolerance = params.tolerance
    opt.iterations = params.iterations
    opt.ls_iterations = params.ls_iterations
    opt.noslip_iterations = params.noslip_iterations
    opt.integrator = INTEGRATORS[params.integrator]

    if params.tire == "coulomb":
        for side in ("L", "R"):
            # Net contact force of the wheel on the floor, world frame (MuJoCo's contact
            # sensor; read by MujocoPlant.truth).
            sensor = spec.add_sensor()
            sensor.name = f"contact_force_{side}"
            sensor.type = mujoco.mjtSensor.mjSENS_CONTACT
            sensor.objtype = mujoco.mjtObj.mjOBJ_GEOM
            sensor.objname = f"wheel_{side}"
            sensor.reftype = mujoco.mjtObj.mjOBJ_GEOM
            sensor.refname = "floor"
            sensor.intprm[0] = 1 << int(mujoco.mjtConDataField.mjCONDATA_FORCE)
            sensor.intprm[1] = CONTACT_SENSOR_NETFORCE
            sensor.intprm[2] = 1
    for side in ("L", "R"):
        spec.sensor(f"touch_{side}").nsample = history
        # The hub's world position before each step: checks a period's friction afterwards.
        hub = spec.add_sensor()
        hub.name = f"hub_{side}"
        hub.type = mujoco.mjtSensor.mjSENS_FRAMEPOS
        hub.objtype = mujoco.mjtObj.mjOBJ_BODY
        hub.objname = f"wheel_{side}"
        hub.nsample = history
    if patch_geoms or (patch_geoms is None and len(terrain.patches) <= PATCH_GEOMS):
        for i, patch in enumerate(terrain.patches):
            _add_patch_geom(spec, i, patch)
    return spec


def build_model(
    robot: RobotParams | None = None,
    terrain: Terrain | None = None,
    params: MujocoParams | None = None,
    physics_dt: float = MAX_PHYSICS_DT,
    textures: bool = True,
    patch_geoms: bool | None = None,
) -> mujoco.MjModel:
    """Compile :func:`build_spec` (defaults: the paper's robot on uniform ``mu = 1``).

    Args:
        robot: physical robot parameters (default the paper's).
        terrain: friction field (default uniform ``mu = 1``).
        params: solver settings (default :class:`MujocoParams`).
        physics_dt: physics step, s.
        textures: keep the sky and floor textures (1.4 MB a model); a model that is never
            rendered (a member of a batch) leaves them out. Physics is the same either way.
        patch_geoms: as :func:`build_spec` has it (visual only: the same physics either way).

    Returns:
        The compiled model.

    """
    spec = build_spec(
        robot or RobotParams(),
        terrain or Terrain(),
        params or MujocoParams(),
        physics_dt,
        patch_geoms=patch_geoms,
    )
    if not textures:
        for material in spec.materials:
            material.textures = [""] * len(material.textures)
        for texture in list(spec.textures):
            spec.delete(texture)
    return spec.compile()


def yaw_inertia_about_com(model: mujoco.MjModel, data: mujoco.MjData) -> tuple[float, float]:
    """Total mass and yaw inertia of the compiled robot about the vertical through its COM.

    Sums each body's inertia about the world vertical axis (rotated principal inertia plus
    the parallel-axis term) after :func:`mujoco.mj_forward`.

    Args:
        model: compiled model.
        data: its data, after ``mj_forward``.

    Returns:
        ``(mass kg, yaw inertia kg m^2)``.

    """
    mass = float(model.body_mass[1:].sum())
    com = (model.body_mass[1:, None] * data.xipos[1:]).sum(axis=0) / mass
    total = 0.0
    for body in range(1, model.nbody):
        R = data.ximat[body].reshape(3, 3)
        inertia = R @ np.diag(model.body_inertia[body]) @ R.T
        dx, dy = data.xipos[body, :2] - com[:2]
        total += float(inertia[2, 2]) + float(model.body_mass[body]) * (dx * dx + dy * dy)
    return mass, total
