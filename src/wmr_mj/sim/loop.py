"""The closed loop of a batch: plant, sensors, reference and controllers at the control rate.

Each control period ``k`` (time ``t_k = k control_dt``) the loop reads the sensors, takes the
reference sample (computed for the whole run before the first period), asks the controllers
for torques, records the sample (truth, measurement, controller internals, the torques about
to be applied), applies the torques and advances the plant by one control period. The
controllers never read truth; truth goes only to the trace.

Scenarios that share a model structure run as one batch; inside it, members of one controller
share one batched controller. A batch of one runs on floats (:mod:`wmr_mj.ops`), the same laws
with the same bits. A member that diverges stops alone: its trace ends at that sample.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable, Sequence
from typing import Any

import numpy as np

from .. import metrics as metrics_mod
from .. import ops
from ..control import registry
from ..kinematics import tracking_error
from ..observe import NEVER, Observer, Schedule
from ..reference import make_reference
from ..scenario import Scenario
from ..sensors import Sensors
from ..types import INTERNAL_CHANNELS, BatchRef, Plant, RefSample
from .plant import build_group, structure_key
from .trace import (
    CHANNELS,
    INDEX,
    INTERNAL_ROWS,
    TRUTH_CHANNELS,
    Run,
    as_batch,
    as_scalar,
    take_measurement,
    take_ref,
)

_BLOCK = 512
"""Control periods of a lone member's samples collected before they go into its trace."""

_BLOCK_MANY = 64
"""The same for a batch: (periods, channels, members) stays small beside the cache (1.3 MB
at 64 members) however many members there are."""

Progress = Callable[[float], None]


def simulate(
    scenario: Scenario,
    controller: str | None = None,
    progress: Progress | None = None,
    observers: Sequence[Observer] = (),
) -> Run:
    """Run a scenario's closed loop: ``simulate_batch([scenario], controller)[0]``.

    Args:
        scenario: the experiment (see :func:`wmr_mj.load_scenario`).
        controller: a registered controller name; overrides ``scenario.controller.kind``. The
            controller uses its own parameter table of the scenario.
        progress: called now and then with the fraction done (0..1).
        observers: hooks called every few control periods with the plant and the trace so
            far (live streaming, camera frames, a viewer; see :mod:`wmr_mj.observe`).

    Returns:
        The :class:`Run`. A run that diverges (non-finite torque, a plant problem, position
        error beyond ``scenario.divergence_error``) stops there, keeps the trace so far and
        reports ``diverged``.

    Raises:
        TypeError: ``scenario`` is not a Scenario or ``controller`` not a str.
    """
    if not isinstance(scenario, Scenario):
        raise TypeError(f"simulate: scenario must be a Scenario, got {type(scenario).__name__}")
    return _simulate([scenario], controller, progress, tuple(observers))[0]


def simulate_batch(
    scenarios: Sequence[Scenario],
    controller: str | None = None,
    progress: Progress | None = None,
) -> list[Run]:
    """Run scenarios together, in batches of the same model structure.

    Args:
        scenarios: the experiments; they may differ in anything, those of one structure
            (:func:`wmr_mj.plants.structure_key`) run as one batch.
        controller: a registered controller name for every member; None: each scenario's
            ``controller.kind``.
        progress: called now and then with the fraction done (0..1).

    Returns:
        One :class:`Run` a scenario, in the order given. A member's numbers do not depend on
        the batch it ran in.

    Raises:
        TypeError: arguments of the wrong type (naming the argument).
        InputError: an unknown controller name.
    """
    return _simulate(scenarios, controller, progress, ())


def _simulate(
    scenarios: Sequence[Scenario],
    controller: str | None,
    progress: Progress | None,
    observers: tuple[Observer, ...],
) -> list[Run]:
    if isinstance(scenarios, str | bytes | Scenario) or not isinstance(scenarios, Sequence):
        raise TypeError(
            "simulate_batch: scenarios must be a sequence of Scenario, got "
            f"{type(scenarios).__name__}"
        )
    for i, s in enumerate(scenarios):
        if not isinstance(s, Scenario):
            raise TypeError(
                f"simulate_batch: scenarios[{i}] must be a Scenario, got {type(s).__name__}"
            )
    if controller is not None and not isinstance(controller, str):
        raise TypeError(
            f"simulate_batch: controller must be a str or None, got {type(controller).__name__}"
        )
    names = [controller or s.controller.kind for s in scenarios]
    for name in dict.fromkeys(names):
        registry.get(name)  # unknown names fail before anything runs
    groups: dict[Any, list[int]] = {}
    for i, s in enumerate(scenarios):
        groups.setdefault(structure_key(s), []).append(i)
    runs: list[Run | None] = [None] * len(scenarios)
    total = sum(_periods(s) for s in scenarios) or 1
    done = 0
    for members in groups.values():
        share = sum(_periods(scenarios[i]) for i in members)
        sub = _sub_progress(progress, done / total, share / total)
        group = [scenarios[i] for i in members]
        out = _run_group(group, [names[i] for i in members], sub, observers)
        for i, run in zip(members, out, strict=True):
            runs[i] = run
        done += share
    if progress is not None:
        progress(1.0)
    return [r for r in runs if r is not None]


