"""What goes into a recording: the static scene and the time-varying columns of a run.

Static things (terrain, reference path, robot body, series styles) are logged once; the
time-varying ones are sent with ``send_columns`` on :data:`~wmr_mj.viz.layout.TIMELINE`
from sample ``start`` of a trace on. A whole file sends from 0; live streaming sends each new
block of the growing trace the same way (``start`` = the first sample not yet sent), so the
same function serves both. Entity paths: see :mod:`wmr_mj.viz.layout`.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from typing import TYPE_CHECKING

import numpy as np
import rerun as rr

from ..metrics import position_error
from ..plants.shapes import Disc
from .layout import PANELS, TIMELINE, RunSlot, series_path
from .style import GREY, PATH_RADIUS, Z_GROUND, Z_LINES, Z_PATCH0, Z_PATCH_STEP, mu_color, tint

if TYPE_CHECKING:
    from ..plants.terrain import Terrain
    from ..types import RobotParams

Trace = Mapping[str, np.ndarray]


def time_of(trace: Trace) -> np.ndarray:
    """The trace's time column ``t``, s, as float64."""
    return np.asarray(trace["t"], dtype=np.float64)


def time_index(t: np.ndarray) -> list[rr.TimeColumn]:
    """The ``sim_time`` index column of sample times ``t``, s."""
    return [rr.TimeColumn(TIMELINE, duration=t)]


def yaw_quaternions(angle: np.ndarray, axis: int) -> np.ndarray:
    """Quaternions ``(x, y, z, w)`` of rotations by ``angle`` (rad, shape (N,)) about ``axis``."""
    q = np.zeros((angle.shape[0], 4))
    q[:, axis] = np.sin(0.5 * angle)
    q[:, 3] = np.cos(0.5 * angle)
    return q


def wheel_angle(t: np.ndarray, rate: np.ndarray) -> np.ndarray:
    """Wheel angle, rad, by trapezoidal integration of ``rate`` (rad/s) over ``t`` (s)."""
    rate = np.nan_to_num(np.asarray(rate, dtype=np.float64))
    out = np.zeros_like(rate)
    if rate.size > 1:
        out[1:] = np.cumsum(0.5 * (rate[1:] + rate[:-1]) * np.diff(t))
    return out


# --------------------------------------------------------------------------- static


def log_world(rec: rr.RecordingStream, root: str) -> None:
    """Declare the world frame (right-handed, z up) at a scenario root, static."""
    rec.log(root or "/", rr.ViewCoordinates.RIGHT_HAND_Z_UP, static=True)


