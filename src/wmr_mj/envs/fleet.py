"""Robots driven one control period at a time from outside: the environments' engine.

A :class:`Fleet` holds ``B`` slots, each running one episode of one ensemble member. The
members that start together (a reset of several slots at once) form a *cohort*: one
:class:`~wmr_mj.sim.closed_loop.ClosedLoop` (with the residual base controller, if any), on
the batched plant or, for a cohort of one, on the scalar plant with floats, as a lone
``simulate`` runs. A member's numbers do not depend on the cohort it runs in (the plants'
and laws' guarantee), so a slot follows the single environment bit for bit whatever the
other slots do. A cohort whose slots have all ended or moved on is dropped.

A step is the closed loop's control period with the action in place of the controller
(torques ``a * limit``, plus the base controller's with ``residual``), followed by a look at
the period it ends in: the measurement the next observation holds, the truth and true
tracking error the reward and ``info`` report, and the position-error test, made there so
that the step that takes a member too far ends its episode.
"""

from __future__ import annotations

import functools
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np

from .. import ops
from ..control import registry
from ..control.policy_input import SIZE, observe
from ..experiments.ensemble import member as ensemble_member
from ..scenario import Scenario
from ..sim.closed_loop import ClosedLoop, periods
from ..types import Truth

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


def _flags(active: Any, n: int) -> np.ndarray:
    """A loop's ``stops.active`` (a bool for a batch of one) as a fresh (n,) bool array."""
    return np.array(active, dtype=bool).reshape(n)


def _column(value: Any) -> np.ndarray:
    """A float (a cohort of one) or a (B,) array as a float64 (B,) array."""
    return np.asarray(value, dtype=np.float64).reshape(-1)


class _Cohort:
    """Members started together: their closed loop, and the period it stands at."""

    def __init__(self, slots: np.ndarray, scenarios: list[Scenario], residual: str | None):
        self.slots = slots
        self.held = len(slots)  # slots still running this cohort's episodes
        names = None if residual is None else [residual] * len(scenarios)
        # the traces stay unrecorded: an episode reports each step's state, not a trace
        self.loop = ClosedLoop(scenarios, names, final=True, record=False)
        self.limit = np.array([s.robot.torque_limit for s in scenarios])
        self.meas, self.ref = self.loop.read()

    def look(self) -> tuple[Any, tuple[Any, Any, Any]]:
        """Truth and true tracking error of the period the loop stands at."""
        return self.loop.state(self.ref)


