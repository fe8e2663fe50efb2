"""Speed of the native vector environment against the closed loop and bare MuJoCo.

Run: ``python benchmarks/bench_env.py [--envs 64] [--seconds 2] [--repeats 3] [--scenario S]``

Figures, each a cost per robot-step (one physics step of one robot) and a ratio to bare
``mj_step`` of the same model in the same process (member 0's model and settled state in a
fresh ``MjData``, replaying the closed loop's torques with one ``mj_step(m, d, substeps)`` a
control period):

* **loop**: ``simulate_batch`` of ``--envs`` members under ``paper`` (the loop alone: the
  time of building the same batched plant taken off);
* **env residual**: ``make_vec(..., num_envs=N, vectorization_mode="vector_entry_point",
  residual="paper")`` stepped with zero actions: the same physics and the same controller
  as the loop, plus the environment's observation, reward and infos (reset excluded);
* **env raw**: the same env without a base controller, fed member i's recorded torques as
  actions (torque limit 4 N m so the fractions are exact): physics and the env alone.

``env / loop`` is the target's ratio (at most 1.5). Env-steps per second count sub-env
steps (one control period of one robot). Times are process CPU time (the machine is
shared), best of ``--repeats``, the configurations taking turns.
"""

from __future__ import annotations

import argparse
import os
import time
from typing import Any

import gymnasium as gym
import mujoco
import numpy as np

import wmr_mj
import wmr_mj.envs
from wmr_mj.experiments.ensemble import member
from wmr_mj.plants import build_batch, build_plant


def bare_timer(scenario: wmr_mj.Scenario, taus: np.ndarray) -> tuple[Any, int]:
    """A timer of bare ``mj_step`` replaying ``taus`` (periods, 2) on ``scenario``'s model."""
    plant: Any = build_plant(scenario)
    model, data = plant.model, mujoco.MjData(plant.model)
    sub = round(scenario.plant.control_dt / scenario.plant.physics_dt)
    rows = taus.tolist()

    def timer() -> float:
        mujoco.mj_copyData(data, model, plant.data)
        ctrl = data.ctrl
        start = time.process_time()
        for tau_L, tau_R in rows:
            ctrl[0] = tau_L
            ctrl[1] = tau_R
            mujoco.mj_step(model, data, sub)
        return time.process_time() - start

    return timer, sub * len(rows)


def env_timer(name: str, over: dict, n: int, residual: str | None, actions: np.ndarray) -> Any:
    """A timer of ``actions`` (periods, n, 2) through the vector env; returns (step s, reset s)."""

    def timer() -> tuple[float, float]:
        envs = gym.make_vec(
            wmr_mj.envs.ENV_ID,
            num_envs=n,
            vectorization_mode="vector_entry_point",
            scenario=name,
            overrides=over,
            residual=residual,
        )
        t0 = time.process_time()
        envs.reset(options={"member": list(range(n))})
        t1 = time.process_time()
        for a in actions:
            envs.step(a)
        t2 = time.process_time()
        envs.close()
        return t2 - t1, t1 - t0

    return timer


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--envs", type=int, default=64)
    ap.add_argument("--seconds", type=float, default=2.0)
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--scenario", default="dry_circle")
    args = ap.parse_args()
    n, T = args.envs, args.seconds
    over = {"duration": T, "eval_window": [0.0, T], "robot.torque_limit": 4.0}
    nominal = wmr_mj.load_scenario(args.scenario, over)
    batch = [member(nominal, k) for k in range(n)]
    runs = wmr_mj.simulate_batch(batch, controller="paper")
    periods = min(len(r.trace["t"]) for r in runs)
    taus = np.stack([np.stack([r.trace["tau_L"], r.trace["tau_R"]], 1)[:periods] for r in runs], 1)
    sub = round(nominal.plant.control_dt / nominal.plant.physics_dt)
    robot_steps = n * periods * sub
    bare, bare_steps = bare_timer(batch[0], taus[:, 0])
    residual = env_timer(args.scenario, over, n, "paper", np.zeros((periods, n, 2)))
    raw = env_timer(args.scenario, over, n, None, taus / 4.0)
    best = dict.fromkeys(("bare", "loop", "env_residual", "env_raw"), float("inf"))
    resets = dict.fromkeys(("env_residual", "env_raw"), float("inf"))
    for _ in range(args.repeats):
        best["bare"] = min(best["bare"], bare() / bare_steps)
        t0 = time.process_time()
        build_batch(batch)
        t1 = time.process_time()
        got = wmr_mj.simulate_batch(batch, controller="paper")
        loop = time.process_time() - t1 - (t1 - t0)  # the loop alone: its plant's build off
        steps = sum(float(r.metrics["physics_steps"]) for r in got)
        best["loop"] = min(best["loop"], loop / steps)
        for key, timer in (("env_residual", residual), ("env_raw", raw)):
            step_s, reset_s = timer()
            best[key] = min(best[key], step_s / robot_steps)
            resets[key] = min(resets[key], reset_s)
    print(f"{args.scenario}, {n} sub-envs, {periods} control periods of {sub} physics steps")
    print(f"  (load {os.getloadavg()[0]:.2f}; best of {args.repeats})")
    for key, value in best.items():
        line = f"  {key:13s} {value * 1e6:7.2f} us/robot-step = {value / best['bare']:5.2f}x bare"
        if key.startswith("env"):
            rate = 1.0 / (value * sub)
            line += f", {value / best['loop']:4.2f}x loop, {rate:8.0f} env-steps/s"
            line += f" (reset {resets[key]:.2f} s)"
        print(line)


if __name__ == "__main__":
    main()
