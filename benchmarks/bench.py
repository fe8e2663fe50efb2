"""Speed and memory of the batched closed loop against bare MuJoCo stepping (issue 11).

Run: ``python benchmarks/bench.py`` (a few minutes on two cores; ``--quick`` for one repeat
and short runs). ``--repeats N`` (default 3; the best of N is reported), ``--json PATH``,
``--only single,parts,batch,fiala,curve,cores,memory``.

Every figure is a cost per robot-step (one physics step of one member) side by side with bare
``mj_step`` on the same model in the same process: the plant's model and settled state of
member 0 in a fresh ``MjData``, replaying the closed loop's torques with one
``mj_step(m, d, substeps)`` a control period, so contacts do the same work as in the run.
The loop's time is its ``wall_time_s`` metrics summed over the batch (the loop alone: plant
build and settling excluded; they are printed apart), divided by members x physics steps.

* **single**: ``simulate`` of ``dry_circle`` (20 s, 20,000 physics steps).
* **parts**: where a control period of 1 and of 64 members of ``dry_circle`` goes, each call
  of the loop timed apart (measure, controller, truth, apply, advance, problem) beside bare
  ``mj_step`` of the same models.
* **batch**: ``simulate_batch`` of 64 members of ``dry_circle`` (each its own seed and start).
* **fiala**: 64 members of ``wet_patch_fiala`` (Fiala tyre forces every physics step).
* **curve**: batch sizes 1, 8, 32, 64, 256 of ``dry_circle``.
* **cores**: throughput of two processes each running a batch of 64 at once against one
  process alone (the ratio of members finished per second).
* **memory**: peak resident memory of batches of 1, 16 and 64 members of a 20 s
  ``dry_circle`` in fresh subprocesses; the growth per member against its trace's size.

Timings are best of N (the machine is shared: the minimum is the least disturbed run).
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import os
import resource
import subprocess
import sys
import time
from collections.abc import Sequence
from typing import Any

import mujoco
import numpy as np

import wmr_mj
from wmr_mj.plants import build_plant
from wmr_mj.scenario import Scenario
from wmr_mj.sim import CHANNELS

CURVE = (1, 8, 32, 64, 256)


def load_average() -> str:
    """The 1-minute load average (how busy the shared machine was)."""
    return f"{os.getloadavg()[0]:.2f}"


def members(name: str, count: int, duration: float) -> list[Scenario]:
    """``count`` members of scenario ``name``: each its own seed and a start a little apart."""
    base = wmr_mj.load_scenario(name, {"duration": duration, "eval_window": [0.0, duration]})
    return [
        dataclasses.replace(
            base,
            seed=base.seed + k,
            initial=dataclasses.replace(base.initial, y=base.initial.y + 1e-3 * k),
        )
        for k in range(count)
    ]


def bare_timer(scenario: Scenario) -> tuple[Any, int]:
    """A timer of bare ``mj_step`` replaying the closed loop's torques, and its step count."""
    run = wmr_mj.simulate(scenario)
    taus = list(zip(run.trace["tau_L"].tolist(), run.trace["tau_R"].tolist(), strict=True))
    plant: Any = build_plant(scenario)
    model = plant.model
    data = mujoco.MjData(model)
    sub = round(scenario.plant.control_dt / scenario.plant.physics_dt)
    step = mujoco.mj_step

    def timer() -> float:
        mujoco.mj_copyData(data, model, plant.data)
        ctrl = data.ctrl
        start = time.perf_counter()
        for tau_L, tau_R in taus:
            ctrl[0] = tau_L
            ctrl[1] = tau_R
            step(model, data, sub)
        return time.perf_counter() - start

    return timer, sub * len(taus)


def loop_once(batch: Sequence[Scenario]) -> tuple[float, float]:
    """One run of the batch: loop time per robot-step (s) and build time per member (s)."""
    start = time.perf_counter()
    runs = wmr_mj.simulate_batch(batch)
    total = time.perf_counter() - start
    loop = sum(float(r.metrics["wall_time_s"]) for r in runs)
    steps = sum(float(r.metrics["physics_steps"]) for r in runs)
    return loop / steps, (total - loop) / len(batch)


