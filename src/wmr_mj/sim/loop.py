"""Simulating scenarios: group them by model structure, run each group's closed loop, metrics.

Scenarios that share a model structure (:func:`wmr_mj.plants.structure_key`) run as one batch
of :class:`~wmr_mj.sim.closed_loop.ClosedLoop`, whatever their controllers: members of one
controller factory (``paper``, ``uncompensated``, ``no_dob`` and ``paper_tc`` have one) share
one batched controller. A batch of one runs on floats, the same laws with the same bits. A
member's numbers do not depend on the batch it ran in.
"""

from __future__ import annotations

import time
from collections.abc import Callable, Mapping, Sequence
from typing import Any

import numpy as np

from .. import metrics as metrics_mod
from ..control import registry
from ..loop_observers import Observer
from ..scenario import Scenario
from .closed_loop import ClosedLoop, periods
from .plant import structure_key
from .trace import Run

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
            far (live streaming, camera frames, a viewer; see :mod:`wmr_mj.loop_observers`).

    Returns:
        The :class:`Run`. A run that diverges (non-finite torque, a plant problem, position
        error beyond ``scenario.divergence_error``) stops there, keeps the trace so far and
        reports ``diverged``.

    Raises:
        TypeError: ``scenario`` is not a Scenario or ``controller`` not a str.
    """
    if not isinstance(scenario, Scenario):
        raise TypeError(f"simulate: scenario must be a Scenario, got {type(scenario).__name__}")
    if controller is not None and not isinstance(controller, str):
        raise TypeError(
            f"simulate: controller must be a str or None, got {type(controller).__name__}"
        )
    return simulate_batch([scenario], controller, progress, {0: tuple(observers)})[0]


def simulate_batch(
    scenarios: Sequence[Scenario],
    controller: str | Sequence[str] | None = None,
    progress: Progress | None = None,
    observers: Mapping[int, Sequence[Observer]] | None = None,
) -> list[Run]:
    """Run scenarios together, in batches of the same model structure.

    Args:
        scenarios: the experiments; they may differ in anything, those of one structure
            (:func:`wmr_mj.plants.structure_key`) run as one batch.
        controller: a registered controller name for every member, or one name a scenario;
            None: each scenario's ``controller.kind``.
        progress: called now and then with the fraction done (0..1).
        observers: scenario index -> hooks that watch that member as it runs (see
            :mod:`wmr_mj.loop_observers`; a member of a batch hands them the batched plant).

    Returns:
        One :class:`Run` a scenario, in the order given. A member's numbers do not depend on
        the batch it ran in.

    Raises:
        TypeError: arguments of the wrong type (naming the argument).
        InputError: an unknown controller name.
    """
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
    names = _names(scenarios, controller)
    for name in dict.fromkeys(names):
        registry.get(name)  # unknown names fail before anything runs
    watched = dict(observers or {})
    groups: dict[Any, list[int]] = {}
    for i, s in enumerate(scenarios):
        groups.setdefault(structure_key(s), []).append(i)
    runs: list[Run | None] = [None] * len(scenarios)
    total = sum(periods(s) for s in scenarios) or 1
    done = 0
    for members in groups.values():
        # members of one controller factory next to each other: one batched controller each
        # (by identity, as Controllers groups them: factories need not be hashable)
        kind = {i: id(registry.get(names[i]).factory) for i in members}
        first: dict[int, int] = {}
        for i in members:
            first.setdefault(kind[i], len(first))
        members.sort(key=lambda i: first[kind[i]])
        share = sum(periods(scenarios[i]) for i in members)
        sub = _sub_progress(progress, done / total, share / total)
        looks = {j: watched[i] for j, i in enumerate(members) if watched.get(i)}
        out = _run_group([scenarios[i] for i in members], [names[i] for i in members], sub, looks)
        for i, run in zip(members, out, strict=True):
            runs[i] = run
        done += share
    if progress is not None:
        progress(1.0)
    return [r for r in runs if r is not None]


def _names(scenarios: Sequence[Scenario], controller: str | Sequence[str] | None) -> list[str]:
    """Each scenario's controller name (``controller`` checked)."""
    if controller is None:
        return [s.controller.kind for s in scenarios]
    if isinstance(controller, str):
        return [controller] * len(scenarios)
    if not isinstance(controller, Sequence) or not all(isinstance(c, str) for c in controller):
        raise TypeError(
            "simulate_batch: controller must be a str, a sequence of str or None, got "
            f"{type(controller).__name__}"
        )
    if len(controller) != len(scenarios):
        raise TypeError(
            f"simulate_batch: controller has {len(controller)} names for {len(scenarios)} "
            "scenarios; expected one a scenario"
        )
    return list(controller)


def _sub_progress(progress: Progress | None, start: float, share: float) -> Progress | None:
    if progress is None:
        return None
    return lambda f: progress(start + share * f)


def _run_group(
    scenarios: list[Scenario],
    names: list[str],
    progress: Progress | None,
    observers: Mapping[int, Sequence[Observer]],
) -> list[Run]:
    wall0 = time.perf_counter()
    loop = ClosedLoop(scenarios, names)
    loop.run(progress, observers)
    traces, reasons = loop.results()
    # the batch's wall time but the plant's build, shared by its members
    wall = (time.perf_counter() - wall0 - loop.build_s) / len(scenarios)
    metrics = _metrics(scenarios, traces, reasons, loop.physics_steps(), wall)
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
