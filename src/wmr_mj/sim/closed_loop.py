"""The closed loop of a batch, one control period at a time.

Each control period ``k`` (time ``t_k = k control_dt``) the loop reads the sensors, takes the
reference sample (computed for the whole run before the first period), asks the controllers
for torques, records the sample (truth, measurement, controller internals, the torques about
to be applied), tests it (:mod:`.stops`), applies the torques and advances the plant by one
control period. The controllers never read truth; truth goes only to the trace.

One loop serves every batch size: a batch of one runs on floats (its plant, sensors,
reference and controllers), a larger batch on (B,) arrays, through the same code (the laws
are written over :mod:`wmr_mj.ops`, with the same bits either way); which one is chosen once,
when the loop is built. Members of one controller factory next to each other share one
batched controller. A member that stops, stops alone: its trace ends at that sample, and the
plant leaves it where it was.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable, Mapping, Sequence
from typing import Any

import numpy as np

from .. import ops
from ..control import registry
from ..errors import InputError
from ..kinematics import tracking_error
from ..loop_observers import Observer, Schedule
from ..reference import make_reference
from ..scenario import Scenario
from ..sensors import Sensors
from ..types import INTERNAL_CHANNELS, BatchRef, RefSample
from .plant import build_group
from .stops import Stops
from .trace import CHANNELS, TraceWriter, as_batch, as_scalar, sample, take_measurement, take_ref

Progress = Callable[[float], None]


def periods(scenario: Scenario) -> int:
    """Control periods of a scenario's run (at least one)."""
    return max(1, round(scenario.duration / scenario.plant.control_dt))


def controller_params(scenario: Scenario, name: str) -> Any:
    """Controller ``name``'s parameters in ``scenario`` (its defaults if it has no table)."""
    params = scenario.controller.params.get(name)
    return params if params is not None else registry.get(name).params_cls()


def references(scenarios: Sequence[Scenario], lengths: Sequence[int], dt: float) -> Any:
    """Each member's reference on its time grid: period ``k`` -> its sample for every member.

    Computed before the first period: a lone member's as :class:`RefSample` floats, a batch's
    in one (7, periods, B) block a member at a time, sampled as :class:`BatchRef`.
    """
    N = max(lengths)
    t_grid = np.arange(N) * dt
    if len(scenarios) == 1:
        table = make_reference(scenarios[0].reference).table(t_grid)  # 7 arrays of N
        return list(map(RefSample, t_grid.tolist(), *(c.tolist() for c in table))).__getitem__
    R = np.full((7, N, len(scenarios)), np.nan)
    for i, (s, n) in enumerate(zip(scenarios, lengths, strict=True)):
        R[:, :n, i] = np.array(make_reference(s.reference).table(t_grid[:n]))
    return lambda k: BatchRef(k * dt, *R[:, k])


def _same(meas: Any) -> Any:
    """Ideal sensors of a lone member: the plant's measurement as it is."""
    return meas