class Fleet:
    """``size`` slots driven by actions (see the module's docstring).

    Args:
        scenario: the nominal scenario; each episode runs one of its ensemble members.
        size: number of slots.
        residual: a registered controller whose torques the action corrects, or None (the
            action is the torque).
        reward: the reward's weights.
        draw: member index -> its scenario (default: the scenario's ensemble member; a
            family's draws with ``family=``).

    Attributes:
        dt: control period, s.
        periods: control periods an episode lasts unless it ends early.
        member: each slot's current ensemble member, (size,) int64.
        prev: each slot's previous action, (size, 2).
    """

    def __init__(
        self,
        scenario: Scenario,
        size: int,
        residual: str | None,
        reward: RewardWeights,
        draw: Callable[[int], Scenario] | None = None,
    ) -> None:
        if residual is not None:
            registry.get(residual)  # an unknown name fails here, listing the valid ones
        self.scenario = scenario
        self.draw = draw if draw is not None else functools.partial(ensemble_member, scenario)
        self.size = size
        self.residual = residual
        self.reward = reward
        self.dt = scenario.plant.control_dt
        self.periods = periods(scenario)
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
        scenarios = [self.draw(int(k)) for k in members]
        idx = np.array(slots, dtype=np.int64)
        c = _Cohort(idx, scenarios, self.residual)
        self._cohorts.append(c)
        for j, i in enumerate(slots):
            self._cohort[i] = c
            self._pos[i] = j
        self.member[idx] = members
        self.prev[idx] = 0.0
        zero = np.zeros(len(slots))
        info = self._info(c, *c.look(), zero, zero)
        return observe(c.meas, c.ref, zero, zero), info

    def _leave(self, slot: int) -> None:
        c = self._cohort[slot]
        if c is None:
            return
        c.loop.stops.end(int(self._pos[slot]), c.loop.k)
        self._cohort[slot] = None
        c.held -= 1
        if c.held == 0:
            self._cohorts.remove(c)

    def step(self, action: np.ndarray) -> tuple[Any, ...]:
        """Advance every slot whose episode runs one control period under ``action``, (size, 2).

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
            go = _flags(c.loop.stops.active, len(c.slots))
            if not go.any():
                continue
            o, r, te, tr, inf = self._step_cohort(c, a[c.slots], go)
            rows = c.slots[go]
            obs[rows], reward[rows], term[rows], trunc[rows] = o[go], r[go], te[go], tr[go]
            for key in INFO_KEYS:
                info[key][rows] = inf[key][go]
            for j in np.flatnonzero(go & te).tolist():
                reasons[int(c.slots[j])] = str(c.loop.stops.reasons[j])
            self.prev[rows] = a[c.slots][go]
            for j in np.flatnonzero(go & (te | tr)).tolist():
                self._leave(int(c.slots[j]))
        return obs, reward, term, trunc, info, reasons

    def _step_cohort(self, c: _Cohort, a: np.ndarray, go: np.ndarray) -> tuple[Any, ...]:
        """One period of cohort ``c`` (members ``go`` running) under actions ``a``, (B, 2)."""
        loop, lim = c.loop, c.limit
        B = len(c.slots)
        a_L, a_R = a[:, 0], a[:, 1]
        if loop.controllers is not None:
            b_L, b_R, internals = loop.control(c.meas, c.ref)
            tau_L = np.clip(b_L + a_L * lim, -lim, lim)
            tau_R = np.clip(b_R + a_R * lim, -lim, lim)
            extra: tuple[Any, ...] = (internals,)
        else:
            tau_L, tau_R, extra = a_L * lim, a_R * lim, ()
        if loop.one:
            loop.step(float(tau_L[0]), float(tau_R[0]), c.meas, c.ref, *extra)
        else:
            loop.step(tau_L, tau_R, c.meas, c.ref, *extra)
        # a non-finite command never reaches the plant: the loop stops its member instead
        sent = np.isfinite(tau_L) & np.isfinite(tau_R)
        tau_L, tau_R = np.where(sent, tau_L, 0.0), np.where(sent, tau_R, 0.0)
        c.meas, c.ref = loop.read()
        tr, (e_x, e_y, e_th) = c.look()
        e2 = e_x * e_x + e_y * e_y
        loop.stops.position(loop.k, loop.k * self.dt, ops.sqrt(e2))
        u_L, u_R = tau_L / lim, tau_R / lim
        w = self.reward
        reward = -(w.position * e2 + w.heading * (e_th * e_th) + w.effort * (u_L * u_L + u_R * u_R))
        term = go & ~_flags(loop.stops.active, B)
        trunc = np.full(B, loop.k >= self.periods)
        info = self._info(c, tr, (e_x, e_y, e_th), tau_L, tau_R)
        return observe(c.meas, c.ref, a_L, a_R), _column(reward), term, trunc, info

    def _info(
        self,
        c: _Cohort,
        tr: Any,
        error: tuple[Any, Any, Any],
        tau_L: np.ndarray,
        tau_R: np.ndarray,
    ) -> dict[str, np.ndarray]:
        B = len(c.slots)
        out = {"t": np.full(B, c.loop.k * self.dt), "member": self.member[c.slots].astype(float)}
        for key in TRUTH:
            out[key] = _column(getattr(tr, key))
        out["e_x"], out["e_y"], out["e_theta"] = (_column(e) for e in error)
        out["tau_L"], out["tau_R"] = _column(tau_L), _column(tau_R)
        return out

    def render_target(self, slot: int) -> Any:
        """The scalar plant (``model``, ``data``) of a lone slot's cohort, or None."""
        c = self._cohort[slot]
        return None if c is None or not c.loop.one else c.loop.plant

    def close(self) -> None:
        """Drop every cohort (plants and their MuJoCo data)."""
        self._cohorts.clear()
        self._cohort = [None] * self.size
