"""Robots driven one control period at a time from outside: the environments' engine.

A :class:`Fleet` holds ``B`` slots, each running one episode of one ensemble member. The
members that start together (a reset of several slots at once) form a *cohort* and share
one batched plant (:func:`wmr_mj.plants.build_batch`), one :class:`~wmr_mj.sensors.Sensors`
and, with a residual base, one batched controller; a cohort of one runs on its scalar plant
(:func:`wmr_mj.sim.plant.build_plant`), as a lone ``simulate`` does. A member's numbers do
not depend on the cohort it runs in (the plants' and laws' guarantee), so a slot follows the
single environment bit for bit whatever the other slots do. A cohort whose slots have all
ended or moved on is dropped.

Each step does what the closed loop (:mod:`wmr_mj.sim.loop`) does in one control period,
with the action in place of the controller: the torques ``a * limit`` (plus the base
controller's with ``residual``), the plant advanced one control period, the sensors read,
the truth and the true tracking error taken, the scenario's divergence tests applied.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from ..control import registry
from ..control.observation import SIZE, observe
from ..experiments.ensemble import member as ensemble_member
from ..kinematics import tracking_error
from ..plants import build_batch
from ..reference import make_reference
from ..scenario import Scenario
from ..sensors import Sensors
from ..sim.plant import build_plant
from ..types import BatchMeasurement, BatchRef, BatchTruth, Measurement, Plant, RefSample, Truth

TRUTH: tuple[str, ...] = Truth._fields
"""The truth channels each step reports (the trace's, :class:`wmr_mj.types.Truth`)."""

INFO_KEYS: tuple[str, ...] = (
    "t", "member", *TRUTH, "e_x", "e_y", "e_theta", "tau_L", "tau_R",
)  # fmt: skip
"""The keys of every step's ``info``: time (s), ensemble member, the truth channels, the
true tracking error (13) (m, m, rad) and the torques applied over the step (N m)."""


@dataclass(frozen=True)
class RewardWeights:
    """The reward of a step: ``-(position e_p^2 + heading e_theta^2 + effort (u_L^2 + u_R^2))``.

    ``e_p`` is the true position error (m) and ``e_theta`` the true heading error (rad) at
    the end of the step; ``u_L``, ``u_R`` the torques applied over the step as fractions of
    the torque limit.

    Attributes:
        position: weight of the squared position error, 1/m^2.
        heading: weight of the squared heading error, 1/rad^2.
        effort: weight of the squared torque fractions, -.
    """

    position: float = 1.0
    heading: float = 0.1
    effort: float = 0.001


class _Lone:
    """A scalar :class:`~wmr_mj.types.Plant` behind the batch interface, on (1,) arrays."""

    def __init__(self, plant: Plant) -> None:
        self.plant = plant

    def measure(self) -> BatchMeasurement:
        m = self.plant.measure()
        return BatchMeasurement(m.t, *(np.array([v]) for v in m[1:]))

    def truth(self) -> BatchTruth:
        return BatchTruth(*(np.array([float(v)]) for v in self.plant.truth()))

    def apply(self, tau_L: np.ndarray, tau_R: np.ndarray) -> None:
        self.plant.apply(float(tau_L[0]), float(tau_R[0]))

    def advance(self, dt: float, active: np.ndarray) -> None:
        if active[0]:
            self.plant.advance(dt)

    def problems(self) -> dict[int, str]:
        issue = self.plant.problem()
        return {} if issue is None else {0: issue}


def _scalar_meas(m: BatchMeasurement) -> Measurement:
    return Measurement(m.t, *(float(getattr(m, f)[0]) for f in Measurement._fields[1:]))


class _Cohort:
    """Members started together: their plant, sensors, base controller, period index."""

    def __init__(self, fleet: Fleet, slots: np.ndarray, scenarios: list[Scenario]) -> None:
        self.slots = slots
        self.scenarios = scenarios
        B = len(scenarios)
        s0 = scenarios[0]
        self.lone = B == 1
        self.scalar: Plant | None = build_plant(s0) if self.lone else None
        self.plant: Any = _Lone(self.scalar) if self.scalar is not None else build_batch(scenarios)
        self.sensors = Sensors(
            [s.sensors for s in scenarios], fleet.dt, [s.seed for s in scenarios]
        )
        self.limit = np.array([s.robot.torque_limit for s in scenarios])
        self.divergence = np.array([s.divergence_error for s in scenarios])
        self.active = np.ones(B, dtype=bool)
        self.k = 0
        self.fleet = fleet
        self.meas = self.sensors.read(self.plant.measure())
        self.base: Any = None
        if fleet.residual is not None:
            name = fleet.residual
            params = [
                s.controller.params.get(name) or registry.get(name).params_cls() for s in scenarios
            ]
            self.base = registry.get(name).factory(params, [s.robot for s in scenarios], fleet.dt)
            m, r = self.inputs()
            self.base.reset(m, r)

    def inputs(self) -> tuple[Any, Any]:
        """The measurement and reference sample the base controller reads now."""
        f, k = self.fleet, self.k
        t = k * f.dt
        if self.lone:
            return _scalar_meas(self.meas), RefSample(t, *f.ref_rows[k])
        B = len(self.scenarios)
        return self.meas, BatchRef(t, *(np.full(B, v) for v in f.ref_rows[k]))

    def ref(self) -> BatchRef:
        """The reference sample now, broadcast to the cohort."""
        f, k = self.fleet, self.k
        return BatchRef(k * f.dt, *(np.full(len(self.slots), v) for v in f.ref_rows[k]))


class Fleet:
    """``size`` slots driven by actions (see the module's docstring).

    Args:
        scenario: the nominal scenario; each episode runs one of its ensemble members.
        size: number of slots.
        residual: a registered controller whose torques the action corrects, or None (the
            action is the torque).
        reward: the reward's weights.

    Attributes:
        dt: control period, s.
        periods: control periods an episode lasts unless it ends early.
        member: each slot's current ensemble member, (size,) int64.
        prev: each slot's previous action, (size, 2).
    """

    def __init__(
        self, scenario: Scenario, size: int, residual: str | None, reward: RewardWeights
    ) -> None:
        if residual is not None:
            registry.get(residual)  # an unknown name fails here, listing the valid ones
        self.scenario = scenario
        self.size = size
        self.residual = residual
        self.reward = reward
        self.dt = scenario.plant.control_dt
        self.periods = max(1, round(scenario.duration / self.dt))
        t = np.arange(self.periods + 1) * self.dt
        table = np.array(make_reference(scenario.reference).table(t))  # (7, periods + 1)
        self.ref_rows: list[list[float]] = table.T.tolist()
        self.member = np.zeros(size, dtype=np.int64)
        self.prev = np.zeros((size, 2))
        self._cohort: list[_Cohort | None] = [None] * size
        self._pos = np.zeros(size, dtype=np.int64)
        self._cohorts: list[_Cohort] = []

    def start(self, slots: list[int], members: list[int]) -> tuple[np.ndarray, dict[str, Any]]:
        """Start an episode of member ``members[j]`` in slot ``slots[j]``, all as one cohort.

        Returns:
            ``(obs, info)``: the slots' observations, (len(slots), SIZE), and their infos
            (each key a (len(slots),) array).
        """
        for i in slots:
            self._leave(i)
        scenarios = [ensemble_member(self.scenario, int(k)) for k in members]
        idx = np.array(slots, dtype=np.int64)
        c = _Cohort(self, idx, scenarios)
        self._cohorts.append(c)
        for j, i in enumerate(slots):
            self._cohort[i] = c
            self._pos[i] = j
        self.member[idx] = members
        self.prev[idx] = 0.0
        zero = np.zeros(len(slots))
        info = self._info(c, c.plant.truth(), c.ref(), zero, zero)
        return observe(c.meas, c.ref(), zero, zero), info

    def _leave(self, slot: int) -> None:
        c = self._cohort[slot]
        if c is None:
            return
        c.active[self._pos[slot]] = False
        self._cohort[slot] = None
        if not c.active.any():
            self._cohorts.remove(c)

    def step(self, action: np.ndarray, running: np.ndarray) -> tuple[Any, ...]:
        """Advance the ``running`` slots one control period under ``action``, (size, 2).

        Returns:
            ``(obs, reward, terminated, truncated, info, reasons)`` of every slot, (size, ...)
            arrays (rows of slots not running are zeros and False); ``info`` maps each key of
            :data:`INFO_KEYS` to a (size,) array; ``reasons`` maps a slot that terminated to
            why.
        """
        n = self.size
        obs = np.zeros((n, SIZE))
        reward = np.zeros(n)
        term = np.zeros(n, dtype=bool)
        trunc = np.zeros(n, dtype=bool)
        info = {key: np.zeros(n) for key in INFO_KEYS}
        reasons: dict[int, str] = {}
        a = np.clip(np.asarray(action, dtype=np.float64), -1.0, 1.0)
        for c in list(self._cohorts):
            go = c.active & running[c.slots]
            if not go.any():
                continue
            o, r, te, tr, inf, why = self._step_cohort(c, a[c.slots], go)
            rows = c.slots[go]
            obs[rows], reward[rows], term[rows], trunc[rows] = o[go], r[go], te[go], tr[go]
            for key in INFO_KEYS:
                info[key][rows] = inf[key][go]
            for j, text in why.items():
                if go[j]:
                    reasons[int(c.slots[j])] = text
            for j in np.flatnonzero(go & (te | tr)).tolist():
                self._leave(int(c.slots[j]))
        return obs, reward, term, trunc, info, reasons

    def _step_cohort(self, c: _Cohort, a: np.ndarray, go: np.ndarray) -> tuple[Any, ...]:
        dt, lim = self.dt, c.limit
        a_L, a_R = a[:, 0], a[:, 1]
        t = c.k * dt
        if c.base is not None:
            m, r = c.inputs()
            b_L, b_R = c.base.step(m, r)
            tau_L = np.clip(b_L + a_L * lim, -lim, lim)
            tau_R = np.clip(b_R + a_R * lim, -lim, lim)
        else:
            tau_L, tau_R = a_L * lim, a_R * lim
        why: dict[int, str] = {}
        bad = go & ~(np.isfinite(tau_L) & np.isfinite(tau_R))
        for j in np.flatnonzero(bad).tolist():
            why[j] = f"non-finite torque at t={t:.3f} s"
        live = go & ~bad
        tau_L, tau_R = np.where(live, tau_L, 0.0), np.where(live, tau_R, 0.0)
        c.plant.apply(tau_L, tau_R)
        c.plant.advance(dt, live)
        failed = np.zeros(len(go), dtype=bool)
        for j, issue in c.plant.problems().items():
            if live[j]:
                why[j] = f"{issue} at t={t + dt:.3f} s"
                failed[j] = True
        c.k += 1
        c.meas = c.sensors.read(c.plant.measure())
        tr, ref = c.plant.truth(), c.ref()
        info = self._info(c, tr, ref, tau_L, tau_R)
        e_x, e_y, e_th = info["e_x"], info["e_y"], info["e_theta"]
        e2 = e_x * e_x + e_y * e_y
        err = np.sqrt(e2)
        far = live & ~failed & (err > c.divergence)
        for j in np.flatnonzero(far).tolist():
            why[j] = f"position error {err[j]:.2f} m > {c.divergence[j]} m at t={t + dt:.3f} s"
        u_L, u_R = tau_L / lim, tau_R / lim
        w = self.reward
        reward = -(w.position * e2 + w.heading * (e_th * e_th) + w.effort * (u_L * u_L + u_R * u_R))
        term = bad | failed | far
        trunc = np.full(len(go), c.k >= self.periods)
        self.prev[c.slots[go]] = a[go]
        return observe(c.meas, ref, a_L, a_R), reward, term, trunc, info, why

    def _info(
        self, c: _Cohort, tr: BatchTruth, ref: BatchRef, tau_L: np.ndarray, tau_R: np.ndarray
    ) -> dict[str, np.ndarray]:
        e_x, e_y, e_th = tracking_error(tr.x, tr.y, tr.theta, ref.x_r, ref.y_r, ref.theta_r)
        B = len(c.slots)
        out = {"t": np.full(B, c.k * self.dt), "member": self.member[c.slots].astype(float)}
        for key in TRUTH:
            out[key] = np.asarray(getattr(tr, key), dtype=np.float64)
        out["e_x"], out["e_y"], out["e_theta"] = e_x, e_y, e_th
        out["tau_L"], out["tau_R"] = np.asarray(tau_L, float), np.asarray(tau_R, float)
        return out

    def render_target(self, slot: int) -> Any:
        """The scalar plant (``model``, ``data``) of a lone slot's cohort, or None."""
        c = self._cohort[slot]
        return None if c is None else c.scalar

    def close(self) -> None:
        """Drop every cohort (plants and their MuJoCo data)."""
        self._cohorts.clear()
        self._cohort = [None] * self.size