def side_by_side(name: str, count: int, duration: float, repeats: int) -> dict[str, float]:
    """Loop against bare for ``count`` members of ``name``, interleaved, best of ``repeats``."""
    batch = members(name, count, duration)
    timer, steps = bare_timer(batch[0])
    bare = loop = build = float("inf")
    for _ in range(repeats):  # taking turns: load from other processes hits both alike
        bare = min(bare, timer() / steps)
        per_step, per_member = loop_once(batch)
        loop, build = min(loop, per_step), min(build, per_member)
    out = {"members": count, "bare_us": bare * 1e6, "loop_us": loop * 1e6}
    out["ratio"] = loop / bare
    out["build_ms_per_member"] = build * 1e3
    print(
        f"  {name} x{count}: bare {out['bare_us']:.2f} us/step, loop {out['loop_us']:.2f} "
        f"us/robot-step = {out['ratio']:.2f}x bare (build {out['build_ms_per_member']:.0f} ms "
        f"a member; load {load_average()})",
        flush=True,
    )
    return out


def parts(count: int, repeats: int, periods: int) -> dict[str, float]:
    """Where a control period of ``count`` members of ``dry_circle`` goes, us a robot-step.

    The plant and the ``paper`` controller driven the loop's way for ``periods`` periods, each
    call timed apart; best of ``repeats``. ``bare`` is ``mj_step(m, d, 2)`` of the same models
    from the same settled states, member after member.
    """
    from wmr_mj.control import registry
    from wmr_mj.plants import build_batch
    from wmr_mj.reference import make_reference
    from wmr_mj.types import BatchRef, RefSample

    batch = members("dry_circle", count, periods * 0.002)
    s = batch[0]
    dt, name = s.plant.control_dt, s.controller.kind
    table = make_reference(s.reference).table(np.arange(periods) * dt)
    cols = [c.tolist() for c in table]
    keys = ("measure", "controller", "truth", "apply", "advance", "problem")
    best: dict[str, float] = {}
    pc = time.perf_counter
    for _ in range(repeats):
        plant: Any = build_plant(s) if count == 1 else build_batch(batch)
        models = [plant.model] if count == 1 else plant.models
        datas = [plant.data] if count == 1 else plant.datas
        bare = [mujoco.MjData(m) for m in models]
        for m, d, b in zip(models, datas, bare, strict=True):
            mujoco.mj_copyData(b, m, d)
        ctrl = registry.get(name).factory(
            [x.controller.params[name] for x in batch], [x.robot for x in batch], dt
        )
        active = np.ones(count, dtype=bool)
        problem = plant.problem if count == 1 else plant.problems
        got = dict.fromkeys(keys, 0.0)
        for k in range(periods):
            if count == 1:
                ref: Any = RefSample(k * dt, *(c[k] for c in cols))
            else:
                ref = BatchRef(k * dt, *(np.full(count, c[k]) for c in cols))
            t0 = pc()
            meas = plant.measure()
            t1 = pc()
            if k == 0:
                ctrl.reset(meas, ref)
            t2 = pc()
            tau_L, tau_R = ctrl.step(meas, ref)
            t3 = pc()
            plant.truth()
            t4 = pc()
            plant.apply(tau_L, tau_R)
            t5 = pc()
            plant.advance(dt) if count == 1 else plant.advance(dt, active)
            t6 = pc()
            problem()
            t7 = pc()
            spans = (t1 - t0, t3 - t2, t4 - t3, t5 - t4, t6 - t5, t7 - t6)
            for key, span in zip(keys, spans, strict=True):
                got[key] += span
        start = pc()
        for _ in range(periods):
            for m, d in zip(models, bare, strict=True):
                mujoco.mj_step(m, d, 2)
        got["bare"] = pc() - start
        for key, value in got.items():
            per_robot_step = value / (periods * count * 2) * 1e6
            best[key] = min(best.get(key, float("inf")), per_robot_step)
    print(
        f"  {count} x dry_circle, us a robot-step: "
        + ", ".join(f"{key} {value:.2f}" for key, value in best.items())
        + f" (load {load_average()})",
        flush=True,
    )
    return best


def vm_hwm_kib() -> int:
    """This process's peak resident memory, KiB (``VmHWM``: unlike ``ru_maxrss`` it starts
    afresh at ``exec``, so a child does not inherit its parent's peak)."""
    with open("/proc/self/status", encoding="ascii") as f:
        for line in f:
            if line.startswith("VmHWM:"):
                return int(line.split()[1])
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss


