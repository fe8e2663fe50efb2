"""ROS 2 messages of a run: the topics, their types, frames and the project's own definitions.

:data:`TOPICS` maps every topic to its type; :func:`period_messages` builds one control
period's messages from the trace, :func:`path_message` the reference path (docs/ros.md).
Messages are instances of the ``rosbags`` typestore's classes (:func:`typestore`), ready for
its CDR serializer; :mod:`wmr_mj.sim.bag` writes them.

``/odom`` is the pose and velocity the controller read (:func:`measured_pose`): the trace
keeps the truth, and the pose sensor's readings are its noise, hold and latency applied to
that truth, replayed here with the run's own seeded sensor model. ``/wheel_odom`` is wheel
odometry as a ROS diff-drive controller publishes it (:func:`wheel_odometry`): the nominal
robot's kinematics on the encoder rates, integrated (rectangle rule) from the true initial
pose; under slip and skid it drifts from ``/ground_truth/odom``, as a real robot's does.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import TYPE_CHECKING, Any

import numpy as np

if TYPE_CHECKING:
    from .trace import Run

FRAME, CHILD, TRUE_CHILD = "odom", "base_link", "ground_truth/base_link"
"""The odometry frame (the world frame, z up), the robot's body frame, and the frame ``/tf``
gives the true body pose in."""

WHEELS = ("wheel_L", "wheel_R")
"""Joint names of the wheels (as in the MJCF robot), in every per-wheel array."""

MSG_DEFS: dict[str, str] = {
    "wmr_mj_msgs/msg/WheelTruth": """\
# Ground truth under each wheel, in the order of name (wheel_L, wheel_R).
std_msgs/Header header
string[] name
float64[] slip                 # true slip degree (r psi - v_hub) / (r psi), 1
float64[] friction             # friction coefficient under the wheel, 1
float64[] normal_force         # normal load, N
bool[] contact                 # the wheel touches the ground
float64[] longitudinal_force   # ground force along the wheel's heading, N
float64[] lateral_force        # ground force across it (leftward), N
float64[] slip_angle           # atan(V_y / |V_x|) of the hub, rad
""",
    "wmr_mj_msgs/msg/TrackingError": """\
# The true tracking error: the reference pose's offset in the robot's body frame.
std_msgs/Header header
float64 x       # forward, m
float64 y       # leftward, m
float64 theta   # reference heading minus heading, wrapped to (-pi, pi], rad
""",
    "wmr_mj_msgs/msg/ControllerState": """\
# The controller's internals; NaN where a controller has none.
std_msgs/Header header
float64 v_c                   # velocity the kinematic law commands, m/s
float64 omega_c               # yaw rate the kinematic law commands, rad/s
float64 slip_left_estimate    # estimated slip degree, 1
float64 slip_right_estimate   # estimated slip degree, 1
float64 disturbance_v         # the observer's force disturbance estimate, N
float64 disturbance_omega     # the observer's moment disturbance estimate, N m
float64 mass_estimate         # the adaptive law's mass, kg
float64 inertia_estimate      # the adaptive law's yaw inertia, kg m^2
""",
}
"""The project's own message definitions, shipped in the bag's schemas."""

TOPICS: dict[str, str] = {
    "/odom": "nav_msgs/msg/Odometry",
    "/wheel_odom": "nav_msgs/msg/Odometry",
    "/ground_truth/odom": "nav_msgs/msg/Odometry",
    "/joint_states": "sensor_msgs/msg/JointState",
    "/tf": "tf2_msgs/msg/TFMessage",
    "/reference/path": "nav_msgs/msg/Path",
    "/reference/pose": "geometry_msgs/msg/PoseStamped",
    "/reference/twist": "geometry_msgs/msg/TwistStamped",
    "/ground_truth/wheels": "wmr_mj_msgs/msg/WheelTruth",
    "/ground_truth/tracking_error": "wmr_mj_msgs/msg/TrackingError",
    "/controller/state": "wmr_mj_msgs/msg/ControllerState",
}
"""Topic -> message type of every bag, in the order written (docs/ros.md)."""


def typestore() -> Any:
    """A ROS 2 Jazzy typestore with the project's messages (:data:`MSG_DEFS`) registered."""
    from rosbags.typesys import Stores, get_types_from_msg, get_typestore

    store = get_typestore(Stores.ROS2_JAZZY)
    for name, text in MSG_DEFS.items():
        store.register(get_types_from_msg(text, name))
    return store


def _integrate(rate: np.ndarray, dt: float) -> np.ndarray:
    """Rectangle rule from 0: sample ``k`` is ``dt * sum(rate[:k])``."""
    out = np.zeros_like(rate)
    np.cumsum(rate[:-1] * dt, out=out[1:])
    return out