def _periods(s: Scenario) -> int:
    return max(1, round(s.duration / s.plant.control_dt))


def _sub_progress(progress: Progress | None, start: float, share: float) -> Progress | None:
    if progress is None:
        return None
    return lambda f: progress(start + share * f)


def _params(s: Scenario, name: str) -> Any:
    # A controller registered after the scenario was loaded has no table: its defaults.
    params = s.controller.params.get(name)
    return params if params is not None else registry.get(name).params_cls()


def _run_group(
    scenarios: list[Scenario],
    names: list[str],
    progress: Progress | None,
    observers: tuple[Observer, ...] = (),
) -> list[Run]:
    dt = scenarios[0].plant.control_dt
    t_grid = np.arange(max(_periods(s) for s in scenarios)) * dt
    plant, single = build_group(scenarios)
    wall0 = time.perf_counter()
    if single is not None:
        ref = make_reference(scenarios[0].reference).table(t_grid)  # 7 arrays of n
        trace, reason, steps = _run_one(scenarios[0], names[0], single, ref, progress, observers)
        traces, reasons, physics = [trace], [reason], [steps]
    else:
        # every member's reference in one (7, N, B) block, a member at a time (no second copy)
        R = np.full((7, len(t_grid), len(scenarios)), np.nan)
        for i, s in enumerate(scenarios):
            n = _periods(s)
            R[:, :n, i] = np.array(make_reference(s.reference).table(t_grid[:n]))
        traces, reasons, physics = _run_many(scenarios, names, plant, R, progress)
    wall = (time.perf_counter() - wall0) / len(scenarios)  # the batch's wall time, shared
    metrics = _metrics(scenarios, traces, reasons, physics, wall)
    return [
        Run(s, name, trace, m, reason)
        for s, name, trace, m, reason in zip(
            scenarios, names, traces, metrics, reasons, strict=True
        )
    ]


def _settings(s: Scenario) -> tuple[Any, ...]:
    return (s.eval_window, s.plant.control_dt, s.robot.torque_limit, s.settling_threshold)


def _metrics(
    scenarios: list[Scenario],
    traces: list[dict[str, np.ndarray]],
    reasons: list[str | None],
    physics: list[int],
    wall: float,
) -> list[dict[str, float | bool]]:
    """Each member's metrics; members of one length and settings together, over (B, n)."""
    groups: dict[tuple[Any, ...], list[int]] = {}
    for i, (s, trace) in enumerate(zip(scenarios, traces, strict=True)):
        groups.setdefault((len(trace["t"]), *_settings(s)), []).append(i)
    out: list[dict[str, float | bool]] = [{} for _ in scenarios]
    chunks = [
        (key, idx[j : j + _METRIC_ROWS])
        for key, idx in groups.items()
        for j in range(0, len(idx), _METRIC_ROWS)
    ]
    for (_, window, dt, limit, settling), idx in chunks:
        stacked = {c: np.stack([traces[i][c] for i in idx]) for c in _METRIC_CHANNELS}
        got = metrics_mod.compute_batch(
            stacked,
            eval_window=window,
            control_dt=dt,
            torque_limit=limit,
            settling_threshold=settling,
            diverged=[reasons[i] is not None for i in idx],
            wall_time_s=[wall] * len(idx),
            physics_steps=[physics[i] for i in idx],
        )
        for i, m in zip(idx, got, strict=True):
            out[i] = m
    return out


_METRIC_ROWS = 16
"""Members whose metric channels are stacked at once (a row's metrics do not depend on its
block; a block of 16 bounds the copy at 16 traces' channels, not the batch's)."""

_METRIC_CHANNELS = (
    "t", "x", "y", "x_r", "y_r", "e_theta", "tau_L", "tau_R",
    "slip_L", "slip_R", "slip_L_hat", "slip_R_hat",
)  # fmt: skip
"""The channels the metrics read."""


