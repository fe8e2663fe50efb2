"""The paper's Section 5 on its ideal model, with and without the disturbance observer.

:func:`reproduce` runs the bundled scenario ``paper_ideal`` (the paper's robot, gains, initial
and reference poses, velocities and ``Fbar``; our stated choices of slip, skid, estimates,
bounds and integrator, see ``docs/paper-reproduction.md``) with the controllers ``paper``
(everything on) and ``no_dob`` (observer off), and for context ``uncompensated``. It writes

- ``paper_repro.json``: the figures below;
- ``paper_repro_traces.npz``: every trace channel of each run, prefixed ``paper/``, ``no_dob/``;
- with matplotlib (the ``[plots]`` extra) the paper's Figures 1-3 and an observer figure:
  ``fig1_trajectory.png``, ``fig2_torques_velocities.png``, ``fig3_errors_slip.png``,
  ``fig4_observer.png``. Without matplotlib only the data is written and the summary says so.

Observer error. The observer estimates ``d`` in ``Mhat dz/dt = Bbar tau + d``. Over one control
period the plant integrates ``Mhat (z_{k+1} - z_k) = dt (Bbar tau_k + dbar_k)``, so the true
period-mean disturbance is ``dbar_k = m_hat_k (z_{k+1} - z_k) / dt - F_k`` (and likewise for
``omega``), with ``z`` the true body velocity (the controller's ``A(s_hat)`` velocity equals it
here, the slip estimate being exact on the ideal model). The figures reported are the RMS and
maximum of ``d_hat - dbar`` over the evaluation window, raw and against ``dbar`` smoothed by a
21 ms centred moving average. The raw figure is dominated by the literal ``sgn``'s period-by-
period switching, which enters ``d`` through ``(Mhat - Mbar) dz/dt`` whenever the estimates
differ from the true effective mass and inertia: a first-order observer with a 0.17 s time
constant cannot (and should not) follow a sign flip every millisecond. The smoothed figure is
the observer's error at the frequencies it is designed for.
"""

from __future__ import annotations

import json
import math
from pathlib import Path
from typing import Any

import numpy as np

from ..atomic import atomic_path, write_text
from ..metrics import position_error

SCENARIO = "paper_ideal"
ERROR_TIMES = (1.0, 3.0, 10.0)  # s
SMOOTH_SAMPLES = 21  # moving average of the true disturbance for the observer figure (21 ms)


def _sample_at(trace: dict[str, np.ndarray], t: float) -> int:
    """Index of the sample nearest ``t`` (the last one for ``t`` past the end)."""
    return int(np.clip(np.searchsorted(trace["t"], t - 1e-9), 0, len(trace["t"]) - 1))


def disturbance_truth(trace: dict[str, np.ndarray], r: float, b: float) -> dict[str, np.ndarray]:
    """Period-mean disturbance ``dbar_k`` the observer should estimate (see the module docstring).

    Args:
        trace: a run of the ``paper`` controller (needs ``m_hat``, ``I_hat``).
        r: wheel radius, m.
        b: half the wheel separation, m.

    Returns:
        ``{"d_v": N, "d_omega": N m}`` per sample; the last sample is NaN (no next state).

    """
    t = trace["t"]
    dt = np.diff(t)
    F = (trace["tau_R"] + trace["tau_L"]) / r
    M = b * (trace["tau_R"] - trace["tau_L"]) / r
    out = {}
    for key, z, gain, force in (("d_v", "v", "m_hat", F), ("d_omega", "omega", "I_hat", M)):
        d = np.full(len(t), np.nan)
        d[:-1] = trace[gain][:-1] * np.diff(trace[z]) / dt - force[:-1]
        out[key] = d
    return out


