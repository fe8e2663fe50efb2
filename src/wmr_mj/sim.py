"""The closed loop: plant, sensors, reference and controller at the control rate, and the trace.

Each control period ``k`` (time ``t_k = k control_dt``) the loop reads the sensors, samples
the reference, asks the controller for torques, records the sample (truth, measurement,
controller internals, the torques about to be applied), applies the torques and advances the
plant by one control period. The controller never reads truth; truth goes only to the trace.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field

import numpy as np

from . import metrics as metrics_mod
from .control import registry
from .errors import InputError
from .kinematics import tracking_error
from .observe import NEVER, Observer, Schedule
from .reference import make_reference
from .scenario import Scenario
from .sensors import Sensors
from .types import INTERNAL_CHANNELS, Plant

CHANNELS: tuple[str, ...] = (
    "t",
    "x", "y", "theta",
    "x_r", "y_r", "theta_r", "v_r", "omega_r",
    "e_x", "e_y", "e_theta",
    "v", "omega", "skid_u",
    "tau_L", "tau_R",
    "psi_L", "psi_R",
    "slip_L", "slip_R",
    "mu_L", "mu_R",
    "normal_L", "normal_R",
    "contact_L", "contact_R",
    "Fx_L", "Fx_R", "Fy_L", "Fy_R", "slip_angle_L", "slip_angle_R",
    *INTERNAL_CHANNELS,
)  # fmt: skip
"""Trace channels, SI units: see the README's table. Truth: x..theta, v, omega, skid_u, slip_*,
mu_*, normal_*, contact_* (1.0/0.0), Fx_*, Fy_* (tangential wheel forces), slip_angle_*.
Measurement: psi_* (encoder rates). Controller: tau_* (commanded, saturated), and the internals
(NaN where a controller has none)."""


_BLOCK = 512
"""Control periods of samples collected before they are written into the trace buffer."""


def _flush(buf: np.ndarray, block: list[float], k0: int) -> int:
    """Write the rows collected in ``block`` into ``buf`` from column ``k0``; empty ``block``.

    Args:
        buf: the trace buffer, one row a channel of :data:`CHANNELS`, one column a period.
        block: samples of consecutive periods, each ``len(CHANNELS)`` values in channel order.
        k0: the period of ``block``'s first sample.

    Returns:
        The period after the last one written.
    """
    rows = len(block) // buf.shape[0]
    if rows:
        flat = np.fromiter(block, np.float64, len(block))
        buf[:, k0 : k0 + rows] = flat.reshape(rows, buf.shape[0]).T
        block.clear()
    return k0 + rows


@dataclass
class Run:
    """The result of one simulation.

    Attributes:
        scenario: the scenario that was run.
        controller: the controller's registered name.
        trace: channel name -> array, all the same length (one sample per control period).
        metrics: name -> value, see :data:`wmr_mj.metrics.METRIC_NAMES`.
        diverged_reason: why the run stopped early, or None.
    """

    scenario: Scenario
    controller: str
    trace: dict[str, np.ndarray]
    metrics: dict[str, float | bool] = field(default_factory=dict)
    diverged_reason: str | None = None


def build_plant(scenario: Scenario) -> Plant:
    """The plant a scenario names, at its initial pose."""
    p = scenario.plant
    if p.kind == "ideal":
        from .plants.ideal import IdealPlant

        return IdealPlant(scenario.plant_robot, p.ideal, p.physics_dt, scenario.initial)
    from .plants.mujoco import MujocoPlant

    return MujocoPlant(
        scenario.plant_robot, scenario.terrain, p.mujoco, p.physics_dt, scenario.initial
    )


def simulate(
    scenario: Scenario,
    controller: str | None = None,
    progress: Callable[[float], None] | None = None,
    observers: Sequence[Observer] = (),
) -> Run:
    """Run a scenario's closed loop.

    Args:
        scenario: the experiment (see :func:`wmr_mj.load_scenario`).
        controller: a registered controller name; overrides ``scenario.controller.kind``. The
            controller uses its own parameter table of the scenario.
        progress: called now and then with the fraction done (0..1).
        observers: hooks called every few control periods with the plant and the trace so
            far (live streaming, camera frames, a viewer; see :mod:`wmr_mj.observe`).

    Returns:
        The :class:`Run`. A run that diverges (non-finite state, a solver warning, position
        error beyond ``scenario.divergence_error``) stops there, keeps the trace so far and
        reports ``diverged``.
    """
    name = controller or scenario.controller.kind
    spec = registry.get(name)
    params = scenario.controller.params.get(name)
    if params is None:
        raise InputError(f"{scenario.source}: controller.{name}: no parameters")
    dt = scenario.plant.control_dt
    plant = build_plant(scenario)
    ctrl = spec.factory(params, scenario.robot, dt)
    reference = make_reference(scenario.reference)
    sensors = Sensors(scenario.sensors, dt, scenario.seed)
    n = max(1, round(scenario.duration / dt))
    width = len(CHANNELS)
    buf = np.full((width, n), np.nan)
    limit_err = scenario.divergence_error
    reason: str | None = None
    wall0 = time.perf_counter()
    every = max(1, n // 50)
    # Hoisted out of the loop: bound methods and constants, looked up once.
    read, at, step, truth = sensors.read, reference.at, ctrl.step, plant.truth
    apply, advance, problem = plant.apply, plant.advance, plant.problem
    get_internal = ctrl.internals.get
    nans = (math.nan,) * len(INTERNAL_CHANNELS)  # get(channel, nan) for each, by map
    hypot, isfinite = math.hypot, math.isfinite
    # Samples go into a flat list, row after row, and into ``buf`` a block at a time: one
    # numpy conversion a block instead of a strided column write every period.
    block: list[float] = []
    extend = block.extend
    k0 = 0  # the first period in ``block``
    k = 0
    schedule = Schedule(observers, CHANNELS)
    due = schedule.fire(0, plant, buf)
    for k in range(n):
        t = k * dt
        meas = read(plant)
        ref = at(t)
        if k == 0:
            ctrl.reset(meas, ref)
        tau_L, tau_R = step(meas, ref)
        tr = truth()
        e_x, e_y, e_th = tracking_error(tr.x, tr.y, tr.theta, ref.x_r, ref.y_r, ref.theta_r)
        extend((
            t, tr.x, tr.y, tr.theta, ref.x_r, ref.y_r, ref.theta_r, ref.v_r, ref.omega_r,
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
        if hypot(e_x, e_y) > limit_err:
            reason = f"position error {hypot(e_x, e_y):.2f} m > {limit_err} m at t={t:.3f} s"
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
    # The channels are rows of the buffer: views, no copy.
    trace = {c: buf[i] for i, c in enumerate(CHANNELS)}
    wall = time.perf_counter() - wall0
    if progress is not None:
        progress(1.0)
    metrics = metrics_mod.compute(
        trace,
        eval_window=scenario.eval_window,
        control_dt=dt,
        torque_limit=scenario.robot.torque_limit,
        settling_threshold=scenario.settling_threshold,
        diverged=reason is not None,
        wall_time_s=wall,
        physics_steps=plant.physics_steps,
    )
    return Run(scenario, name, trace, metrics, reason)
