"""Speed and memory of the closed loop against bare MuJoCo stepping (issue 7).

Run: ``python benchmarks/bench.py`` (about ten minutes on two cores; ``--quick`` for one
repeat of everything and no suite). Options: ``--repeats N`` (loop timings, default 7),
``--suite-repeats N`` (default 3), ``--no-suite``, ``--no-memory``.

Measured side by side in one process on the bundled ``dry_circle`` (500 Hz control, 1 kHz
physics, 20 s simulated, 20,000 physics steps):

* **bare**: ``mj_step`` for the same number of steps on the model the plant builds, from the
  plant's settled state in a fresh ``MjData``: (a) batched at rest, ``mj_step(m, d, n)``, the
  floor; (b) replaying the closed loop's torques, one ``mj_step(m, d, 2)`` a control period,
  so the contacts do the same work as in the run. Ratios are to (b).
* **loop**: ``simulate(scenario)`` (plant build and settling included; the loop alone is its
  ``wall_time_s`` metric); **loop + recording**: the same plus ``write_recording`` to a
  temporary file. A what-if of the loop alone: a :class:`NullPlant` that costs nothing (the
  loop's own overhead: sensors, reference, controller, trace).
* **controller**: ``ctrl.step`` alone over the run's recorded measurements and references, in
  microseconds a control step; likewise ``reference.at`` and the plant's parts (``advance``
  beyond bare physics, ``measure``, ``truth``, ``problem``), which gives each part's share;
  then pieces of those plant calls timed alone (:func:`plant_details`).
* **paper_ideal**: ``simulate`` of the ideal-plant scenario (10 s at 1 kHz control).
* **suite**: ``run_ensembles`` (nominal members) over the ``ci`` suite (or the fallback list below)
  with 1 and 2 worker processes, and the scaling ratio.
* **memory**: peak resident memory (``ru_maxrss``) of a 60 s and a 600 s ``dry_circle`` run,
  each in a fresh subprocess (``--set duration=...``), against the size of its trace.

Timings are medians of interleaved repeats (the configurations take turns, so load from
other processes on a shared machine hits them alike); the spread printed beside a median is
(max - min) / median. The load average is printed before and after: on a shared two-core
machine a spread of 10-20 % is normal and the suite's scaling is the figure most exposed.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import resource
import statistics
import subprocess
import sys
import tempfile
import time
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any

import mujoco
import numpy as np

import wmr_mj
from wmr_mj.control import registry
from wmr_mj.errors import InputError
from wmr_mj.reference import make_reference
from wmr_mj.scenario import Scenario, parse_set
from wmr_mj.sensors import Sensors
from wmr_mj.sim import build_plant, simulate
from wmr_mj.types import Measurement, RefSample

SCENARIO = "dry_circle"
FALLBACK_SCENARIOS = (
    "dry_circle",
    "wet_patch",
    "icy_patch",
    "split_mu",
    "figure_eight_wet",
    "wet_start",
)
FALLBACK_CONTROLLERS = ("paper", "paper_tc", "uncompensated", "no_dob", "kanayama_pi")
MEMORY_DURATIONS = (60.0, 600.0)  # s simulated


# ------------------------------------------------------------------------ statistics


class Timings:
    """Repeated timings by name, in seconds."""

    def __init__(self) -> None:
        self.samples: dict[str, list[float]] = {}

    def add(self, name: str, seconds: float) -> None:
        """Record one measurement."""
        self.samples.setdefault(name, []).append(seconds)

    def median(self, name: str) -> float:
        """Median of a name's measurements, s."""
        return statistics.median(self.samples[name])

    def spread(self, name: str) -> float:
        """(max - min) / median of a name's measurements."""
        s = self.samples[name]
        return (max(s) - min(s)) / statistics.median(s)


def load_average() -> str:
    """The 1, 5 and 15 minute load averages as text."""
    return " ".join(f"{x:.2f}" for x in os.getloadavg())


# ------------------------------------------------------------------------ the loop's parts