def log_terrain(
    rec: rr.RecordingStream, root: str, terrain: Terrain, extent: tuple[float, float, float, float]
) -> None:
    """Log the friction field as flat solid shapes coloured by ``mu`` and labelled, static.

    Args:
        rec: the recording.
        root: the scenario root.
        terrain: base ``mu`` and patches; strips are clipped to ``extent``.
        extent: ``(xmin, xmax, ymin, ymax)`` of the map, m.

    """
    xmin, xmax, ymin, ymax = extent
    rec.log(
        f"{root}/terrain/ground",
        rr.Boxes3D(
            mins=[(xmin, ymin, Z_GROUND - 0.0005)],
            sizes=[(xmax - xmin, ymax - ymin, 0.0005)],
            colors=[mu_color(terrain.mu)],
            labels=[f"ground mu={terrain.mu:g}"],
            fill_mode="solid",
            show_labels=False,
        ),
        static=True,
    )
    Vec = tuple[float, float, float]
    centers: list[Vec] = []
    halves: list[Vec] = []
    colors: list[tuple[int, int, int]] = []
    labels: list[str] = []
    c_centers: list[Vec] = []
    c_radii: list[float] = []
    c_colors: list[tuple[int, int, int]] = []
    c_labels: list[str] = []
    for i, p in enumerate(terrain.patches):
        z = Z_PATCH0 + i * Z_PATCH_STEP
        text = f"{p.label} mu={p.mu:g}" if p.label else f"mu={p.mu:g}"
        drawn = p.form.footprint((xmin, xmax, ymin, ymax))
        if isinstance(drawn, Disc):
            c_centers.append((drawn.cx, drawn.cy, z))
            c_radii.append(drawn.radius)
            c_colors.append(mu_color(p.mu))
            c_labels.append(text)
            continue
        x0, x1 = max(drawn.x_lo, xmin), min(drawn.x_hi, xmax)
        y0, y1 = max(drawn.y_lo, ymin), min(drawn.y_hi, ymax)
        if x1 <= x0 or y1 <= y0:
            continue
        centers.append((0.5 * (x0 + x1), 0.5 * (y0 + y1), z))
        halves.append((0.5 * (x1 - x0), 0.5 * (y1 - y0), 0.5 * Z_PATCH_STEP))
        colors.append(mu_color(p.mu))
        labels.append(text)
    if centers:
        rec.log(
            f"{root}/terrain/patches",
            rr.Boxes3D(
                centers=centers,
                half_sizes=halves,
                colors=colors,
                labels=labels,
                fill_mode="solid",
                show_labels=True,
            ),
            static=True,
        )
    if c_centers:
        rec.log(
            f"{root}/terrain/circles",
            rr.Cylinders3D(
                centers=c_centers,
                radii=c_radii,
                lengths=[Z_PATCH_STEP] * len(c_centers),
                colors=c_colors,
                labels=c_labels,
                fill_mode="solid",
                show_labels=True,
            ),
            static=True,
        )


def _points(x: np.ndarray, y: np.ndarray, z: float) -> np.ndarray:
    return np.column_stack([x, y, np.full(x.shape[0], z)])


def log_reference_path(rec: rr.RecordingStream, root: str, trace: Trace) -> None:
    """Log the reference path ``x_r, y_r`` (m) as one static line, and the target's style."""
    x, y = np.asarray(trace["x_r"], dtype=np.float64), np.asarray(trace["y_r"], dtype=np.float64)
    ok = np.isfinite(x) & np.isfinite(y)
    rec.log(
        f"{root}/reference/path",
        rr.LineStrips3D(
            [_points(x[ok], y[ok], Z_LINES)], colors=[(250, 250, 250)], radii=[0.5 * PATH_RADIUS]
        ),
        static=True,
    )
    rec.log(
        f"{root}/reference/target",
        rr.Points3D.from_fields(colors=[(255, 255, 255)], radii=[0.04]),
        static=True,
    )


def log_robot_params(
    rec: rr.RecordingStream, root: str, robot: RobotParams, t0: float, t1: float
) -> None:
    """Log the torque limits and the plant's mass and inertia as constant lines over [t0, t1] s."""
    values = {
        "tau_max": (robot.torque_limit, f"torque limit +{robot.torque_limit:g} N m"),
        "tau_min": (-robot.torque_limit, f"torque limit -{robot.torque_limit:g} N m"),
        "m": (robot.m, f"plant m = {robot.m:g} kg"),
        "I": (robot.I, f"plant I = {robot.I:g} kg m^2"),
    }
    t = np.array([t0, max(t1, t0)])
    for name, (value, text) in values.items():
        path = f"{root}/robot_params/{name}"
        rec.log(path, rr.SeriesLines(colors=[GREY], names=[text], widths=[1.0]), static=True)
        rec.send_columns(
            path, indexes=time_index(t), columns=rr.Scalars.columns(scalars=[value] * 2)
        )


