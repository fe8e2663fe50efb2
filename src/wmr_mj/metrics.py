"""Tracking and effort figures computed from traces (all SI units), one run or a batch."""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence

import numpy as np

METRIC_NAMES: tuple[str, ...] = (
    "rms_position_error_m",
    "max_position_error_m",
    "rms_heading_error_rad",
    "final_position_error_m",
    "settling_time_s",
    "effort_Nm2s",
    "saturation_fraction",
    "slip_estimate_rms_error",
    "diverged",
    "sim_time_s",
    "wall_time_s",
    "physics_steps",
)
"""Every metric a run reports; comparison tables and gates use these names."""


def position_error(trace: Mapping[str, np.ndarray]) -> np.ndarray:
    """Distance between the reference and the true axle centre at each sample, m."""
    dx = np.subtract(trace["x_r"], trace["x"])
    return np.hypot(dx, np.subtract(trace["y_r"], trace["y"]), out=dx)


def _window(t: np.ndarray, window: tuple[float, float]) -> slice | np.ndarray:
    """The samples of ``t`` (s) inside ``window`` (s, ends included to 1e-12 s).

    A slice when they are consecutive (always, for a trace's increasing times), so that the
    windowed channels are views rather than copies; otherwise a boolean mask.
    """
    mask = (t >= window[0] - 1e-12) & (t <= window[1] + 1e-12)
    count = int(np.count_nonzero(mask))
    first = int(mask.argmax()) if count else 0
    if mask[first : first + count].all():
        return slice(first, first + count)
    return mask


def compute(
    trace: Mapping[str, np.ndarray],
    *,
    eval_window: tuple[float, float],
    control_dt: float,
    torque_limit: float,
    settling_threshold: float,
    diverged: bool,
    wall_time_s: float,
    physics_steps: int,
) -> dict[str, float | bool]:
    """Metrics of one run: :func:`compute_batch` of a batch of one.

    Args:
        trace: the run's channels (see :data:`wmr_mj.sim.CHANNELS`), each (n,).
        eval_window: ``(t0, t1)``, s: the window of the RMS, max, effort, saturation and slip
            figures. ``final_position_error_m`` is the last sample's error.
        control_dt: control period, s (each sample stands for one period of torque).
        torque_limit: the actuators' limit, N m (saturation counts samples at it).
        settling_threshold: error band of ``settling_time_s``, m.
        diverged: whether the run was stopped early.
        wall_time_s: wall-clock time of the run, s.
        physics_steps: physics steps taken.

    Returns:
        Name -> value for every name of :data:`METRIC_NAMES`. A figure with no data (an empty
        window, a controller without slip estimates, a run that never settles) is NaN.
    """
    rows = {c: np.asarray(a)[None, :] for c, a in trace.items()}
    return compute_batch(
        rows,
        eval_window=eval_window,
        control_dt=control_dt,
        torque_limit=torque_limit,
        settling_threshold=settling_threshold,
        diverged=[diverged],
        wall_time_s=[wall_time_s],
        physics_steps=[physics_steps],
    )[0]


def compute_batch(
    trace: Mapping[str, np.ndarray],
    *,
    eval_window: tuple[float, float],
    control_dt: float,
    torque_limit: float,
    settling_threshold: float,
    diverged: Sequence[bool],
    wall_time_s: Sequence[float],
    physics_steps: Sequence[int],
) -> list[dict[str, float | bool]]:
    """Metrics of B runs of the same length and evaluation settings, one dict a run.

    Args:
        trace: channel -> (B, n) array, member ``i`` in row ``i`` (rows may be views).
        eval_window: as in :func:`compute`, shared.
        control_dt: as in :func:`compute`, shared.
        torque_limit: as in :func:`compute`, shared.
        settling_threshold: as in :func:`compute`, shared.
        diverged: one flag a member.
        wall_time_s: one wall time a member, s.
        physics_steps: one count a member.

    Returns:
        One dict a member, as :func:`compute` gives it for that member alone (each row's
        reductions run over that row as over a lone trace: the same bits).
    """
    t = trace["t"]
    B, n = t.shape
    err = position_error(trace)
    win = _window(t[0], eval_window)
    nan = math.nan

    def rms(a: np.ndarray) -> np.ndarray:
        if not a.shape[-1]:
            return np.full(B, nan)
        return np.sqrt(np.mean(np.multiply(a, a), axis=-1))

    e_th = trace["e_theta"][:, win]
    tau_L, tau_R = trace["tau_L"][:, win], trace["tau_R"][:, win]
    limit = torque_limit * (1 - 1e-9)
    at_limit = np.abs(tau_L) >= limit
    at_limit |= np.abs(tau_R) >= limit
    effort = np.square(tau_L)
    effort += np.square(tau_R)
    # Both wheels' slip errors side by side in one row a member, as a lone run has them.
    m = tau_L.shape[-1]
    slip_err = np.empty((B, 2 * m))
    np.subtract(trace["slip_L_hat"][:, win], trace["slip_L"][:, win], out=slip_err[:, :m])
    np.subtract(trace["slip_R_hat"][:, win], trace["slip_R"][:, win], out=slip_err[:, m:])
    slip_rms = rms(slip_err)
    finite = np.isfinite(slip_err)
    for i in np.flatnonzero(~finite.all(axis=-1)).tolist():  # rms over the finite samples
        row = slip_err[i][finite[i]]
        slip_rms[i] = float(np.sqrt(np.mean(row * row))) if row.size else nan

    err_win = err[:, win]
    rms_err, rms_th = rms(err_win), rms(e_th)
    max_err = err_win.max(axis=-1) if m else np.full(B, nan)
    effort_sum = np.sum(effort, axis=-1) * control_dt
    saturation = np.mean(at_limit, axis=-1) if m else np.full(B, nan)
    out = []
    for i in range(B):
        settling = nan
        if n and not diverged[i]:
            outside = np.nonzero(err[i] > settling_threshold)[0]
            if outside.size == 0:
                settling = float(t[i, 0])
            elif outside[-1] < n - 1:
                settling = float(t[i, outside[-1] + 1])
        out.append(
            {
                "rms_position_error_m": float(rms_err[i]),
                "max_position_error_m": float(max_err[i]),
                "rms_heading_error_rad": float(rms_th[i]),
                "final_position_error_m": float(err[i, -1]) if n else nan,
                "settling_time_s": settling,
                "effort_Nm2s": float(effort_sum[i]),
                "saturation_fraction": float(saturation[i]),
                "slip_estimate_rms_error": float(slip_rms[i]),
                "diverged": bool(diverged[i]),
                "sim_time_s": float(t[i, -1] + control_dt) if n else 0.0,
                "wall_time_s": float(wall_time_s[i]),
                "physics_steps": float(physics_steps[i]),
            }
        )
    return out