def record_inputs(scenario: Scenario) -> tuple[list[Measurement], list[RefSample], list[tuple]]:
    """Run the closed loop once and keep what the controller saw and the torques it gave.

    The same steps as :func:`wmr_mj.sim.simulate` (sensors, reference, controller, plant) without
    the trace, so the parts can be timed alone over the run's own inputs.

    Returns:
        Measurements, references and ``(tau_L, tau_R)`` of every control period.
    """
    dt = scenario.plant.control_dt
    name = scenario.controller.kind
    plant = build_plant(scenario)
    ctrl = registry.get(name).factory(scenario.controller.params[name], scenario.robot, dt)
    reference = make_reference(scenario.reference)
    sensors = Sensors(scenario.sensors, dt, scenario.seed)
    metas, refs, taus = [], [], []
    for k in range(round(scenario.duration / dt)):
        meas = sensors.read(plant)
        ref = reference.at(k * dt)
        if k == 0:
            ctrl.reset(meas, ref)
        tau = ctrl.step(meas, ref)
        metas.append(meas)
        refs.append(ref)
        taus.append(tau)
        plant.apply(*tau)
        plant.advance(dt)
    return metas, refs, taus


def time_controller(scenario: Scenario, metas: Sequence[Measurement], refs: Sequence[RefSample]):
    """A timer of ``ctrl.step`` over recorded inputs (a fresh controller each time)."""
    dt = scenario.plant.control_dt
    name = scenario.controller.kind
    spec = registry.get(name)

    def run() -> float:
        ctrl = spec.factory(scenario.controller.params[name], scenario.robot, dt)
        ctrl.reset(metas[0], refs[0])
        step = ctrl.step
        start = time.perf_counter()
        for meas, ref in zip(metas, refs, strict=True):
            step(meas, ref)
        return time.perf_counter() - start

    return run


def time_reference(scenario: Scenario, n: int) -> Callable[[], float]:
    """A timer of ``reference.at`` at every control time."""
    dt = scenario.plant.control_dt
    reference = make_reference(scenario.reference)
    times = [k * dt for k in range(n)]

    def run() -> float:
        at = reference.at
        start = time.perf_counter()
        for t in times:
            at(t)
        return time.perf_counter() - start

    return run


def time_bare(scenario: Scenario, taus: Sequence[tuple], batched: bool) -> Callable[[], float]:
    """A timer of bare ``mj_step`` on the plant's model from its settled state.

    Args:
        scenario: the scenario whose plant's model is stepped.
        taus: the closed loop's torques, one pair a control period.
        batched: one ``mj_step(m, d, n)`` call at rest (zero torque) instead of replaying
            ``taus`` with one call a control period.
    """
    plant = build_plant(scenario)
    model = plant.model  # type: ignore[attr-defined]
    data = mujoco.MjData(model)
    sub = round(scenario.plant.control_dt / scenario.plant.physics_dt)
    steps = sub * len(taus)
    step = mujoco.mj_step

    def run() -> float:
        mujoco.mj_copyData(data, model, plant.data)  # type: ignore[attr-defined]
        ctrl = data.ctrl
        if batched:
            ctrl[:] = 0.0
            start = time.perf_counter()
            step(model, data, steps)
            return time.perf_counter() - start
        start = time.perf_counter()
        for tau_L, tau_R in taus:
            ctrl[0] = tau_L
            ctrl[1] = tau_R
            step(model, data, sub)
        return time.perf_counter() - start

    return run


def time_plant(scenario: Scenario, taus: Sequence[tuple]) -> Callable[[], dict[str, float]]:
    """A timer of the plant's parts replaying the closed loop's torques (a fresh plant each time).

    Returns a function giving seconds by part: ``apply+advance``, ``measure``, ``truth`` and
    ``problem``, summed over the run.
    """
    dt = scenario.plant.control_dt
    clock = time.perf_counter

    def run() -> dict[str, float]:
        plant = build_plant(scenario)
        apply, advance, measure, truth, problem = (
            plant.apply,
            plant.advance,
            plant.measure,
            plant.truth,
            plant.problem,
        )
        t_adv = t_meas = t_truth = t_prob = 0.0
        for tau_L, tau_R in taus:
            t0 = clock()
            measure()
            t1 = clock()
            truth()
            t2 = clock()
            apply(tau_L, tau_R)
            advance(dt)
            t3 = clock()
            problem()
            t4 = clock()
            t_meas += t1 - t0
            t_truth += t2 - t1
            t_adv += t3 - t2
            t_prob += t4 - t3
        return {"apply+advance": t_adv, "measure": t_meas, "truth": t_truth, "problem": t_prob}

    return run


def time_simulate(scenario: Scenario, record: bool) -> Callable[[], float]:
    """A timer of ``simulate`` (and ``write_recording`` to a temporary file if ``record``)."""

    def run() -> float:
        with tempfile.TemporaryDirectory() as tmp:
            start = time.perf_counter()
            result = simulate(scenario)
            if record:
                wmr_mj.write_recording(str(Path(tmp) / "run.rrd"), [result])
            elapsed = time.perf_counter() - start
        if result.diverged_reason:
            raise RuntimeError(f"{scenario.name} diverged: {result.diverged_reason}")
        return elapsed

    return run


