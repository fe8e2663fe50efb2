"""Data passed between the parts of the loop, and the plant and controller protocols.

Robot parameters, poses, measurements, truth and reference samples. The three records a
lone run builds every control period (:class:`Measurement`, :class:`Truth`,
:class:`RefSample`) are named tuples: as immutable as a frozen dataclass and built in 0.5 us
instead of 3-6 us (a frozen dataclass sets each field through ``object.__setattr__``).

Conventions (see ``docs`` and the paper notes): world frame x, y in metres, heading
``theta`` in radians counter-clockwise from +x; the robot's forward axis is its body +x,
the left wheel sits at body +y (``+b``), the right wheel at ``-b``. Positive ``omega`` turns
left. Wheel quantities always carry ``_L`` / ``_R``; the paper's right-first vector order is
used only inside :mod:`wmr_mj.kinematics`.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import (
    TYPE_CHECKING,
    Annotated,
    Any,
    Generic,
    NamedTuple,
    Protocol,
    TypeVar,
    get_type_hints,
)

import numpy as np

from .errors import require


@dataclass(frozen=True)
class RobotParams:
    """Physical robot, as the plant builds it and as a controller nominally knows it.

    Attributes:
        r: wheel radius, m.
        b: half the wheel separation (track = 2b), m.
        m: total mass (chassis and wheels), kg.
        I: total yaw inertia about the vertical axis through the centre of mass, kg m^2.
        torque_limit: symmetric wheel torque limit, N m (actuators saturate there). The
            default 3 N m lies below the dry-ground traction limit of the MuJoCo robot
            (about 3.4 N m at mu = 1, with the load the motors' reaction moves to a caster).
    """

    r: float = 0.2
    b: float = 0.45
    m: float = 5.0
    I: float = 4.0  # noqa: E741  (the paper's symbol for the yaw inertia)
    torque_limit: float = 3.0

    def __post_init__(self) -> None:
        for key in ("r", "b", "m", "I", "torque_limit"):
            value = getattr(self, key)
            require(value > 0, key, "a number > 0", value)


@dataclass(frozen=True)
class Pose:
    """A planar pose: position of the axle centre and heading.

    Attributes:
        x, y: position of the axle centre, m.
        theta: heading, rad.
    """

    x: float = 0.0
    y: float = 0.0
    theta: float = 0.0


class Measurement(NamedTuple):
    """What a controller may read, at time ``t`` (s).

    Attributes:
        t: time of the sample, s.
        x, y, theta: measured pose of the axle centre, m and rad.
        xdot, ydot: measured world-frame velocity of the axle centre, m/s (pose-rate sensor).
        yaw_rate: gyro yaw rate, rad/s.
        phi_L, phi_R: encoder wheel angles, rad.
        psi_L, psi_R: encoder wheel angular velocities, rad/s.
    """

    t: float
    x: float
    y: float
    theta: float
    xdot: float
    ydot: float
    yaw_rate: float
    phi_L: float
    phi_R: float
    psi_L: float
    psi_R: float


T = TypeVar("T")
"""A truth field's value: a float (``contact_*`` a bool) for one member, a (B,) array, or a
(periods, B) block."""


class Truth(NamedTuple, Generic[T]):
    """Ground truth for the trace only; a controller never sees it.

    This class is the one declaration of the truth: each field, in its order, is a trace
    channel of the same name with the unit it is annotated with (:data:`TRUTH_UNITS`), for a
    lone member (``Truth[float]``) and a batch (:data:`BatchTruth`) alike. A new field is a
    line here and its computation in each plant.

    Attributes:
        x, y, theta: true pose of the axle centre, m and rad.
        v: true forward velocity of the axle centre along the heading, m/s.
        omega: true yaw rate, rad/s.
        skid_u: true lateral velocity of the axle centre (body +y positive), m/s.
        slip_L, slip_R: true slip degree, eq. (9): ``(r psi - v'_hub) / (r psi)``, guarded
            where the wheel barely turns and clipped to [-1, 1] (see the plant's docs).
        mu_L, mu_R: friction coefficient under each wheel.
        normal_L, normal_R: normal load on each wheel, N (0 when airborne).
        contact_L, contact_R: whether each wheel touches the ground (a batch: 1.0 / 0.0).
        Fx_L, Fx_R, Fy_L, Fy_R: tangential force of the ground on each wheel along (``Fx``,
            forward) and across (``Fy``, left) the wheel's heading, N; 0 where a plant does
            not model it (the ideal plant). See the plant's ``truth`` for how it is sampled.
        slip_angle_L, slip_angle_R: slip angle of each hub, ``atan(V_y / |V_x|)`` with the
            hub's ground velocity along and across the heading, rad; 0 where not modelled.
    """

    x: Annotated[T, "m"]
    y: Annotated[T, "m"]
    theta: Annotated[T, "rad"]
    v: Annotated[T, "m/s"]
    omega: Annotated[T, "rad/s"]
    skid_u: Annotated[T, "m/s"]
    slip_L: Annotated[T, "1"]
    slip_R: Annotated[T, "1"]
    mu_L: Annotated[T, "1"]
    mu_R: Annotated[T, "1"]
    normal_L: Annotated[T, "N"]
    normal_R: Annotated[T, "N"]
    contact_L: Annotated[T, "1"]
    contact_R: Annotated[T, "1"]
    Fx_L: Annotated[T, "N"]
    Fx_R: Annotated[T, "N"]
    Fy_L: Annotated[T, "N"]
    Fy_R: Annotated[T, "N"]
    slip_angle_L: Annotated[T, "rad"]
    slip_angle_R: Annotated[T, "rad"]


TRUTH_UNITS: dict[str, str] = {
    name: hint.__metadata__[0] for name, hint in get_type_hints(Truth, include_extras=True).items()
}
"""Each truth field (a trace channel) -> its SI unit (``"1"``: a ratio, a friction
coefficient, a 1.0 / 0.0 flag), in the fields' order."""


class RefSample(NamedTuple):
    """The reference of eq. (8) at time ``t``: pose, velocities and their time derivatives.

    Attributes:
        t: s.
        x_r, y_r, theta_r: reference pose, m and rad.
        v_r, omega_r: reference forward velocity (m/s) and yaw rate (rad/s).
        dv_r, domega_r: their time derivatives, m/s^2 and rad/s^2.
    """

    t: float
    x_r: float
    y_r: float
    theta_r: float
    v_r: float
    omega_r: float
    dv_r: float
    domega_r: float


INTERNALS: dict[str, str] = {
    "v_c": "m/s",
    "omega_c": "rad/s",
    "slip_L_hat": "1",
    "slip_R_hat": "1",
    "d_hat_v": "N",
    "d_hat_omega": "N m",
    "m_hat": "kg",
    "I_hat": "kg m^2",
}
"""The common controller internals, recorded in every trace (NaN for a controller that has
none), name -> SI unit: the kinematic law's commands (15), the slip estimates, the observer's
disturbance estimates (22) and the adaptive law's mass and inertia (20). A controller declares
what it adds when it registers (:func:`wmr_mj.register_controller`)."""

INTERNAL_CHANNELS: tuple[str, ...] = tuple(INTERNALS)
"""The names of :data:`INTERNALS`, in the trace's order."""


# --------------------------------------------------------------------------- batches
#
# The batched loop runs B members (robots) together: every field below but ``t`` is a float64
# array of shape (B,), member i in row i, with the meaning and unit of the scalar class of the
# same name. A member's numbers must not depend on the batch it runs in (docs/architecture.md).


@dataclass(frozen=True, slots=True)
class BatchMeasurement:
    """:class:`Measurement` of B members at one time ``t`` (s); each other field is (B,)."""

    t: float
    x: np.ndarray
    y: np.ndarray
    theta: np.ndarray
    xdot: np.ndarray
    ydot: np.ndarray
    yaw_rate: np.ndarray
    phi_L: np.ndarray
    phi_R: np.ndarray
    psi_L: np.ndarray
    psi_R: np.ndarray


if TYPE_CHECKING:
    BatchTruth = Truth[np.ndarray]
else:
    BatchTruth = Truth
"""A :class:`Truth` of B members: each field (B,), ``contact_*`` as 1.0 / 0.0."""


@dataclass(frozen=True, slots=True)
class BatchRef:
    """:class:`RefSample` of B members at one time ``t`` (s); each other field is (B,)."""

    t: float
    x_r: np.ndarray
    y_r: np.ndarray
    theta_r: np.ndarray
    v_r: np.ndarray
    omega_r: np.ndarray
    dv_r: np.ndarray
    domega_r: np.ndarray


class Plant(Protocol):
    """B simulated robots of one model structure (same kind, physics and control step).

    Every per-member value in and out is a (B,) array, or a float for a plant of one member
    on floats (a lone robot: :class:`~wmr_mj.plants.mujoco.MujocoPlant`,
    :class:`~wmr_mj.plants.ideal.IdealPlant`), which gives the bits a batch gives its member.
    Members may differ in robot mass and inertia, initial pose, friction field and tyre
    parameters. A member that stopped (diverged, or its run ended) is left out of ``advance``
    by ``active`` and its state stays as it was.
    """

    @property
    def size(self) -> int:
        """B, the number of members."""
        ...

    @property
    def physics_steps(self) -> Any:
        """Physics steps each member has taken so far: (B,) int64, or an int."""
        ...

    def apply(self, tau_L: Any, tau_R: Any) -> None:
        """Command wheel torques, N m a member, for the next ``advance``; saturates."""
        ...

    def advance(self, dt: float, active: Any) -> None:
        """Integrate one control period ``dt`` (s) for the members where ``active`` is true.

        ``active`` is a (B,) bool array, or a bool for a plant on floats.
        """
        ...

    def measure(self) -> Any:
        """Ideal sensor readings now: a :class:`BatchMeasurement` or a :class:`Measurement`."""
        ...

    def truth(self) -> Truth[Any]:
        """Ground truth of every member now."""
        ...

    def problems(self) -> dict[int, str]:
        """Members that must stop now (non-finite state, solver warning), with the reason."""
        ...


class BatchController(Protocol):
    """A tracking controller for B members at once, called once per control period.

    Built by its registered factory from one parameter object and one nominal robot per member
    (gains may differ between members). ``internals`` maps names of :data:`INTERNAL_CHANNELS`
    (a subset is fine) and of the channels it declared to (B,) arrays after the last ``step``
    (floats for one member); the trace records them, NaN where a controller has none. A
    controller built for one member is handed the scalar :class:`Measurement` and
    :class:`RefSample` (floats) and returns floats: the same laws written with
    :mod:`wmr_mj.ops` run on both, with the same bits.
    """

    internals: dict[str, Any]

    def reset(self, meas: BatchMeasurement | Measurement, ref: BatchRef | RefSample) -> None:
        """Set every member's state for a run starting at ``meas.t``."""
        ...

    def step(
        self, meas: BatchMeasurement | Measurement, ref: BatchRef | RefSample
    ) -> tuple[Any, Any]:
        """Return ``(tau_L, tau_R)``, (B,) N m each (floats for one member), saturated."""
        ...