def wheel_odometry(run: Run) -> dict[str, np.ndarray]:
    """The pose and velocities wheel odometry gives from the encoder rates the controller read.

    Returns:
        ``x``, ``y`` (m), ``theta`` (rad), ``v`` (m/s), ``omega`` (rad/s), ``phi_L``,
        ``phi_R`` (wheel angles from 0, rad): arrays of the trace's length.
    """
    tr, robot = run.trace, run.scenario.robot
    dt = run.scenario.plant.control_dt
    psi_L, psi_R = tr["psi_L"], tr["psi_R"]
    v = robot.r * (psi_L + psi_R) / 2.0
    omega = robot.r * (psi_R - psi_L) / (2.0 * robot.b)
    theta = tr["theta"][0] + _integrate(omega, dt)
    x = tr["x"][0] + _integrate(v * np.cos(theta), dt)
    y = tr["y"][0] + _integrate(v * np.sin(theta), dt)
    phi_L, phi_R = _integrate(psi_L, dt), _integrate(psi_R, dt)
    return {"x": x, "y": y, "theta": theta, "v": v, "omega": omega, "phi_L": phi_L, "phi_R": phi_R}


def measured_pose(run: Run) -> dict[str, np.ndarray]:
    """The pose sensor's readings the controller read, replayed over the run's true motion.

    The plant's ideal reading is the true pose and world velocity;
    :class:`wmr_mj.sensors.Sensors` (the run's options and seed, read once a period from the
    first, as the loop does) adds its noise, hold and latency. The encoders are the trace's
    own ``psi_*``.

    Returns:
        ``x``, ``y`` (m), ``theta`` (rad), the velocity in the body frame ``v`` (forward)
        and ``skid`` (leftward) (m/s) and the gyro's ``yaw_rate`` (rad/s), arrays of the
        trace's length.
    """
    from ..sensors import Sensors
    from ..types import BatchMeasurement

    tr, sc = run.trace, run.scenario
    theta = tr["theta"]
    c, s = np.cos(theta), np.sin(theta)
    xdot, ydot = tr["v"] * c - tr["skid_u"] * s, tr["v"] * s + tr["skid_u"] * c
    cols = [tr["x"], tr["y"], theta, xdot, ydot, tr["omega"]]
    if not sc.sensors.ideal:
        sensors, none = Sensors([sc.sensors], sc.plant.control_dt, [sc.seed]), np.zeros(1)
        read = []
        for k, t in enumerate(tr["t"].tolist()):
            x, y, th, xdot, ydot, yaw_rate = (col[k : k + 1] for col in cols)
            # the encoders' part is not replayed (the trace has their readings): zeros
            ideal = BatchMeasurement(t, x, y, th, xdot, ydot, yaw_rate, none, none, none, none)
            m = sensors.read(ideal)
            read.append((m.x[0], m.y[0], m.theta[0], m.xdot[0], m.ydot[0], m.yaw_rate[0]))
        cols = list(np.array(read, dtype=np.float64).reshape(-1, 6).T)
    x, y, th, xdot, ydot, yaw_rate = cols
    c, s = np.cos(th), np.sin(th)
    v, skid = xdot * c + ydot * s, -xdot * s + ydot * c
    return {"x": x, "y": y, "theta": th, "v": v, "skid": skid, "yaw_rate": yaw_rate}