def time_loop_only(scenario: Scenario) -> Callable[[], float]:
    """A timer of the closed loop alone: ``simulate``'s own ``wall_time_s`` metric."""

    def run() -> float:
        return float(simulate(scenario).metrics["wall_time_s"])

    return run


class NullPlant:
    """A plant that costs (almost) nothing: a real plant's first sample, held for ever.

    With it, ``simulate``'s wall time is the loop's own overhead: sensors, reference,
    controller and trace, without physics.
    """

    physics_steps = 0

    def __init__(self, scenario: Scenario) -> None:
        real = build_plant(scenario)
        self._meas, self._truth = real.measure(), real.truth()

    def measure(self) -> Measurement:
        """The held measurement."""
        return self._meas

    def truth(self) -> Any:
        """The held truth."""
        return self._truth

    def apply(self, tau_L: float, tau_R: float) -> None:
        """Ignore the torques."""

    def advance(self, dt: float) -> None:
        """Do nothing."""

    def problem(self) -> None:
        """Never a problem."""


def time_null_plant(scenario: Scenario) -> Callable[[], float]:
    """A timer of the loop alone on a :class:`NullPlant`: the loop's own overhead."""
    import wmr_mj.sim as sim

    null = NullPlant(scenario)

    def run() -> float:
        real = sim.build_plant
        sim.build_plant = lambda _scenario: null  # type: ignore[assignment,return-value]
        try:
            return float(simulate(scenario).metrics["wall_time_s"])
        finally:
            sim.build_plant = real

    return run


def time_recording(scenario: Scenario) -> Callable[[], float]:
    """A timer of ``write_recording`` alone for one run of ``scenario``."""
    result = simulate(scenario)

    def run() -> float:
        with tempfile.TemporaryDirectory() as tmp:
            start = time.perf_counter()
            wmr_mj.write_recording(str(Path(tmp) / "run.rrd"), [result])
            return time.perf_counter() - start

    return run


def plant_details(scenario: Scenario, repeats: int) -> None:
    """Print the cost of pieces of the MuJoCo plant's calls and of cheaper equivalents.

    Each piece is timed alone (best of ``repeats`` batches) on a plant driven for 0.4 s, so
    the figures say where the plant's time goes and what a change would save.
    """
    from wmr_mj.types import Measurement, Truth

    plant: Any = build_plant(scenario)
    for _ in range(200):
        plant.apply(0.5, 0.7)
        plant.advance(scenario.plant.control_dt)
    d, m = plant.data, plant.model
    fresh = mujoco.MjData(m)
    mujoco.mj_copyData(fresh, m, d)
    sub = round(scenario.plant.control_dt / scenario.plant.physics_dt)
    # The constructors with the plant's own current values.
    truth_args: list[Any] = [getattr(plant.truth(), f) for f in Truth.__dataclass_fields__]
    meas_args: list[Any] = [getattr(plant.measure(), f) for f in Measurement.__dataclass_fields__]
    n_truth, n_meas = len(truth_args), len(meas_args)
    pieces: dict[str, Callable[[], object]] = {
        "problem()": plant.problem,
        "  its warning test: data.warning.number.any()": lambda: d.warning.number.any(),
        "  (iterating data.warning instead)": lambda: [w.number for w in d.warning],
        "  its finiteness test (np.isfinite x2)": lambda: (
            np.isfinite(plant._qpos).all() and np.isfinite(plant._qvel).all()
        ),
        "truth()": plant.truth,
        f"  Truth(...) ({n_truth} fields, frozen)": lambda: Truth(*truth_args),
        "measure()": plant.measure,
        f"  Measurement(...) ({n_meas} fields, frozen)": lambda: Measurement(*meas_args),
        "apply()": lambda: plant.apply(0.5, 0.7),
        "advance() (sub physics steps)": lambda: plant.advance(scenario.plant.control_dt),
        "  bare mj_step(m, d, sub)": lambda: mujoco.mj_step(m, fresh, sub),
    }
    if hasattr(plant, "_contact_forces"):
        pieces["  _contact_forces"] = lambda: plant._contact_forces(1.0, 0.0)
    calls = 2000
    print(f"\nplant details, us a call (best of {repeats} x {calls}; ncon = {d.ncon}):")
    for name, fn in pieces.items():
        best = math.inf
        for _ in range(repeats):
            start = time.perf_counter()
            for _ in range(calls):
                fn()
            best = min(best, time.perf_counter() - start)
        print(f"  {name:44s} {best / calls * 1e6:7.2f} us")