def log_path(rec: rr.RecordingStream, slot: RunSlot, trace: Trace, every: int = 1) -> None:
    """Log the driven path ``x, y`` (m) of a run as one static line (every ``every``-th sample)."""
    x, y = np.asarray(trace["x"], dtype=np.float64), np.asarray(trace["y"], dtype=np.float64)
    if every > 1:  # keep the last point so a decimated path still ends at the robot
        keep = np.r_[np.arange(0, x.shape[0] - 1, every), x.shape[0] - 1]
        x, y = x[keep], y[keep]
    ok = np.isfinite(x) & np.isfinite(y)
    rec.log(
        f"{slot.prefix}/path",
        rr.LineStrips3D(
            [_points(x[ok], y[ok], Z_LINES + 0.001)], colors=[slot.color], radii=[PATH_RADIUS]
        ),
        static=True,
    )


def log_robot_body(rec: rr.RecordingStream, slot: RunSlot, robot: RobotParams) -> None:
    """Log the robot's static geometry below ``P/robot``: chassis, heading arrow, wheels.

    The robot frame sits at the axle centre, at wheel height ``r``; the wheels (children
    ``wheel_L``, ``wheel_R``, moved by :func:`send_pose`) at body ``y = +b`` and ``-b``.
    """
    r, b = robot.r, robot.b
    p = slot.prefix
    width = min(0.3 * b, 0.6 * r)
    chassis_half = (max(1.2 * r, 0.5 * b), b - 0.75 * width, 0.35 * r)
    rec.log(
        f"{p}/robot/chassis",
        rr.Boxes3D(
            half_sizes=[chassis_half],
            centers=[(0.0, 0.0, 0.1 * r)],
            colors=[slot.color],
            fill_mode="solid",
        ),
        static=True,
    )
    rec.log(
        f"{p}/robot/heading",
        rr.Arrows3D(
            origins=[(0.0, 0.0, 0.5 * r)],
            vectors=[(2.0 * chassis_half[0], 0.0, 0.0)],
            colors=[(255, 255, 255)],
            radii=[0.02],
        ),
        static=True,
    )
    # Cylinders point along +z; turn them about x so that their axis is the body y axis.
    to_y = (-math.sqrt(0.5), 0.0, 0.0, math.sqrt(0.5))
    for side in ("L", "R"):
        wheel = f"{p}/robot/wheel_{side}"
        rec.log(
            wheel,
            rr.Cylinders3D(
                lengths=[width],
                radii=[r],
                quaternions=[to_y],
                colors=[(40, 40, 40)],
                fill_mode="solid",
            ),
            static=True,
        )
        rec.log(
            f"{wheel}/spoke",
            rr.Boxes3D(
                centers=[(0.0, 0.0, 0.5 * r)],
                half_sizes=[(0.08 * r, 0.55 * width, 0.5 * r)],
                colors=[tint(slot.color, 1)],
                fill_mode="solid",
            ),
            static=True,
        )


# --------------------------------------------------------------------------- columns


def send_target(rec: rr.RecordingStream, root: str, trace: Trace, start: int = 0) -> None:
    """Send the moving reference point ``x_r, y_r`` (m) from sample ``start`` on."""
    t = time_of(trace)[start:]
    x = np.asarray(trace["x_r"], dtype=np.float64)[start:]
    y = np.asarray(trace["y_r"], dtype=np.float64)[start:]
    ok = np.isfinite(x) & np.isfinite(y) & np.isfinite(t)
    if ok.any():
        rec.send_columns(
            f"{root}/reference/target",
            indexes=time_index(t[ok]),
            columns=rr.Points3D.columns(positions=_points(x[ok], y[ok], Z_LINES)),
        )