class Messages:
    """Builds messages from a typestore's classes (see :func:`typestore`)."""

    def __init__(self, store: Any) -> None:
        T = store.types
        self.T = T
        self.zeros = np.zeros(36)  # covariances: not estimated, so all zero

    def header(self, ns: int, frame: str = FRAME) -> Any:
        """A ``std_msgs/Header`` stamped ``ns`` (ns of simulation time) in ``frame``."""
        T = self.T
        stamp = T["builtin_interfaces/msg/Time"](sec=ns // 10**9, nanosec=ns % 10**9)
        return T["std_msgs/msg/Header"](stamp=stamp, frame_id=frame)

    def pose(self, x: float, y: float, theta: float) -> Any:
        """A planar pose as a ``geometry_msgs/Pose``: x, y (m) on z = 0, heading theta (rad)."""
        T = self.T
        q = T["geometry_msgs/msg/Quaternion"](
            x=0.0, y=0.0, z=math.sin(theta / 2.0), w=math.cos(theta / 2.0)
        )
        return T["geometry_msgs/msg/Pose"](
            position=T["geometry_msgs/msg/Point"](x=x, y=y, z=0.0), orientation=q
        )

    def twist(self, vx: float, vy: float, wz: float) -> Any:
        """A ``geometry_msgs/Twist``: vx, vy (m/s) in the plane, wz (rad/s) about z."""
        V = self.T["geometry_msgs/msg/Vector3"]
        return self.T["geometry_msgs/msg/Twist"](
            linear=V(x=vx, y=vy, z=0.0), angular=V(x=0.0, y=0.0, z=wz)
        )

    def odometry(self, header: Any, pose: Any, twist: Any) -> Any:
        """A ``nav_msgs/Odometry`` of ``base_link`` (covariances zero: not estimated)."""
        T = self.T
        return T["nav_msgs/msg/Odometry"](
            header=header,
            child_frame_id=CHILD,
            pose=T["geometry_msgs/msg/PoseWithCovariance"](pose=pose, covariance=self.zeros),
            twist=T["geometry_msgs/msg/TwistWithCovariance"](twist=twist, covariance=self.zeros),
        )

    def transform(self, header: Any, child: str, pose: Any) -> Any:
        """A ``geometry_msgs/TransformStamped`` from the header's frame to ``child`` at ``pose``."""
        T = self.T
        p = pose.position
        return T["geometry_msgs/msg/TransformStamped"](
            header=header,
            child_frame_id=child,
            transform=T["geometry_msgs/msg/Transform"](
                translation=T["geometry_msgs/msg/Vector3"](x=p.x, y=p.y, z=p.z),
                rotation=pose.orientation,
            ),
        )


def period_messages(run: Run, m: Messages) -> Callable[[int], dict[str, Any]]:
    """Period ``k`` -> topic -> message, for every topic but ``/reference/path``."""
    T = m.T
    tr = {c: a.tolist() for c, a in run.trace.items()}  # floats: 10x faster to index
    odo = {c: a.tolist() for c, a in wheel_odometry(run).items()}
    seen = {c: a.tolist() for c, a in measured_pose(run).items()}
    f64 = np.float64
    names = list(WHEELS)

    def messages(k: int) -> dict[str, Any]:
        ns = round(tr["t"][k] * 1e9)
        h = m.header(ns)
        seen_pose = m.pose(seen["x"][k], seen["y"][k], seen["theta"][k])
        true_pose = m.pose(tr["x"][k], tr["y"][k], tr["theta"][k])

        def pair(c: str) -> np.ndarray:
            return np.array([tr[c + "_L"][k], tr[c + "_R"][k]], f64)

        return {
            "/odom": m.odometry(
                h, seen_pose, m.twist(seen["v"][k], seen["skid"][k], seen["yaw_rate"][k])
            ),
            "/wheel_odom": m.odometry(
                h,
                m.pose(odo["x"][k], odo["y"][k], odo["theta"][k]),
                m.twist(odo["v"][k], 0.0, odo["omega"][k]),
            ),
            "/ground_truth/odom": m.odometry(
                h, true_pose, m.twist(tr["v"][k], tr["skid_u"][k], tr["omega"][k])
            ),
            "/joint_states": T["sensor_msgs/msg/JointState"](
                header=m.header(ns, ""),
                name=names,
                position=np.array([odo["phi_L"][k], odo["phi_R"][k]], f64),
                velocity=pair("psi"),
                effort=pair("tau"),
            ),
            "/tf": T["tf2_msgs/msg/TFMessage"](
                transforms=[m.transform(h, CHILD, seen_pose), m.transform(h, TRUE_CHILD, true_pose)]
            ),
            "/reference/pose": T["geometry_msgs/msg/PoseStamped"](
                header=h, pose=m.pose(tr["x_r"][k], tr["y_r"][k], tr["theta_r"][k])
            ),
            "/reference/twist": T["geometry_msgs/msg/TwistStamped"](
                header=m.header(ns, CHILD), twist=m.twist(tr["v_r"][k], 0.0, tr["omega_r"][k])
            ),
            "/ground_truth/wheels": T["wmr_mj_msgs/msg/WheelTruth"](
                header=h,
                name=names,
                slip=pair("slip"),
                friction=pair("mu"),
                normal_force=pair("normal"),
                contact=pair("contact") != 0.0,
                longitudinal_force=pair("Fx"),
                lateral_force=pair("Fy"),
                slip_angle=pair("slip_angle"),
            ),
            "/ground_truth/tracking_error": T["wmr_mj_msgs/msg/TrackingError"](
                header=m.header(ns, CHILD), x=tr["e_x"][k], y=tr["e_y"][k], theta=tr["e_theta"][k]
            ),
            "/controller/state": T["wmr_mj_msgs/msg/ControllerState"](
                header=h,
                v_c=tr["v_c"][k],
                omega_c=tr["omega_c"][k],
                slip_left_estimate=tr["slip_L_hat"][k],
                slip_right_estimate=tr["slip_R_hat"][k],
                disturbance_v=tr["d_hat_v"][k],
                disturbance_omega=tr["d_hat_omega"][k],
                mass_estimate=tr["m_hat"][k],
                inertia_estimate=tr["I_hat"][k],
            ),
        }

    return messages


def path_message(run: Run, m: Messages) -> Any:
    """The whole reference path, once, stamped 0."""
    tr = run.trace
    h = m.header(0)
    poses = [
        m.T["geometry_msgs/msg/PoseStamped"](header=m.header(round(t * 1e9)), pose=m.pose(x, y, th))
        for t, x, y, th in zip(
            tr["t"].tolist(),
            tr["x_r"].tolist(),
            tr["y_r"].tolist(),
            tr["theta_r"].tolist(),
            strict=True,
        )
    ]
    return m.T["nav_msgs/msg/Path"](header=h, poses=poses)