# ------------------------------------------------------------------------ suite and memory


def suite_jobs() -> tuple[list[str], list[str], str]:
    """Scenarios and controllers of the ``ci`` suite, or the fallback lists if it is missing."""
    from wmr_mj.experiments.suites import load_suite

    try:
        suite = load_suite("ci")
    except (InputError, OSError) as exc:
        return list(FALLBACK_SCENARIOS), list(FALLBACK_CONTROLLERS), f"fallback list ({exc})"
    return list(suite.scenarios), list(suite.controllers), "suite ci"


def time_suite(workers: int, scenarios: list[str], controllers: list[str]) -> Callable[[], float]:
    """A timer of ``run_all`` over the suite with ``workers`` processes."""
    from wmr_mj.experiments.engine import LocalEngine
    from wmr_mj.experiments.results import run_ensembles

    loaded = [wmr_mj.load_scenario(s) for s in scenarios]

    def run() -> float:
        start = time.perf_counter()
        run_ensembles(loaded, controllers, members=1, engine=LocalEngine(workers))
        return time.perf_counter() - start

    return run


def _vm_hwm() -> int:
    """This process's peak resident memory since its ``exec`` (``VmHWM``), bytes."""
    with open("/proc/self/status", encoding="ascii") as f:
        for line in f:
            if line.startswith("VmHWM:"):
                return int(line.split()[1]) * 1024
    return -1


def memory_child(sets: Sequence[str]) -> None:
    """In a fresh process: one ``dry_circle`` run; print peak RSS and trace size as JSON."""
    overrides = dict(parse_set(s) for s in sets)
    scenario = wmr_mj.load_scenario(SCENARIO, overrides)
    before = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss * 1024
    run = simulate(scenario)
    peak = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss * 1024
    trace_bytes = sum(a.nbytes for a in run.trace.values())
    print(json.dumps({"before": before, "peak": peak, "hwm": _vm_hwm(), "trace": trace_bytes}))


def measure_memory(duration: float) -> dict[str, int]:
    """Run :func:`memory_child` for ``duration`` s simulated in a fresh interpreter.

    Linux carries a process's ``ru_maxrss`` across ``exec``, so a child started straight from
    this (large) process would report this process's peak. The child is therefore forked by a
    small shell (``; exit`` keeps the shell from ``exec``-ing it) and starts from the shell's.
    """
    command = f'"{sys.executable}" "{__file__}" --memory-child --set duration={duration}; exit $?'
    out = subprocess.run(["/bin/sh", "-c", command], check=True, capture_output=True, text=True)
    return json.loads(out.stdout.strip().splitlines()[-1])


# ------------------------------------------------------------------------ main


def interleave(timers: dict[str, Callable[[], float]], repeats: int, out: Timings) -> None:
    """Call every timer ``repeats`` times, taking turns, and record the results."""
    for _ in range(repeats):
        for name, timer in timers.items():
            out.add(name, timer())


