"""A run as a ROS 2 bag: standard messages on conventional topics, in MCAP storage.

``PATH.mcap`` is one MCAP file; a ``PATH`` without a suffix is a rosbag2 folder
(``metadata.yaml`` beside ``PATH/PATH.mcap``). Either opens in Foxglove, ``ros2 bag`` and
any MCAP reader; docs/ros.md lists the topics, types, frames and units. One message a topic
a control period (``/reference/path`` once, at 0), log time and header stamp the simulation
time from 0 in nanoseconds.

The trace holds the encoder rates the controller read, not the pose sensor's readings, so
``/odom`` is wheel odometry as a ROS diff-drive controller publishes it: the nominal robot's
kinematics on the encoder rates, integrated (rectangle rule) from the true initial pose.
Under slip and skid it drifts from ``/ground_truth/odom``, as a real robot's odometry does.

Written with ``rosbags`` (the ``ros`` extra): its typestore ships the ROS 2 (Jazzy) message
definitions and registers the project's own; building and serializing an Odometry message
takes about 26 us with it against about 80 us with ``mcap-ros2-support``'s dynamic encoder;
and it writes rosbag2 folders with ``metadata.yaml`` as well as the MCAP file, zstd-compressed by
chunk (an Odometry a period of a 20 s run: 0.28 MB against 7.7 MB uncompressed).
"""

from __future__ import annotations

import math
import os
import tempfile
from collections.abc import Callable, Mapping
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from ..atomic import TEMP_PREFIX, TEMP_SUFFIX, atomic_path, resolved
from ..errors import InputError, OutputError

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


def require_ros(flag: str) -> None:
    """Raise :class:`InputError` naming ``flag`` unless ``rosbags`` is installed."""
    try:
        import rosbags.rosbag2  # noqa: F401
    except ImportError:
        raise InputError(
            f"{flag}: needs rosbags; install the ros extra (pip install 'wmr_mj[ros]')"
        ) from None


def bag_kind(label: str, path: str | os.PathLike[str]) -> str:
    """``"mcap"`` for a ``.mcap`` file, ``"folder"`` for a path without a suffix.

    Raises:
        InputError: another suffix, naming ``label``.
    """
    text = os.fspath(path)
    suffix = Path(text).suffix.lower()
    if suffix == ".mcap":
        return "mcap"
    if not suffix or text.endswith(("/", os.sep)):
        return "folder"
    raise InputError(
        f"{label} {text}: unknown suffix {suffix!r}; expected PATH.mcap, or a folder PATH "
        "(no suffix) for a rosbag2 bag"
    )


def check_bag_folder(label: str, path: str | os.PathLike[str]) -> None:
    """A rosbag2 folder target: new, empty, or a bag (``metadata.yaml``) to be replaced.

    Raises:
        InputError: a file, or a folder with other contents, naming ``label``.
    """
    text = os.fspath(path)
    real = resolved(text)
    if os.path.lexists(real) and not real.is_dir():
        raise InputError(f"{label} {text}: is a file; expected a folder for a rosbag2 bag")
    if real.is_dir() and any(real.iterdir()) and not (real / "metadata.yaml").is_file():
        raise InputError(
            f"{label} {text}: a folder that is not a rosbag2 bag (no metadata.yaml); "
            "expected a new path, an empty folder or a bag to replace"
        )


def _typestore() -> Any:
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