def child_batch(count: int, duration: float) -> None:
    """Subprocess: run a batch, print its wall time (s) and peak memory (KiB) as JSON."""
    batch = members("dry_circle", count, duration)
    start = time.perf_counter()
    runs = wmr_mj.simulate_batch(batch)
    wall = time.perf_counter() - start
    rss = vm_hwm_kib()
    samples = sum(len(r.trace["t"]) for r in runs)
    print(json.dumps({"wall_s": wall, "maxrss_kib": rss, "samples": samples}))


def spawn(count: int, duration: float) -> subprocess.Popen[str]:
    cmd = [sys.executable, __file__, "--child", str(count), str(duration)]
    return subprocess.Popen(cmd, stdout=subprocess.PIPE, text=True)


def result(proc: subprocess.Popen[str]) -> dict[str, float]:
    out, _ = proc.communicate()
    return json.loads(out.strip().splitlines()[-1])


def cores(count: int, duration: float, repeats: int) -> dict[str, float]:
    """Members a second with two processes at once against one alone."""
    one, two = 0.0, 0.0
    for _ in range(repeats):
        one = max(one, count / result(spawn(count, duration))["wall_s"])
        procs = [spawn(count, duration) for _ in range(2)]
        walls = [result(p)["wall_s"] for p in procs]
        two = max(two, 2 * count / max(walls))
    out = {"one_process_members_per_s": one, "two_processes_members_per_s": two}
    out["scaling"] = two / one
    print(
        f"  2 processes x {count} members against 1: {one:.2f} -> {two:.2f} members/s = "
        f"{out['scaling']:.2f}x (load {load_average()})",
        flush=True,
    )
    return out


def memory(duration: float) -> dict[str, float]:
    """Peak memory of batches of 1, 16 and 64 members against their traces."""
    rss = {}
    for count in (1, 16, 64):
        rss[count] = result(spawn(count, duration))["maxrss_kib"] * 1024.0
    n = round(duration / 0.002)
    trace = len(CHANNELS) * n * 8.0
    per_member = (rss[64] - rss[16]) / 48
    out = {
        "peak_1_MiB": rss[1] / 2**20,
        "peak_16_MiB": rss[16] / 2**20,
        "peak_64_MiB": rss[64] / 2**20,
        "per_member_MiB": per_member / 2**20,
        "trace_MiB": trace / 2**20,
    }
    print(
        f"  peak memory 1/16/64 members of {duration:.0f} s: {out['peak_1_MiB']:.0f} / "
        f"{out['peak_16_MiB']:.0f} / {out['peak_64_MiB']:.0f} MiB; {out['per_member_MiB']:.2f} "
        f"MiB a member, its trace {out['trace_MiB']:.2f} MiB",
        flush=True,
    )
    return out


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true")
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--json")
    parser.add_argument("--only", default="single,parts,batch,fiala,curve,cores,memory")
    parser.add_argument("--child", nargs=2, metavar=("MEMBERS", "DURATION"))
    args = parser.parse_args()
    if args.child:
        child_batch(int(args.child[0]), float(args.child[1]))
        return
    repeats = 1 if args.quick else args.repeats
    short = 1.0 if args.quick else 5.0
    only = set(args.only.split(","))
    print(f"numpy {np.__version__}, mujoco {mujoco.__version__}, load {load_average()}")
    out: dict[str, Any] = {}
    if "single" in only:
        out["single"] = side_by_side("dry_circle", 1, 4.0 if args.quick else 20.0, repeats)
    if "parts" in only:
        out["parts"] = {str(b): parts(b, repeats, 500 if args.quick else 2500) for b in (1, 64)}
    if "batch" in only:
        out["batch"] = side_by_side("dry_circle", 64, short, repeats)
    if "fiala" in only:
        out["fiala"] = side_by_side("wet_patch_fiala", 64, short, repeats)
    if "curve" in only:
        out["curve"] = {
            str(b): side_by_side("dry_circle", b, 1.0 if args.quick else 2.0, repeats)
            for b in CURVE
        }
    if "cores" in only:
        out["cores"] = cores(64, short, repeats)
    if "memory" in only:
        out["memory"] = memory(4.0 if args.quick else 20.0)
    out["load_after"] = load_average()
    if args.json:
        with open(args.json, "w", encoding="utf-8") as f:
            json.dump(out, f, indent=1)


if __name__ == "__main__":
    main()