class Controllers:
    """The controllers of a batch: one batched controller a run of members of one factory.

    Controllers registered with one factory (``paper``, ``uncompensated``, ``no_dob``,
    ``paper_tc``) share it: their members, next to each other, are one batched controller.
    Their internals are the common ones (:data:`wmr_mj.types.INTERNAL_CHANNELS`) and then
    the channels the batch's controllers declared (:attr:`extra`), NaN where a member's
    controller has none.

    Args:
        scenarios: the members.
        names: each member's controller; members of one factory should sit next to each other
            (each run of one factory is one batched controller).
        control_dt: the control period, s.

    Attributes:
        extra: the declared channels of the batch's controllers, in their order of first
            appearance.
        channels: each member's declared channels (those of its controller).
    """

    def __init__(self, scenarios: Sequence[Scenario], names: Sequence[str], control_dt: float):
        B = len(scenarios)
        self.size = B
        self.subs: list[tuple[Any, slice | None]] = []
        specs = [registry.get(name) for name in names]
        self.channels = [tuple(spec.channels) for spec in specs]
        self.extra: tuple[str, ...] = tuple(dict.fromkeys(c for cs in self.channels for c in cs))
        taken = set(CHANNELS).intersection(self.extra)
        if taken:
            who = next(s.name for s in specs if taken.intersection(s.channels))
            raise ValueError(
                f"controller {who!r} declares the channels {sorted(taken)} that every trace "
                "has already"
            )
        self.names = (*INTERNAL_CHANNELS, *self.extra)
        self._nans = (math.nan,) * len(self.names)
        # each batched controller may fill the common internals and its names' channels
        self._allowed: list[tuple[frozenset[str], list[str]]] = []
        start = 0
        for i in range(1, B + 1):
            if i == B or specs[i].factory is not specs[start].factory:
                part = range(start, i)
                params = [controller_params(scenarios[j], names[j]) for j in part]
                ctrl = specs[start].factory(params, [scenarios[j].robot for j in part], control_dt)
                self.subs.append((ctrl, None if i - start == B else slice(start, i)))
                mine = {c for j in part for c in self.channels[j]}
                own = list(dict.fromkeys(names[j] for j in part))
                self._allowed.append((frozenset(INTERNAL_CHANNELS).union(mine), own))
                start = i
        self._internals = np.full((len(self.names), B), np.nan)
        if B == 1:
            self._one = self.subs[0][0]

    def reset(self, meas: Any, ref: Any) -> None:
        """Set every controller's state for a run starting at ``meas.t``."""
        for ctrl, idx in self.subs:
            ctrl.reset(take_measurement(meas, idx), take_ref(ref, idx))

    def check_internals(self) -> None:
        """Refuse an internal that is neither a common channel nor declared by its controller.

        Raises:
            InputError: naming the controller and the channels, and how to declare them.
        """
        for (ctrl, _), (allowed, names) in zip(self.subs, self._allowed, strict=True):
            unknown = sorted(set(ctrl.internals).difference(allowed))
            if unknown:
                example = ", ".join(f"{c!r}: UNIT" for c in unknown)
                raise InputError(
                    f"controller {' / '.join(map(repr, names))}: internals {unknown} are "
                    f"neither common trace channels nor declared; declare them with "
                    f"register_controller(..., channels={{{example}}})"
                )

    def step(self, meas: Any, ref: Any) -> tuple[Any, Any, Any]:
        """``(tau_L, tau_R, internals)`` of every member (floats for a batch of one).

        ``internals`` in :attr:`names` order, NaN where a controller has none: a tuple of
        floats, or a (channels, B) array.
        """
        if self.size == 1:
            ctrl = self._one
            tau_L, tau_R = ctrl.step(meas, ref)
            # ``internals`` read after the step: a controller may replace the dict each step
            return tau_L, tau_R, tuple(map(ctrl.internals.get, self.names, self._nans))
        tau_L = np.empty(self.size)
        tau_R = np.empty(self.size)
        internals = self._internals
        names = self.names
        for ctrl, idx in self.subs:
            tl, tr = ctrl.step(take_measurement(meas, idx), take_ref(ref, idx))
            where = slice(None) if idx is None else idx
            tau_L[where] = tl
            tau_R[where] = tr
            get = ctrl.internals.get
            for j, c in enumerate(names):
                internals[j, where] = get(c, math.nan)
        return tau_L, tau_R, internals