class _Messages:
    """Builds the messages of one run from the typestore's classes."""

    def __init__(self, store: Any) -> None:
        T = store.types
        self.T = T
        self.zeros = np.zeros(36)  # covariance unknown: all zero (REP 105 leaves it to users)

    def header(self, ns: int, frame: str = FRAME) -> Any:
        T = self.T
        stamp = T["builtin_interfaces/msg/Time"](sec=ns // 10**9, nanosec=ns % 10**9)
        return T["std_msgs/msg/Header"](stamp=stamp, frame_id=frame)

    def pose(self, x: float, y: float, theta: float) -> Any:
        T = self.T
        q = T["geometry_msgs/msg/Quaternion"](
            x=0.0, y=0.0, z=math.sin(theta / 2.0), w=math.cos(theta / 2.0)
        )
        return T["geometry_msgs/msg/Pose"](
            position=T["geometry_msgs/msg/Point"](x=x, y=y, z=0.0), orientation=q
        )

    def twist(self, vx: float, vy: float, wz: float) -> Any:
        V = self.T["geometry_msgs/msg/Vector3"]
        return self.T["geometry_msgs/msg/Twist"](
            linear=V(x=vx, y=vy, z=0.0), angular=V(x=0.0, y=0.0, z=wz)
        )

    def odometry(self, header: Any, pose: Any, twist: Any) -> Any:
        T = self.T
        return T["nav_msgs/msg/Odometry"](
            header=header,
            child_frame_id=CHILD,
            pose=T["geometry_msgs/msg/PoseWithCovariance"](pose=pose, covariance=self.zeros),
            twist=T["geometry_msgs/msg/TwistWithCovariance"](twist=twist, covariance=self.zeros),
        )

    def transform(self, header: Any, child: str, pose: Any) -> Any:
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


def _period_messages(run: Run, m: _Messages) -> Callable[[int], dict[str, Any]]:
    """Period ``k`` -> topic -> message, for every topic but ``/reference/path``."""
    T = m.T
    tr = {c: a.tolist() for c, a in run.trace.items()}  # floats: 10x faster to index
    odo = {c: a.tolist() for c, a in wheel_odometry(run).items()}
    f64 = np.float64
    names = list(WHEELS)

    def messages(k: int) -> dict[str, Any]:
        ns = round(tr["t"][k] * 1e9)
        h = m.header(ns)
        odom_pose = m.pose(odo["x"][k], odo["y"][k], odo["theta"][k])
        true_pose = m.pose(tr["x"][k], tr["y"][k], tr["theta"][k])

        def pair(c: str) -> np.ndarray:
            return np.array([tr[c + "_L"][k], tr[c + "_R"][k]], f64)

        return {
            "/odom": m.odometry(h, odom_pose, m.twist(odo["v"][k], 0.0, odo["omega"][k])),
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
                transforms=[m.transform(h, CHILD, odom_pose), m.transform(h, TRUE_CHILD, true_pose)]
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


def _path_message(run: Run, m: _Messages) -> Any:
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


def _latched() -> Any:
    """QoS of a topic written once: transient local, so ``ros2 bag play`` latches it."""
    from rosbags.interfaces import (
        Qos,
        QosDurability,
        QosHistory,
        QosLiveliness,
        QosReliability,
        QosTime,
    )

    never = QosTime(0, 0)  # no deadline, lifespan or lease: the rmw's defaults
    return Qos(
        QosHistory.KEEP_LAST, 1, QosReliability.RELIABLE, QosDurability.TRANSIENT_LOCAL,
        never, never, QosLiveliness.AUTOMATIC, never, False,
    )  # fmt: skip


def _write_folder(folder: Path, run: Run) -> None:
    """Write ``run`` as a new rosbag2 folder (MCAP storage, zstd chunks) at ``folder``."""
    from rosbags.rosbag2 import CompressionFormat, CompressionMode, StoragePlugin, Writer

    store = _typestore()
    m = _Messages(store)
    writer = Writer(folder, version=Writer.VERSION_LATEST, storage_plugin=StoragePlugin.MCAP)
    writer.set_compression(CompressionMode.STORAGE, CompressionFormat.ZSTD)
    meta: Mapping[str, str] = {
        "scenario": run.scenario.name,
        "controller": run.controller,
        "member": str(run.scenario.member),
    }
    for key, value in meta.items():
        writer.set_custom_data(f"wmr_mj.{key}", value)
    serialize = store.serialize_cdr
    with writer:
        once = {"/reference/path": [_latched()]}
        conns = {
            t: writer.add_connection(t, kind, typestore=store, offered_qos_profiles=once.get(t, ()))
            for t, kind in TOPICS.items()
        }
        writer.write(
            conns["/reference/path"], 0, serialize(_path_message(run, m), TOPICS["/reference/path"])
        )
        messages = _period_messages(run, m)
        for k, t in enumerate(run.trace["t"].tolist()):
            ns = round(t * 1e9)
            for topic, msg in messages(k).items():
                writer.write(conns[topic], ns, serialize(msg, TOPICS[topic]))


def write_bag(path: str | Path, run: Run) -> None:
    """Write ``run`` to ``path`` atomically: a ``.mcap`` file, or a rosbag2 folder.

    A folder is built beside its target and renamed into place (an older bag there is
    replaced); a file goes through :func:`wmr_mj.atomic.atomic_path`.

    Raises:
        InputError: a suffix other than ``.mcap``; ``rosbags`` missing.
        OutputError: the bag cannot be written.
    """
    kind = bag_kind("bag", path)
    require_ros("bag")
    final = resolved(path)
    try:
        final.parent.mkdir(parents=True, exist_ok=True)
        stage = tempfile.TemporaryDirectory(
            prefix=TEMP_PREFIX, suffix=TEMP_SUFFIX, dir=final.parent
        )
    except OSError as exc:
        raise OutputError(f"{path}: cannot write there ({exc.strerror or exc})") from None
    with stage as where:
        folder = Path(where) / "new" / (final.stem if kind == "mcap" else final.name)
        try:
            _write_folder(folder, run)
            if kind == "mcap":
                with atomic_path(path) as tmp:
                    os.replace(folder / f"{folder.name}.mcap", tmp)
            else:
                if final.is_dir():  # an older bag (or an empty folder): out of the way first
                    os.replace(final, Path(where) / "old")
                os.replace(folder, final)
        except OSError as exc:
            raise OutputError(f"{path}: cannot write ({exc.strerror or exc})") from None