def send_pose(
    rec: rr.RecordingStream, slot: RunSlot, trace: Trace, robot: RobotParams, start: int = 0
) -> None:
    """Send the robot's pose and wheel turns (``Transform3D`` columns) from sample ``start`` on.

    The robot frame is at ``(x, y, r)`` yawed by ``theta``; the wheels turn about body ``y``
    by the integral of the encoder rates ``psi_L``, ``psi_R`` from the trace's first sample
    (so a block sent later continues the angle of the blocks before it).
    """
    t_all = time_of(trace)
    x, y, th = (np.asarray(trace[c], dtype=np.float64)[start:] for c in ("x", "y", "theta"))
    t = t_all[start:]
    ok = np.isfinite(t) & np.isfinite(x) & np.isfinite(y) & np.isfinite(th)
    if not ok.any():
        return
    t, x, y, th = t[ok], x[ok], y[ok], th[ok]
    n = t.shape[0]
    rec.send_columns(
        f"{slot.prefix}/robot",
        indexes=time_index(t),
        columns=rr.Transform3D.columns(
            translation=np.column_stack([x, y, np.full(n, robot.r)]),
            quaternion=yaw_quaternions(th, axis=2),
        ),
    )
    for side, offset in (("L", robot.b), ("R", -robot.b)):
        rate = trace.get(f"psi_{side}")
        angle = wheel_angle(t_all, rate)[start:][ok] if rate is not None else np.zeros(n)
        rec.send_columns(
            f"{slot.prefix}/robot/wheel_{side}",
            indexes=time_index(t),
            columns=rr.Transform3D.columns(
                translation=np.tile([0.0, offset, 0.0], (n, 1)),
                quaternion=yaw_quaternions(angle, axis=1),
            ),
        )


def series_of(trace: Trace) -> dict[str, np.ndarray]:
    """Collect the scalar series a trace is logged with: channel -> values, NaN-only ones dropped.

    Every numeric trace channel of the trace's length except ``t``, and the derived
    ``position_error`` (m) when the trace has ``x, y, x_r, y_r``.
    """
    t = time_of(trace)
    series: dict[str, np.ndarray] = {
        c: np.asarray(v, dtype=np.float64)
        for c, v in trace.items()
        if c != "t" and np.asarray(v).dtype.kind in "biuf" and np.shape(v) == t.shape
    }
    if all(c in trace for c in ("x", "y", "x_r", "y_r")):
        series["position_error"] = position_error(trace)
    finite_t = np.isfinite(t)
    return {c: v for c, v in series.items() if (finite_t & np.isfinite(v)).any()}


def series_colors(slot: RunSlot) -> dict[str, tuple[int, int, int]]:
    """Colour of each series of a run: its colour for a panel's first channel, tints after."""
    colors: dict[str, tuple[int, int, int]] = {}
    for panel in PANELS:
        for k, channel in enumerate(panel.channels):
            colors[channel] = tint(slot.color, k)
    return colors


def send_series(
    rec: rr.RecordingStream,
    slot: RunSlot,
    t: np.ndarray,
    series: Mapping[str, np.ndarray],
    styled: set[str],
    start: int = 0,
) -> None:
    """Send a run's scalar series from sample ``start`` on, leaving out NaN samples.

    Args:
        rec: the recording.
        slot: the run's place.
        t: sample times, s, as long as every series.
        series: channel -> values (from :func:`series_of`).
        styled: channels whose line style is already logged; a channel's style is logged (and
            added here) with its first finite sample.
        start: the first sample to send.

    """
    colors = series_colors(slot)
    t = t[start:]
    finite_t = np.isfinite(t)
    whole = time_index(t)  # one time column for every series without NaN samples (most of them)
    for channel, values in series.items():
        vi = values[start:]
        ok = finite_t & np.isfinite(vi)
        if not ok.any():
            continue
        path = series_path(slot.prefix, channel)
        if channel not in styled:
            rec.log(
                path,
                rr.SeriesLines(
                    colors=[colors.get(channel, slot.color)],
                    names=[f"{slot.label} {channel}"],
                    widths=[1.5],
                ),
                static=True,
            )
            styled.add(channel)
        index = whole if ok.all() else time_index(t[ok])
        rec.send_columns(path, indexes=index, columns=rr.Scalars.columns(scalars=vi[ok]))