def _run_figures(run: Any, window: tuple[float, float]) -> dict[str, Any]:
    tr = run.trace
    err = position_error(tr)
    errors = {}
    for t in ERROR_TIMES:
        k = _sample_at(tr, t)
        errors[f"{t:g}s"] = {"t_s": float(tr["t"][k]), "position_error_m": float(err[k])}
    m = run.metrics
    return {
        "position_error": errors,
        "peak_torque_Nm": {
            "tau_L": float(np.max(np.abs(tr["tau_L"]))),
            "tau_R": float(np.max(np.abs(tr["tau_R"]))),
        },
        "rms_position_error_m": m["rms_position_error_m"],
        "max_position_error_m": m["max_position_error_m"],
        "settling_time_s": m["settling_time_s"],
        "saturation_fraction": m["saturation_fraction"],
        "slip_estimate_rms_error": m["slip_estimate_rms_error"],
        "final_m_hat_kg": float(tr["m_hat"][-1]),
        "final_I_hat_kgm2": float(tr["I_hat"][-1]),
        "wall_time_s": m["wall_time_s"],
        "sim_time_s": m["sim_time_s"],
        "diverged": m["diverged"],
        "eval_window_s": list(window),
    }


def _observer_error(run: Any, window: tuple[float, float]) -> dict[str, float]:
    tr = run.trace
    robot = run.scenario.robot
    truth = disturbance_truth(tr, robot.r, robot.b)
    t = tr["t"]
    win = (t >= window[0]) & (t <= window[1]) & np.isfinite(truth["d_v"])
    out = {}
    for key in ("d_v", "d_omega"):
        d_hat = tr[f"d_hat_{key[2:]}"]
        e = (d_hat - truth[key])[win]
        out[f"rms_{key}"] = float(np.sqrt(np.mean(e * e)))
        out[f"max_{key}"] = float(np.max(np.abs(e)))
        e_s = (d_hat - _smooth(truth[key], SMOOTH_SAMPLES))[win]
        e_s = e_s[np.isfinite(e_s)]
        out[f"rms_{key}_smoothed"] = float(np.sqrt(np.mean(e_s * e_s)))
        out[f"max_{key}_smoothed"] = float(np.max(np.abs(e_s)))
        out[f"mean_{key}_true"] = float(np.mean(truth[key][win]))
    return out


def _smooth(x: np.ndarray, n: int) -> np.ndarray:
    """Centred moving average over ``n`` samples (odd); NaN where the window is incomplete."""
    out = np.full(len(x), np.nan)
    half = n // 2
    c = np.cumsum(np.insert(x, 0, 0.0))
    out[half : len(x) - half] = (c[n:] - c[:-n]) / n
    return out


def reproduce(out_dir: str | Path) -> dict[str, Any]:
    """Reproduce the paper's Section 5 (Figures 1-3) on the ideal model.

    Args:
        out_dir: folder for the JSON, the traces and the PNG figures (created if missing).

    Returns:
        The summary also written to ``out_dir/paper_repro.json``: per controller the position
        error at 1, 3 and 10 s (the last is the last sample, t = 9.999 s), peak torques, RMS
        error over the scenario's evaluation window, observer error, wall time; the files
        written; and whether figures were drawn.

    """
    from ..scenario import load_scenario
    from ..sim import simulate

    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    scenario = load_scenario(SCENARIO)
    window = (float(scenario.eval_window[0]), float(min(scenario.eval_window[1],
                                                        scenario.duration)))  # fmt: skip
    runs = {name: simulate(scenario, name) for name in ("paper", "no_dob", "uncompensated")}

    summary: dict[str, Any] = {
        "scenario": SCENARIO,
        "description": scenario.description,
        "control_dt_s": scenario.plant.control_dt,
        "physics_dt_s": scenario.plant.physics_dt,
        "torque_limit_Nm": scenario.robot.torque_limit,
        "runs": {name: _run_figures(run, window) for name, run in runs.items()},
    }
    summary["observer_error"] = _observer_error(runs["paper"], window)
    with_dob = summary["runs"]["paper"]["position_error"]
    without = summary["runs"]["no_dob"]["position_error"]
    summary["observer_gain_at"] = {
        key: without[key]["position_error_m"] / max(with_dob[key]["position_error_m"], 1e-15)
        for key in with_dob
    }
    summary["compute_time_s"] = {
        "paper_10s_run_wall": runs["paper"].metrics["wall_time_s"],
        "real_time_factor": runs["paper"].metrics["sim_time_s"]
        / max(float(runs["paper"].metrics["wall_time_s"]), 1e-12),
    }

    traces = {f"{name}/{key}": value for name, run in runs.items()
              for key, value in run.trace.items()}  # fmt: skip
    with atomic_path(out / "paper_repro_traces.npz") as tmp, open(tmp, "wb") as f:
        np.savez_compressed(f, **traces)  # type: ignore[arg-type]
    files = ["paper_repro.json", "paper_repro_traces.npz"]
    try:
        figures = write_figures(runs["paper"], runs["no_dob"], out)
        summary["figures"] = "written"
        files += figures
    except ImportError:
        summary["figures"] = "skipped: matplotlib is not installed (pip install 'wmr_mj[plots]')"
    summary["files"] = files
    write_text(
        out / "paper_repro.json", json.dumps(_finite(summary), indent=2, allow_nan=False) + "\n"
    )
    return summary


