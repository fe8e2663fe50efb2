"""The MuJoCo plant's settings: the ``[plant.mujoco]`` table, and the plant's fixed limits.

The physics behind the defaults (creep, sag, load transfer, tyre regimes) is in
``docs/physics.md``.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass

import mujoco

from ...errors import require
from ..tire import TIRE_MODELS

INTEGRATORS: dict[str, mujoco.mjtIntegrator] = {
    "euler": mujoco.mjtIntegrator.mjINT_EULER,
    "implicit": mujoco.mjtIntegrator.mjINT_IMPLICIT,
    "implicitfast": mujoco.mjtIntegrator.mjINT_IMPLICITFAST,
    "rk4": mujoco.mjtIntegrator.mjINT_RK4,
}

MAX_PHYSICS_DT = 1e-3
"""Longest physics step the plant accepts, s (contact and friction stay resolved below it)."""

MAX_SOLVER_ITERATIONS = 10_000
"""Most iterations a physics step's solver, line search or no-slip pass may be given: 100
times MuJoCo's default solver budget, far beyond what a converging step uses, and well
inside the C ``int`` MuJoCo keeps them in."""

SLIP_GUARD = 1e-2
"""Smallest wheel surface speed ``|r psi|`` used as the slip denominator, m/s."""


def check_step(physics_dt: float) -> None:
    """Raise ParamError ``physics_dt`` unless it is a step in (0, :data:`MAX_PHYSICS_DT`] s."""
    require(
        math.isfinite(physics_dt) and 0 < physics_dt <= MAX_PHYSICS_DT,
        "physics_dt",
        f"a step in (0, {MAX_PHYSICS_DT}] s for the MuJoCo plant",
        physics_dt,
    )


def check_time_constants(params: MujocoParams, physics_dt: float) -> None:
    """Raise ParamError for a contact time constant under two physics steps (unresolved)."""
    for key in ("contact_timeconst", "friction_timeconst"):
        value = getattr(params, key)
        require(
            value >= 2 * physics_dt, key, f"at least two physics steps ({2 * physics_dt} s)", value
        )


def _is_int(value: object) -> bool:
    return isinstance(value, int) and not isinstance(value, bool)


@dataclass(frozen=True)
class MujocoParams:
    """Simulation settings of the MuJoCo plant: a scenario's ``[plant.mujoco]`` table.

    Attributes:
        impratio: ratio of friction to normal constraint impedance (MuJoCo ``impratio``); the
            soft contact's creep under a tangential load scales as its inverse (3e-5 m/s at
            half the friction limit with 100, 3e-4 m/s with 10).
        tolerance: Newton solver tolerance (MuJoCo ``tolerance``).
        iterations: maximum solver iterations per step.
        ls_iterations: maximum line-search iterations per solver iteration.
        noslip_iterations: MuJoCo's no-slip post-pass iterations (0 = off; it removes the
            remaining creep at the cost of a slower step).
        integrator: ``"implicitfast"``, ``"implicit"``, ``"euler"`` or ``"rk4"``.
        contact_timeconst: time constant of the wheel contacts' normal direction (``solref``),
            s; at least twice the physics step. 0.02 s (MuJoCo's default): 0.25 mm static sag.
        friction_timeconst: time constant of the wheel contacts' friction rows
            (``solreffriction``), s; at least twice the physics step. It sets the friction
            damping ``B = 2 / (0.95 friction_timeconst)``: a rolling robot in a turn drifts
            sideways at ``a_lat / B`` (0.024 s per m/s^2 at 0.05 s) while a sliding wheel
            bounces more the larger ``B`` is (see ``assets/wmr.xml``).
        motor_no_load_speed: wheel speed at which a motor's available torque falls to zero,
            rad/s; the torque available in the direction of rotation is
            ``torque_limit * (1 - |psi| / motor_no_load_speed)`` (a current-controlled DC
            motor at its voltage limit); braking torque keeps the full limit. Evaluated at
            the start of every :meth:`MujocoPlant.advance`. 0 disables it (an ideal torque
            source, as in the paper). The default, 25 rad/s (5 m/s of wheel surface speed,
            five times the speed of the bundled references), bounds a wheel spinning on ice
            and with it MuJoCo's sliding-contact bounce; at 1 m/s it leaves 80 % of the limit.
        settle_time: time the robot is simulated at rest before ``t = 0`` to let the contacts
            reach equilibrium, s (see :class:`MujocoPlant`).
        wheel_armature: reflected rotor inertia of each wheel's motor, added to the wheel joint
            (MuJoCo ``armature``), kg m^2. 0 by default: the wheels are bare 0.2 kg discs
            (0.004 kg m^2 of spin inertia), as the paper's model has no drive train. A geared
            motor adds its rotor's inertia times the gear ratio squared (for example 2e-5
            kg m^2 through 30:1 is 0.018 kg m^2). It matters under a tire model: the wheel
            then sits on a compliant contact, and the encoder loop sees the wheel's own
            inertia at high frequency (see :class:`MujocoPlant`).
        tire: the wheels' tangential force law. ``"coulomb"``: MuJoCo's own elliptic-cone
            contact (almost no slip below the traction limit, free spin above it).
            ``"fiala"`` (:func:`wmr_mj.plants.tire.fiala`) or ``"magic_formula"``
            (:func:`wmr_mj.plants.tire.magic_formula`): the wheel contacts keep only their
            normal force (``condim`` 1) and the plant applies the tire model's force at each
            contact point every physics step (see :class:`MujocoPlant`). The ``tire_*``
            fields below are used only by these two.
        tire_slip_stiffness: longitudinal slip stiffness per unit normal load ``c_kappa``, N
            per N per unit slip ratio: the force is ``c_kappa F_z kappa`` at small slip.
            Default 15, the order of a passenger-car tyre's (Pacejka 2012, Chapter 4: about
            80 kN per unit slip at 4-5 kN); on dry ground (mu 0.9) the peak then comes at 17 %
            slip (Magic Formula) and full sliding at 18 % (Fiala).
        tire_cornering_stiffness: cornering stiffness per unit normal load ``c_alpha``, 1/rad:
            the lateral force is ``-c_alpha F_z alpha`` at small slip angle. Default 10/rad
            (0.17 per degree, the usual range of car tyres; Pacejka 2012, Chapter 1).
        tire_relaxation_x: longitudinal relaxation length ``sigma_x``, m: the slip the force
            sees lags the kinematic slip by the distance ``sigma_x`` rolled (Pacejka 2012,
            Chapter 7), and at a standstill the contact is a spring of stiffness ``c_kappa
            F_z / sigma_x``. Default 0.03 m (15 % of the wheel radius, the order of a small
            wheel's contact patch length): the patch deflects ``sigma_x`` times the peak slip
            at the peak, 5 mm on dry ground. Car tyres have 0.1-0.3 m on a 0.3 m radius.
            Shorter means stiffer: the plant refuses one whose spring (against the wheel's
            spin inertia, at twice the static load) would not span 2 pi / 0.7 physics steps.
        tire_relaxation_y: lateral relaxation length ``sigma_y``, m. Default 0.03 m: 8 mm of
            sideways deflection at the peak on dry ground (car tyres: about their radius).
        tire_damping_ratio: damping of the contact patch's deformation, as a fraction of the
            critical damping of its stiffness ``c F_z / sigma`` against the wheel's spin
            inertia (longitudinal) or half the robot's mass (lateral). It acts on the
            deformation's rate, so it vanishes in a steady state and changes no steady slip;
            it stops the contact spring ringing at low speed, where the relaxation term
            ``|V| / sigma`` no longer damps it. Default 1 (critical).
        mf_C_x, mf_E_x: the Magic Formula's longitudinal shape factor, in (1, 2), and
            curvature factor, < 1. Defaults 1.65 and 0.5: the widely reproduced Michelin MXV8
            parameter set of the 1989 Magic Formula (Pacejka 2012, Chapter 4), ``C_x = b0``
            and ``E_x = b6 F_z^2 + b7 F_z + b8`` at a vanishing load (``b8 = 0.486``; F_z in
            kN, and this robot's is 0.025 kN). A wheel spinning at full slip then keeps 74 %
            (mu 0.9) to 63 % (mu 0.4) of the peak force.
        mf_C_y, mf_E_y: lateral shape and curvature factors, from the same set: ``C_y = a0 =
            1.3`` and ``E_y = a6 F_z + a7 = -0.35`` at a vanishing load.

    """

    impratio: float = 100.0
    tolerance: float = 1e-10
    iterations: int = 100
    ls_iterations: int = 50
    noslip_iterations: int = 0
    integrator: str = "implicitfast"
    contact_timeconst: float = 0.02
    friction_timeconst: float = 0.05
    motor_no_load_speed: float = 25.0
    settle_time: float = 0.2
    wheel_armature: float = 0.0
    tire: str = "coulomb"
    tire_slip_stiffness: float = 15.0
    tire_cornering_stiffness: float = 10.0
    tire_relaxation_x: float = 0.03
    tire_relaxation_y: float = 0.03
    tire_damping_ratio: float = 1.0
    mf_C_x: float = 1.65
    mf_E_x: float = 0.5
    mf_C_y: float = 1.3
    mf_E_y: float = -0.35

    def ignored(self) -> dict[str, str]:
        """The keys these settings do not use, each with the setting that leaves it out."""
        law = TIRE_MODELS[self.tire]
        used = () if law is None else ("tire_", *law.PARAMS)  # the patch's, and the law's
        why = f"plant.mujoco.tire = {self.tire!r}"
        return {
            f.name: why
            for f in dataclasses.fields(self)
            if f.name.startswith(("tire_", "mf_")) and not f.name.startswith(used)
        }

    def __post_init__(self) -> None:
        require(
            math.isfinite(self.impratio) and self.impratio >= 1,
            "impratio",
            "a number >= 1",
            self.impratio,
        )
        require(
            math.isfinite(self.tolerance) and self.tolerance >= 0,
            "tolerance",
            "a number >= 0",
            self.tolerance,
        )
        top = MAX_SOLVER_ITERATIONS
        for key, least in (("iterations", 1), ("ls_iterations", 1), ("noslip_iterations", 0)):
            value = getattr(self, key)
            ok = _is_int(value) and least <= value <= top
            require(ok, key, f"an integer in {least}..{top}", value)
        require(
            self.integrator in INTEGRATORS,
            "integrator",
            f"one of {', '.join(INTEGRATORS)}",
            self.integrator,
        )
        for key in ("contact_timeconst", "friction_timeconst"):
            value = getattr(self, key)
            require(math.isfinite(value) and value > 0, key, "a time > 0 (s)", value)
        require(
            math.isfinite(self.motor_no_load_speed) and self.motor_no_load_speed >= 0,
            "motor_no_load_speed",
            "a speed >= 0 (rad/s; 0 = ideal torque source)",
            self.motor_no_load_speed,
        )
        require(
            math.isfinite(self.settle_time) and self.settle_time >= 0,
            "settle_time",
            "a time >= 0 (s)",
            self.settle_time,
        )
        require(
            math.isfinite(self.wheel_armature) and self.wheel_armature >= 0,
            "wheel_armature",
            "an inertia >= 0 (kg m^2)",
            self.wheel_armature,
        )
        require(self.tire in TIRE_MODELS, "tire", f"one of {', '.join(TIRE_MODELS)}", self.tire)
        for key in (
            "tire_slip_stiffness",
            "tire_cornering_stiffness",
            "tire_relaxation_x",
            "tire_relaxation_y",
        ):
            value = getattr(self, key)
            require(math.isfinite(value) and value > 0, key, "a number > 0", value)
        require(
            math.isfinite(self.tire_damping_ratio) and self.tire_damping_ratio >= 0,
            "tire_damping_ratio",
            "a number >= 0",
            self.tire_damping_ratio,
        )
        for key in ("mf_C_x", "mf_C_y"):
            value = getattr(self, key)
            require(
                math.isfinite(value) and 1 < value < 2,
                key,
                "a shape factor in (1, 2) (a curve with a peak)",
                value,
            )
        for key in ("mf_E_x", "mf_E_y"):
            value = getattr(self, key)
            require(math.isfinite(value) and value < 1, key, "a curvature factor < 1", value)