def _flush(buf: np.ndarray, block: list[float], k0: int) -> int:
    """Write the rows collected in ``block`` into ``buf`` from column ``k0``; empty ``block``."""
    rows = len(block) // buf.shape[0]
    if rows:
        flat = np.fromiter(block, np.float64, len(block))
        buf[:, k0 : k0 + rows] = flat.reshape(rows, buf.shape[0]).T
        block.clear()
    return k0 + rows


def _run_one(
    s: Scenario,
    name: str,
    plant: Plant,
    ref: tuple[np.ndarray, ...],
    progress: Progress | None,
    observers: tuple[Observer, ...],
) -> tuple[dict[str, np.ndarray], str | None, int]:
    """One member on floats: the scalar plant protocol and the laws on Python floats.

    ``observers`` look at the run every few periods; one that returns True ends it there (the
    trace keeps the periods done, the run is not marked diverged).
    """
    dt = s.plant.control_dt
    ctrl: Any = registry.get(name).factory([_params(s, name)], [s.robot], dt)
    sensors = Sensors([s.sensors], dt, [s.seed])
    n = _periods(s)
    buf = np.full((len(CHANNELS), n), np.nan)
    limit_err = s.divergence_error
    reason: str | None = None
    every = max(1, n // 50)
    cols = [c.tolist() for c in ref]
    x_r, y_r, th_r, v_r, w_r, dv_r, dw_r = cols
    step, truth = ctrl.step, plant.truth
    apply, advance, problem, measure = plant.apply, plant.advance, plant.problem, plant.measure
    ideal = sensors.ideal
    get_internal = ctrl.internals.get
    nans = (math.nan,) * len(INTERNAL_CHANNELS)
    sqrt, isfinite = math.sqrt, math.isfinite
    # Samples go into a flat list, row after row, and into ``buf`` a block at a time: one
    # numpy conversion a block instead of a strided column write every period.
    block: list[float] = []
    extend = block.extend
    k0 = 0
    k = 0
    schedule = Schedule(observers, CHANNELS)
    due = schedule.fire(0, plant, buf)
    for k in range(n):
        t = k * dt
        meas = measure()
        if not ideal:
            meas = as_scalar(sensors.read(as_batch(meas)))
        rs = RefSample(t, x_r[k], y_r[k], th_r[k], v_r[k], w_r[k], dv_r[k], dw_r[k])
        if k == 0:
            ctrl.reset(meas, rs)
        tau_L, tau_R = step(meas, rs)
        tr = truth()
        e_x, e_y, e_th = tracking_error(tr.x, tr.y, tr.theta, rs.x_r, rs.y_r, rs.theta_r)
        extend((
            t, tr.x, tr.y, tr.theta, rs.x_r, rs.y_r, rs.theta_r, rs.v_r, rs.omega_r,
            e_x, e_y, e_th, tr.v, tr.omega, tr.skid_u, tau_L, tau_R, meas.psi_L, meas.psi_R,
            tr.slip_L, tr.slip_R, tr.mu_L, tr.mu_R, tr.normal_L, tr.normal_R,
            float(tr.contact_L), float(tr.contact_R), tr.Fx_L, tr.Fx_R, tr.Fy_L, tr.Fy_R,
            tr.slip_angle_L, tr.slip_angle_R,
        ))  # fmt: skip
        extend(map(get_internal, INTERNAL_CHANNELS, nans))
        if k - k0 == _BLOCK - 1:
            k0 = _flush(buf, block, k0)
        if not (isfinite(tau_L) and isfinite(tau_R)):
            reason = f"non-finite torque at t={t:.3f} s"
            break
        err = sqrt(e_x * e_x + e_y * e_y)
        if err > limit_err:
            reason = f"position error {err:.2f} m > {limit_err} m at t={t:.3f} s"
            break
        apply(tau_L, tau_R)
        advance(dt)
        issue = problem()
        if issue is not None:
            reason = f"{issue} at t={t + dt:.3f} s"
            break
        if progress is not None and k % every == 0:
            progress(k / n)
        if k + 1 == due:  # an observer looks at the run (trace flushed up to here)
            k0 = _flush(buf, block, k0)
            due = schedule.fire(k + 1, plant, buf)
            if due == NEVER:
                break
    _flush(buf, block, k0)
    used = k + 1
    if used < n:  # stopped early: keep only the samples taken, free the rest
        buf = buf[:, :used].copy()
    return {c: buf[i] for i, c in enumerate(CHANNELS)}, reason, plant.physics_steps


def _run_many(
    scenarios: list[Scenario],
    names: list[str],
    plant: Any,
    R: np.ndarray,
    progress: Progress | None,
) -> tuple[list[dict[str, np.ndarray]], list[str | None], list[int]]:
    """B > 1 members on (B,) arrays; ``R`` their references, (7, periods, B)."""
    B = len(scenarios)
    dt = scenarios[0].plant.control_dt
    ns = np.array([_periods(s) for s in scenarios])
    N = int(ns.max())
    C = len(CHANNELS)
    subs: list[tuple[Any, np.ndarray | None]] = []
    for name in dict.fromkeys(names):
        chosen = np.array([i for i, nm in enumerate(names) if nm == name])
        members = [scenarios[i] for i in chosen]
        ctrl = registry.get(name).factory(
            [_params(s, name) for s in members], [s.robot for s in members], dt
        )
        subs.append((ctrl, None if len(chosen) == B else chosen))
    sensors = Sensors([s.sensors for s in scenarios], dt, [s.seed for s in scenarios])
    limit_err = np.array([s.divergence_error for s in scenarios])
    bufs = [np.full((C, int(n)), np.nan) for n in ns]
    block = np.full((_BLOCK_MANY, C, B), np.nan)
    used = ns.copy()
    reasons: list[str | None] = [None] * B
    active = np.ones(B, dtype=bool)
    internals = np.full((len(INTERNAL_CHANNELS), B), np.nan)
    truth_rows = [INDEX[c] for c in TRUTH_CHANNELS]
    i_tau_L, i_tau_R, i_psi_L, i_psi_R = (INDEX[c] for c in ("tau_L", "tau_R", "psi_L", "psi_R"))
    every = max(1, N // 50)
    k0 = 0
    k = 0

    def flush(upto: int) -> None:
        # every channel of a row is written each period: no need to clear the block
        for i in range(B):
            stop = min(upto, int(used[i]))
            if stop > k0:
                bufs[i][:, k0:stop] = block[: stop - k0, :, i].T

    with np.errstate(all="ignore"):  # stopped members compute on; their values are dropped
        for k in range(N):
            t = k * dt
            meas = sensors.read(plant.measure())
            ref = BatchRef(t, *R[:, k])
            tau_L = np.empty(B)
            tau_R = np.empty(B)
            for ctrl, idx in subs:
                m_sub, r_sub = take_measurement(meas, idx), take_ref(ref, idx)
                if k == 0:
                    ctrl.reset(m_sub, r_sub)
                tl, tr_ = ctrl.step(m_sub, r_sub)
                where = slice(None) if idx is None else idx
                tau_L[where] = tl
                tau_R[where] = tr_
                for j, c in enumerate(INTERNAL_CHANNELS):
                    internals[j, where] = ctrl.internals.get(c, math.nan)
            tr = plant.truth()
            e_x, e_y, e_th = tracking_error(tr.x, tr.y, tr.theta, ref.x_r, ref.y_r, ref.theta_r)
            row = block[k - k0]
            row[0] = t
            for j, c in zip(truth_rows, TRUTH_CHANNELS, strict=True):
                row[j] = getattr(tr, c)
            row[4:9] = R[:5, k]
            row[9], row[10], row[11] = e_x, e_y, e_th
            row[i_tau_L], row[i_tau_R] = tau_L, tau_R
            row[i_psi_L], row[i_psi_R] = meas.psi_L, meas.psi_R
            row[INTERNAL_ROWS, :] = internals
            if k - k0 == _BLOCK_MANY - 1:
                flush(k + 1)
                k0 = k + 1
            # the loop's divergence tests, in the scalar loop's order, for running members
            bad = active & ~(np.isfinite(tau_L) & np.isfinite(tau_R))
            err = ops.sqrt(e_x * e_x + e_y * e_y)
            far = active & ~bad & (err > limit_err)
            for i in np.flatnonzero(bad | far).tolist():
                if bad[i]:
                    reasons[i] = f"non-finite torque at t={t:.3f} s"
                else:
                    reasons[i] = f"position error {err[i]:.2f} m > {limit_err[i]} m at t={t:.3f} s"
                used[i] = k + 1
            active &= ~(bad | far)
            plant.apply(np.where(active, tau_L, 0.0), np.where(active, tau_R, 0.0))
            plant.advance(dt, active)
            for i, issue in plant.problems().items():
                if active[i]:
                    reasons[i] = f"{issue} at t={t + dt:.3f} s"
                    used[i] = k + 1
                    active[i] = False
            active &= k + 1 < ns
            if progress is not None and k % every == 0:
                progress(k / N)
            if not active.any():
                break
    flush(k + 1)
    traces = []
    for i in range(B):
        buf = bufs[i]
        if used[i] < ns[i]:
            buf = buf[:, : int(used[i])].copy()
        traces.append({c: buf[j] for j, c in enumerate(CHANNELS)})
    steps = [int(v) for v in plant.physics_steps.tolist()]
    return traces, reasons, steps