def _finite(value: Any) -> Any:
    """JSON-safe copy: NaN and infinities become None, numpy scalars plain numbers."""
    if isinstance(value, dict):
        return {k: _finite(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_finite(v) for v in value]
    if isinstance(value, (bool, np.bool_)):
        return bool(value)
    if isinstance(value, (float, np.floating)):
        return float(value) if math.isfinite(value) else None
    if isinstance(value, np.integer):
        return int(value)
    return value


def write_figures(with_dob: Any, without_dob: Any, out: Path) -> list[str]:
    """Draw the paper's Figures 1-3 and an observer figure as PNGs.

    Args:
        with_dob: the ``paper`` run.
        without_dob: the ``no_dob`` run.
        out: folder to write into.

    Returns:
        The file names written.

    Raises:
        ImportError: matplotlib is not installed.

    """
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    a, n = with_dob.trace, without_dob.trace
    t = a["t"]
    style = {"with": {"color": "C0", "lw": 1.2}, "without": {"color": "C3", "lw": 1.0, "ls": "--"}}
    names = []

    def save(fig: Any, name: str) -> None:
        fig.tight_layout()
        with atomic_path(out / name) as tmp:
            fig.savefig(tmp, dpi=90, format="png")
        plt.close(fig)
        names.append(name)

    # Figure 1: trajectory, and the position error on a log scale
    fig, (ax, ax_e) = plt.subplots(1, 2, figsize=(10, 4.4))
    ax.plot(a["x_r"], a["y_r"], color="k", lw=2.5, alpha=0.35, label="reference")
    ax.plot(a["x"], a["y"], label="with observer", **style["with"])
    ax.plot(n["x"], n["y"], label="without observer", **style["without"])
    ax.plot(a["x"][0], a["y"][0], "o", color="C0")
    ax.plot(a["x_r"][0], a["y_r"][0], "s", color="k")
    ax.set(xlabel="x (m)", ylabel="y (m)", title="Fig. 1: tracking the reference")
    ax.set_aspect("equal")
    ax.legend(loc="upper right", fontsize=8)
    ax_e.semilogy(t, position_error(a), label="with observer", **style["with"])
    ax_e.semilogy(t, position_error(n), label="without observer", **style["without"])
    ax_e.axhline(0.01, color="k", lw=0.8, ls=":", label="1 cm")
    ax_e.set(xlabel="t (s)", ylabel="position error (m)", title="position error")
    ax_e.legend(fontsize=8)
    save(fig, "fig1_trajectory.png")

    # Figure 2: torques and velocities
    fig, axes = plt.subplots(2, 2, figsize=(10, 6), sharex=True)
    for ax, tr, label in ((axes[0, 0], a, "with observer"), (axes[0, 1], n, "without observer")):
        ax.plot(t, tr["tau_L"], lw=0.6, label="tau_L")
        ax.plot(t, tr["tau_R"], lw=0.6, label="tau_R")
        ax.set(ylabel="torque (N m)", title=f"Fig. 2: wheel torques, {label}")
        ax.legend(fontsize=8)
    for ax, key, ref, unit in ((axes[1, 0], "v", "v_r", "m/s"),
                               (axes[1, 1], "omega", "omega_r", "rad/s")):  # fmt: skip
        ax.plot(t, a[ref], color="k", lw=2.5, alpha=0.35, label=ref)
        ax.plot(t, a[key], label=f"{key}, with observer", **style["with"])
        ax.plot(t, n[key], label=f"{key}, without observer", **style["without"])
        ax.set(xlabel="t (s)", ylabel=f"{key} ({unit})", title=f"body velocity {key}")
        ax.legend(fontsize=8)
    save(fig, "fig2_torques_velocities.png")

    # Figure 3: tracking errors and slip parameters
    fig, axes = plt.subplots(2, 2, figsize=(10, 6), sharex=True)
    for ax, key, unit in ((axes[0, 0], "e_x", "m"), (axes[0, 1], "e_y", "m"),
                          (axes[1, 0], "e_theta", "rad")):  # fmt: skip
        ax.plot(t, a[key], label="with observer", **style["with"])
        ax.plot(t, n[key], label="without observer", **style["without"])
        ax.set(ylabel=f"{key} ({unit})", title=f"Fig. 3: {key}")
        ax.legend(fontsize=8)
    axes[1, 0].set_xlabel("t (s)")
    ax = axes[1, 1]
    for side, color in (("L", "C2"), ("R", "C4")):
        ax.plot(t, a[f"slip_{side}"], color=color, lw=2.5, alpha=0.4, label=f"s_{side} true")
        ax.plot(t, a[f"slip_{side}_hat"], color=color, lw=0.8, label=f"s_{side} estimate")
    slips = np.concatenate([a["slip_L"], a["slip_R"]])
    ax.set_ylim(min(0.0, slips.min()) - 0.005, slips.max() + 0.03)
    ax.set(xlabel="t (s)", ylabel="slip degree", title="slip parameters")
    ax.legend(fontsize=8, ncol=4, loc="upper center")
    save(fig, "fig3_errors_slip.png")

    # Figure 4: the observer against the true period-mean disturbance, and Phi_hat
    truth = disturbance_truth(a, with_dob.scenario.robot.r, with_dob.scenario.robot.b)
    fig, axes = plt.subplots(1, 3, figsize=(12, 3.6))
    for ax, key, unit in ((axes[0], "v", "N"), (axes[1], "omega", "N m")):
        ax.plot(t, truth[f"d_{key}"], color="0.7", lw=0.5, label="d (true, period mean)")
        smooth = _smooth(truth[f"d_{key}"], SMOOTH_SAMPLES)
        ax.plot(t, smooth, color="k", lw=1.0, label="d, 21 ms average")
        ax.plot(t, a[f"d_hat_{key}"], color="C0", lw=1.2, ls="--", label="d_hat")
        lo, hi = np.nanpercentile(truth[f"d_{key}"], [1, 99])
        pad = 0.3 * (hi - lo) + 1.0
        ax.set_ylim(lo - pad, hi + pad)
        ax.set(xlabel="t (s)", ylabel=f"d_{key} ({unit})", title=f"observer, {key} channel")
        ax.legend(fontsize=8)
    ax = axes[2]
    ax.plot(t, a["m_hat"], label="m_hat (kg)")
    ax.plot(t, a["I_hat"], label="I_hat (kg m^2)")
    ax.axhline(with_dob.scenario.robot.m + 0.3, color="C0", ls=":", lw=0.8, label="m + 0.3")
    ax.axhline(with_dob.scenario.robot.I + 0.2, color="C1", ls=":", lw=0.8, label="I + 0.2")
    ax.set(xlabel="t (s)", title="adaptive estimates")
    ax.legend(fontsize=8)
    save(fig, "fig4_observer.png")
    return names
