"""CPU time of a family comparison against bare MuJoCo for the same robot-steps.

Run: ``python benchmarks/bench_family.py [--family NAME] [--members N] [--duration S]``
(default ``wet_circles`` and ``tire_circles``, 32 draws, the families' own duration).

The comparison: 5 controllers x N draws of a family on one worker (this process), as
``wmr-mj compare --family`` runs it (:func:`wmr_mj.experiments.comparison.run_ensembles`:
drawing, building the plants, the closed loops and the metrics, all in the CPU time). Bare
MuJoCo: every draw's own model from its settled state, replaying the torques of its
controller's draw 0 through ``mujoco.rollout`` for as many physics steps as the draw took.
The figure is the ratio of the two CPU times. The batches are counted too: draws that differ
in structure (``tire_circles`` draws Fiala and Magic Formula tyres) must run as batches of
their structure, not as lone runs.
"""

from __future__ import annotations

import argparse
import json
import os
import time
from typing import Any

import numpy as np

from bench_compare import replay
from wmr_mj.experiments.chunk import work_chunks
from wmr_mj.experiments.comparison import run_ensembles
from wmr_mj.experiments.engine import CHUNK, LocalEngine
from wmr_mj.experiments.family import load_family

CONTROLLERS = ("paper", "paper_tc", "uncompensated", "no_dob", "kanayama_pi")


def measure(name: str, members: int, duration: float | None) -> dict[str, Any]:
    """One family's comparison and bare replay, CPU seconds and robot-steps."""
    cut = {} if duration is None else {"duration": duration, "eval_window": [0.0, duration]}
    family = load_family(name, cut)
    start = time.process_time()
    runs = run_ensembles(
        [family], CONTROLLERS, members=members, engine=LocalEngine(1), keep_nominal=True
    )
    loop_s = time.process_time() - start
    draws = [d.scenario for d in family.draws(members)]
    labels = [(0, c, k) for c in CONTROLLERS for k in range(members)]
    chunks = work_chunks(labels, [draws[k] for _, _, k in labels], CHUNK)
    bare_s, steps = 0.0, 0
    for controller in CONTROLLERS:
        nominal = runs[family.name][controller][0].run.trace
        tau = np.column_stack([nominal["tau_L"], nominal["tau_R"]])
        for scenario, member_run in zip(draws, runs[family.name][controller], strict=True):
            n = int(member_run.metrics["physics_steps"])
            bare_s += replay(scenario, tau, n)
            steps += n
    return {
        "family": name,
        "draws": members,
        "controllers": len(CONTROLLERS),
        "chunks": len(chunks),
        "largest_chunk": max(len(c) for c in chunks),
        "smallest_chunk": min(len(c) for c in chunks),
        "robot_steps": steps,
        "comparison_cpu_s": loop_s,
        "bare_cpu_s": bare_s,
        "ratio": loop_s / bare_s,
        "load": os.getloadavg()[0],
    }


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--family", action="append")
    parser.add_argument("--members", type=int, default=32)
    parser.add_argument("--duration", type=float)
    parser.add_argument("--json")
    args = parser.parse_args()
    out = [
        measure(f, args.members, args.duration)
        for f in args.family or ("wet_circles", "tire_circles")
    ]
    for r in out:
        print(
            f"  {r['family']}: {r['controllers']} controllers x {r['draws']} draws in "
            f"{r['chunks']} chunks ({r['smallest_chunk']}..{r['largest_chunk']} members), "
            f"comparison {r['comparison_cpu_s']:.1f} s CPU, bare {r['bare_cpu_s']:.2f} s for "
            f"{r['robot_steps'] / 1e6:.2f} M robot-steps: {r['ratio']:.2f}x (load {r['load']:.2f})",
            flush=True,
        )
    print(json.dumps(out))
    if args.json:
        with open(args.json, "w", encoding="utf-8") as f:
            json.dump(out, f, indent=1)


if __name__ == "__main__":
    main()
