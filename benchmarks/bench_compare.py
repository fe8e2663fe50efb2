"""CPU time of a comparison against bare MuJoCo for the same robot-steps.

Run: ``python benchmarks/bench_compare.py`` (about a minute of CPU; ``--json PATH``,
``--chunk N``, ``--repeats N``).

The comparison: 5 controllers x 2 scenarios (``dry_circle``, ``wet_patch``) x 16 members, 6 s
runs, on one worker (this process), as ``wmr-mj compare`` runs it
(:func:`wmr_mj.experiments.comparison.run_ensembles`): building the plants, the closed loops and
the metrics, all in the CPU time. Bare MuJoCo: every member's own model from its settled
state, replaying the torques of its scenario's and controller's nominal member (one a control
period, held over its physics steps; the last held on where a member ran longer) through
``mujoco.rollout`` for as many physics steps as the member took, in the same process right
after. The figure is the ratio of the two CPU times; the robot-steps are the members'
``physics_steps`` summed. Repeats take turns (comparison, bare) and the best of each is kept.
"""

from __future__ import annotations

import argparse
import json
import os
import time
from typing import Any

import mujoco
import numpy as np
from mujoco import rollout

import wmr_mj
from wmr_mj.experiments.comparison import run_ensembles
from wmr_mj.experiments.engine import CHUNK, LocalEngine
from wmr_mj.plants import build_plant

CONTROLLERS = ("paper", "paper_tc", "uncompensated", "no_dob", "kanayama_pi")
SCENARIOS = ("dry_circle", "wet_patch")
MEMBERS = 16
DURATION = 6.0


def comparison(chunk: int) -> tuple[float, Any]:
    """CPU seconds of the comparison, and its runs (the nominal members' full runs kept)."""
    cut = {"duration": DURATION, "eval_window": [0.0, DURATION]}
    scenarios = [wmr_mj.load_scenario(name, cut) for name in SCENARIOS]
    start = time.process_time()
    runs = run_ensembles(
        scenarios, CONTROLLERS, members=MEMBERS, engine=LocalEngine(1), chunk=chunk,
        keep_nominal=True,
    )  # fmt: skip
    return time.process_time() - start, runs


def replay(scenario: Any, tau: np.ndarray, n: int) -> float:
    """CPU seconds of bare MuJoCo stepping ``scenario``'s model ``n`` physics steps from its
    settled state, under the torques ``tau`` (one row a control period, held over its physics
    steps; the last row held on past the end)."""
    plant: Any = build_plant(scenario)
    model, data = plant.model, plant.data
    sub = round(scenario.plant.control_dt / scenario.plant.physics_dt)
    held = np.repeat(tau, sub, axis=0)
    if len(held) < n:
        held = np.concatenate([held, np.repeat(held[-1:], n - len(held), axis=0)])
    spec = mujoco.mjtState.mjSTATE_FULLPHYSICS
    state0 = np.empty(mujoco.mj_stateSize(model, spec))
    mujoco.mj_getState(model, data, state0, spec)
    out = np.empty((1, n, state0.size))
    start = time.process_time()
    rollout.rollout(model, data, state0[None], held[:n][None], state=out)
    return time.process_time() - start


def bare(runs: Any) -> tuple[float, int]:
    """CPU seconds of bare MuJoCo replaying every member's torques, and the robot-steps."""
    from wmr_mj.experiments.ensemble import ensemble

    cut = {"duration": DURATION, "eval_window": [0.0, DURATION]}
    total, steps = 0.0, 0
    for name in SCENARIOS:
        members = ensemble(wmr_mj.load_scenario(name, cut), MEMBERS)
        for controller in CONTROLLERS:
            nominal = runs[name][controller][0].run.trace
            tau = np.column_stack([nominal["tau_L"], nominal["tau_R"]])
            for m, member_run in zip(members, runs[name][controller], strict=True):
                n = int(member_run.metrics["physics_steps"])
                total += replay(m, tau, n)
                steps += n
    return total, steps


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--chunk", type=int, default=CHUNK)
    parser.add_argument("--repeats", type=int, default=1)
    parser.add_argument("--json")
    args = parser.parse_args()
    best_loop = best_bare = float("inf")
    steps = 0
    for _ in range(args.repeats):
        loop_s, runs = comparison(args.chunk)
        bare_s, steps = bare(runs)
        best_loop, best_bare = min(best_loop, loop_s), min(best_bare, bare_s)
        print(
            f"  comparison {loop_s:.1f} s CPU, bare rollout {bare_s:.2f} s for {steps / 1e6:.2f} M "
            f"robot-steps: {loop_s / bare_s:.2f}x (load {os.getloadavg()[0]:.2f})",
            flush=True,
        )
    out = {
        "chunk": args.chunk,
        "robot_steps": steps,
        "comparison_cpu_s": best_loop,
        "bare_cpu_s": best_bare,
        "ratio": best_loop / best_bare,
        "comparison_us_per_robot_step": best_loop / steps * 1e6,
        "bare_us_per_robot_step": best_bare / steps * 1e6,
    }
    print(json.dumps(out))
    if args.json:
        with open(args.json, "w", encoding="utf-8") as f:
            json.dump(out, f, indent=1)


if __name__ == "__main__":
    main()