def bench_loop(repeats: int) -> None:
    """Time and print the loop, its parts, recording and the ideal plant (``repeats`` times)."""
    scenario = wmr_mj.load_scenario(SCENARIO)
    ideal = wmr_mj.load_scenario("paper_ideal")
    metas, refs, taus = record_inputs(scenario)
    n = len(taus)
    steps = n * round(scenario.plant.control_dt / scenario.plant.physics_dt)

    t = Timings()
    timers: dict[str, Callable[[], float]] = {
        "bare batched": time_bare(scenario, taus, batched=True),
        "bare replay": time_bare(scenario, taus, batched=False),
        "loop": time_simulate(scenario, record=False),
        "loop + recording": time_simulate(scenario, record=True),
        "loop only (wall_time_s)": time_loop_only(scenario),
        "loop only, null plant": time_null_plant(scenario),
        "recording alone": time_recording(scenario),
        "controller": time_controller(scenario, metas, refs),
        "reference": time_reference(scenario, n),
        "paper_ideal": time_simulate(ideal, record=False),
    }
    plant_timer = time_plant(scenario, taus)
    for _ in range(repeats):
        for name, timer in timers.items():
            t.add(name, timer())
        for part, seconds in plant_timer().items():
            t.add(f"plant {part}", seconds)

    bare = t.median("bare replay")
    us = 1e6 / n
    print(f"\n{SCENARIO}: {n} control periods, {steps} physics steps; median of {repeats}")
    print(f"{'':34s} {'median':>9s} {'per period':>11s} {'x bare':>7s} {'spread':>7s} {'min':>9s}")

    def line(name: str, label: str | None = None) -> None:
        m = t.median(name)
        print(
            f"{label or name:34s} {m:8.3f}s {m * us:8.2f} us {m / bare:7.2f} "
            f"{100 * t.spread(name):6.0f}% {min(t.samples[name]) * us:6.2f} us"
        )

    for name in (
        "bare batched",
        "bare replay",
        "loop",
        "loop + recording",
        "loop only (wall_time_s)",
        "loop only, null plant",
        "recording alone",
    ):
        line(name)
    rec = t.median("recording alone") / t.median("loop + recording")
    print(f"recording share of loop + recording: {100 * rec:.1f} %")
    print("\nparts, per control period (over the run's own inputs):")
    line("controller", "controller ctrl.step")
    line("reference", "reference.at")
    for part in ("apply+advance", "measure", "truth", "problem"):
        line(f"plant {part}", f"plant {part}")
    adv = t.median("plant apply+advance") - bare
    print(f"{'plant advance beyond bare physics':34s} {'':9s} {adv * us:8.2f} us")
    known = sum(
        t.median(k)
        for k in (
            "controller",
            "reference",
            "plant apply+advance",
            "plant measure",
            "plant truth",
            "plant problem",
        )
    )
    rest = t.median("loop only (wall_time_s)") - known
    print(f"{'loop bookkeeping (the rest)':34s} {'':9s} {rest * us:8.2f} us")
    print(
        f"\npaper_ideal ({round(ideal.duration / ideal.plant.control_dt)} periods): "
        f"{t.median('paper_ideal'):.3f} s (spread {100 * t.spread('paper_ideal'):.0f}%)"
    )


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=7, help="repeats of the loop timings")
    parser.add_argument("--suite-repeats", type=int, default=3, help="repeats of the suite")
    parser.add_argument("--no-loop", action="store_true", help="skip the loop timings")
    parser.add_argument("--no-suite", action="store_true", help="skip the suite timings")
    parser.add_argument("--no-memory", action="store_true", help="skip the memory runs")
    parser.add_argument("--quick", action="store_true", help="one repeat, no suite")
    parser.add_argument("--memory-child", action="store_true", help=argparse.SUPPRESS)
    parser.add_argument("--set", action="append", default=[], help=argparse.SUPPRESS)
    args = parser.parse_args()
    if args.memory_child:
        memory_child(args.set)
        return
    if args.quick:
        args.repeats, args.no_suite = 1, True

    print(f"load average before: {load_average()} ({os.cpu_count()} cores)")
    if not args.no_loop:
        bench_loop(args.repeats)
        plant_details(wmr_mj.load_scenario(SCENARIO), max(3, args.repeats))
    if not args.no_suite:
        scenarios, controllers, what = suite_jobs()
        print(f"\nsuite: {what}: {len(scenarios)} scenarios x {len(controllers)} controllers")
        s = Timings()
        interleave(
            {
                "1 worker": time_suite(1, scenarios, controllers),
                "2 workers": time_suite(2, scenarios, controllers),
            },
            args.suite_repeats,
            s,
        )
        for name in ("1 worker", "2 workers"):
            print(f"  {name:10s} {s.median(name):7.1f} s (spread {100 * s.spread(name):.0f}%)")
        print(f"  scaling 1 -> 2 workers: x{s.median('1 worker') / s.median('2 workers'):.2f}")

    if not args.no_memory:
        print("\npeak memory (ru_maxrss, fresh subprocess each):")
        mem = {d: measure_memory(d) for d in MEMORY_DURATIONS}
        mib = 1.0 / 2**20
        for d, m in mem.items():
            print(
                f"  {d:5.0f} s: peak {m['peak'] * mib:7.1f} MiB (VmHWM {m['hwm'] * mib:7.1f}; "
                f"after imports {m['before'] * mib:6.1f}), trace {m['trace'] * mib:6.1f} MiB"
            )
        short, long = (mem[d] for d in MEMORY_DURATIONS)
        growth = long["peak"] - short["peak"]
        trace_growth = long["trace"] - short["trace"]
        print(
            f"  growth {growth * mib:.1f} MiB for {trace_growth * mib:.1f} MiB more trace "
            f"(x{growth / trace_growth:.2f})"
        )
    print(f"\nload average after: {load_average()}")


if __name__ == "__main__":
    main()