class ClosedLoop:
    """Scenarios of one model structure run together, a control period at a time.

    :meth:`period` runs one period with the scenarios' controllers; a caller that chooses the
    torques itself (a learning environment) calls :meth:`read`, then :meth:`step` with its
    torques (and, if it used them, the controllers' :meth:`control`). Such a caller reports
    the state each period ends in: after a step it calls :meth:`read` and :meth:`state` for
    the next period and may test its position error at once
    (:meth:`~wmr_mj.sim.stops.Stops.position`).

    Args:
        scenarios: the members (one :func:`wmr_mj.plants.structure_key`).
        names: each member's controller (registered names), or None for no controllers
            (the caller passes every period's torques to :meth:`step`).
        final: hold one period more than each member's duration (its reference, and a run
            that does not end at the duration's last period), so that a caller can read the
            state after that period (:meth:`read`, :meth:`state`) and end the run itself.
        record: keep the members' traces (False: no :attr:`writer`, so no observers and
            no :meth:`results`; a caller that reads :meth:`state` needs none).

    Attributes:
        k: control periods done.
        periods: the longest member's periods.
        plant: the members' plant (:class:`wmr_mj.types.Plant`; a lone member's on floats).
        one: whether the loop runs one member on floats.
        stops: which members still run and why the others stopped.
        build_s: wall seconds spent building the plant.
        writer: the members' traces, or None (``record=False``).
    """

    def __init__(
        self,
        scenarios: Sequence[Scenario],
        names: Sequence[str] | None,
        *,
        final: bool = False,
        record: bool = True,
    ) -> None:
        self.scenarios = list(scenarios)
        B = len(self.scenarios)
        first = self.scenarios[0]
        self.dt = dt = first.plant.control_dt
        extra = 1 if final else 0
        lengths = [periods(s) + extra for s in self.scenarios]
        self.periods = max(lengths)
        start = time.perf_counter()
        self.plant: Any = build_group(self.scenarios)
        self.build_s = time.perf_counter() - start
        self.one = B == 1
        self.sensors = Sensors([s.sensors for s in self.scenarios], dt, [s.seed for s in scenarios])
        self._reference = references(self.scenarios, lengths, dt)
        self._sense: Callable[[Any], Any] = self.sensors.read
        if self.one:  # floats from the plant to the controllers, the sensors' work aside
            read = self.sensors.read
            ideal = self.sensors.ideal
            self._sense = _same if ideal else lambda meas: as_scalar(read(as_batch(meas)))
        self.controllers = None if names is None else Controllers(self.scenarios, names, dt)
        # A plant that computes its truth a block at a time records its truth's inputs
        # each period; the trace's truth channels are filled from them a block at a time.
        plant: Any = self.plant
        block = getattr(plant, "truth_block", None) if record else None
        self._inputs = None if block is None else plant.truth_inputs
        inputs = 0 if self._inputs is None else len(self._inputs())
        declared = () if self.controllers is None else self.controllers.extra
        nans = (math.nan,) * (len(INTERNAL_CHANNELS) + len(declared))
        self._nans = nans if self.one else np.full((len(nans), B), np.nan)
        self.writer = TraceWriter(lengths, block, inputs, declared) if record else None
        self.stops = Stops([s.divergence_error for s in self.scenarios], lengths)
        self.k = 0
        self._write = None if self.writer is None else self.writer.write
        self._measure, self._truth = self.plant.measure, self.plant.truth
        self._seen = -1  # the period whose truth and error :meth:`state` holds
        self._state: tuple[Any, tuple[Any, Any, Any]] = ((), (0.0, 0.0, 0.0))

    def read(self) -> tuple[Any, Any]:
        """``(measurement, reference)`` of period :attr:`k`: what a controller reads now."""
        return self._sense(self._measure()), self._reference(self.k)

    def state(self, ref: Any) -> tuple[Any, tuple[Any, Any, Any]]:
        """Period :attr:`k`'s truth and true tracking error (13) against ``ref``: what it records.

        Returns:
            ``(truth, (e_x, e_y, e_theta))`` (m, m, rad), floats for a batch of one, else
            (B,) arrays. Computed once a period: :meth:`step` of the same period reuses it
            (give it the same ``ref``, the one :meth:`read` returned).
        """
        if self._seen != self.k:
            tr = self._truth()
            error = tracking_error(tr.x, tr.y, tr.theta, ref.x_r, ref.y_r, ref.theta_r)
            self._state, self._seen = (tr, error), self.k
        return self._state

    def control(self, meas: Any, ref: Any) -> tuple[Any, Any, Any]:
        """The scenarios' controllers on period :attr:`k`: ``(tau_L, tau_R, internals)``."""
        ctrls = self.controllers
        if ctrls is None:
            raise ValueError("ClosedLoop.control: the loop was built without controllers")
        if self.k == 0:
            ctrls.reset(meas, ref)
            out = ctrls.step(meas, ref)
            ctrls.check_internals()
            return out
        return ctrls.step(meas, ref)

    def step(
        self,
        tau_L: Any,
        tau_R: Any,
        meas: Any,
        ref: Any,
        internals: Any = None,
    ) -> bool:
        """Record period :attr:`k` with these torques (N m), test it, apply them, advance.

        Args:
            tau_L: left wheel torques (a float for a batch of one, else (B,)).
            tau_R: right wheel torques.
            meas: the period's measurement (from :meth:`read`).
            ref: the period's reference sample (from :meth:`read`).
            internals: the controllers' internals (from :meth:`control`); NaN if None.

        Returns:
            Whether any member still runs.
        """
        k = self.k
        dt = self.dt
        t = k * dt
        extra: Any = ()
        if self._inputs is not None:  # the truth's inputs now, the truth a block at a time
            extra = self._inputs()
            tr: Any = ()  # a sample without its truth: the trace computes it from ``extra``
            if self._seen == k:
                e_x, e_y, e_th = self._state[1]
            else:  # the pose is the first three inputs
                x, y, theta = extra[0], extra[1], extra[2]
                e_x, e_y, e_th = tracking_error(x, y, theta, ref.x_r, ref.y_r, ref.theta_r)
        elif self._seen == k:
            tr, (e_x, e_y, e_th) = self._state
        else:
            tr = self._truth()
            e_x, e_y, e_th = tracking_error(tr.x, tr.y, tr.theta, ref.x_r, ref.y_r, ref.theta_r)
        write = self._write
        if write is not None:
            if internals is None:
                internals = self._nans
            write(sample(t, tr, ref, (e_x, e_y, e_th), (tau_L, tau_R), meas, internals), extra)
        self.k = k + 1
        stops = self.stops
        if not stops.control(k, t, tau_L, tau_R, ops.sqrt(e_x * e_x + e_y * e_y)):
            return False
        plant, active = self.plant, stops.active
        plant.apply(ops.where(active, tau_L, 0.0), ops.where(active, tau_R, 0.0))
        plant.advance(dt, active)
        problems = plant.problems()
        if problems:
            stops.plant(k, t + dt, problems)
        return stops.period_done(k)

    def period(self) -> bool:
        """One control period with the scenarios' controllers; whether any member still runs."""
        meas, ref = self.read()
        ctrls = self.controllers
        if ctrls is None or self.k == 0:
            tau_L, tau_R, internals = self.control(meas, ref)  # resets them (or raises)
        else:
            tau_L, tau_R, internals = ctrls.step(meas, ref)
        return self.step(tau_L, tau_R, meas, ref, internals)

    def run(
        self,
        progress: Progress | None = None,
        observers: Mapping[int, Sequence[Observer]] | None = None,
    ) -> None:
        """Run every period left, until every member stopped.

        Args:
            progress: called now and then with the fraction done (0..1).
            observers: member -> hooks called every few periods with the plant and that
                member's trace so far (see :mod:`wmr_mj.loop_observers`); one that returns True
                ends its member there (not a divergence).
        """
        pairs = [(i, o) for i, obs in (observers or {}).items() for o in obs]
        channels = self._traces().channels if pairs else CHANNELS
        schedule = Schedule([o for _, o in pairs], channels, [i for i, _ in pairs])
        due = self._observe(schedule, 0)
        N = self.periods
        every = max(1, N // 50)
        period = self.period
        for k in range(self.k, N):
            running = period()
            if not running and not self._observed_end(k):
                break
            if progress is not None and k % every == 0:
                progress(k / N)
            if k + 1 == due:
                due = self._observe(schedule, k + 1)
                running = running and self.stops.any_active()
            if not running:
                break

    def _observed_end(self, k: int) -> bool:
        """Whether some member ended normally after period ``k`` (its observers look once more)."""
        stops = self.stops
        return any(r is None and u == k + 1 for r, u in zip(stops.reasons, stops.used, strict=True))

    def _observe(self, schedule: Schedule, k: int) -> int:
        """Call the observers due after ``k`` periods; end the members they ask to end."""
        stops = self.stops

        def buffer(i: int) -> np.ndarray | None:
            # members that diverged or ended before ``k`` are not looked at again
            looked_at = stops.reasons[i] is None and stops.used[i] >= k
            return self._traces().buffer(i) if looked_at else None

        due, ended = schedule.fire_members(k, self.plant, buffer)
        for i in ended:
            stops.end(i, k)
        return due

    def _traces(self) -> TraceWriter:
        if self.writer is None:
            raise ValueError("ClosedLoop: built with record=False, it keeps no traces")
        return self.writer

    def results(self) -> tuple[list[dict[str, np.ndarray]], list[str | None]]:
        """Every member's trace and divergence reason (call when done)."""
        stops = self.stops
        writer = self._traces()
        ctrls = self.controllers
        if ctrls is not None:
            ctrls.check_internals()  # one that appeared after the first period is not lost
        keep = None if ctrls is None else [(*CHANNELS, *own) for own in ctrls.channels]
        traces = [
            writer.trace(i, stops.used[i], None if keep is None else keep[i])
            for i in range(stops.size)
        ]
        return traces, list(stops.reasons)

    def physics_steps(self) -> list[int]:
        """Physics steps each member took."""
        return [int(v) for v in np.atleast_1d(self.plant.physics_steps).tolist()]
