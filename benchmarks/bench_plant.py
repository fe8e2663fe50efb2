"""Cost of the batched MuJoCo plant against bare ``mj_step``, in this process.

Run: ``python benchmarks/bench_plant.py [--seconds S] [--repeats N] [--quick]``

Everything is measured on the plant's own compiled models, the robots driving gentle circles
(both wheels in contact), 1 kHz physics, 500 Hz control. Reported, as microseconds per
robot-step (one member, one physics step) and as a ratio to bare stepping of the same models:

* **batch sizes** 1 / 8 / 64 under Coulomb contact and Fiala tyres: bare stepping is
  ``mj_step(m_i, d_i, 2)`` for each member a period; the plant is ``apply`` + ``advance`` +
  ``measure`` + ``truth`` + ``problems`` (what the closed loop calls each period);
* **friction patches** 0 / 100 / 10,000 (circles and rects scattered over 100 m x 100 m,
  strips apart): plant construction time and the per-step cost of a single robot;
* **one world or threads**: 64 robots in one ``MjModel`` (no collisions between them) against
  64 models, and two threads each stepping half of 64 models against one thread;
* **bits**: whether a member of one world of 2, 4 or 64 robots (all at the origin, touching
  only the floor) ends bit for bit where it ends alone under the same random torques.

Each timing is the best of ``--repeats`` runs of process CPU time (wall time for the threads),
the configurations taking turns run by run, so that load from other processes on a shared
machine hits them alike.
"""

from __future__ import annotations

import argparse
import threading
import time
from collections.abc import Callable

import mujoco
import numpy as np

from wmr_mj.plants.mujoco import BatchMujocoPlant, Member, MujocoParams, build_spec
from wmr_mj.plants.terrain import Patch, Terrain
from wmr_mj.types import Pose, RobotParams

clock = time.process_time  # CPU time: on a shared machine, wall time mostly measures the queue
PHYSICS_DT = 1e-3
CONTROL_DT = 2e-3
SUB = 2


def members(n: int, tire: str, terrain: Terrain | None = None) -> list[Member]:
    """``n`` robots on dry ground, spread out (each its own model)."""
    params = MujocoParams(tire=tire)
    terrain = terrain or Terrain(0.9)
    return [Member(RobotParams(), terrain, params, Pose(0.0, 0.0, 0.1 * i)) for i in range(n)]


def tau(n: int) -> tuple[np.ndarray, np.ndarray]:
    return np.full(n, 0.4), np.linspace(0.5, 0.7, n)


def bare(plant: BatchMujocoPlant, periods: int) -> Callable[[], float]:
    """Bare ``mj_step(m, d, 2)`` a period for each member, from the plant's settled state."""
    datas = [mujoco.MjData(m) for m in plant.models]
    pairs = list(zip(plant.models, datas, plant.datas, strict=True))
    tau_L, tau_R = tau(plant.size)

    def run() -> float:
        for i, (m, d, src) in enumerate(pairs):
            mujoco.mj_copyData(d, m, src)
            d.ctrl[:] = (tau_L[i], tau_R[i])
        step = mujoco.mj_step
        start = clock()
        for _ in range(periods):
            for m, d, _src in pairs:
                step(m, d, SUB)
        return clock() - start

    return run


def loop(make: Callable[[], BatchMujocoPlant], periods: int) -> Callable[[], float]:
    """What the closed loop asks of the plant each period, on a fresh plant."""

    def run() -> float:
        plant = make()
        tau_L, tau_R = tau(plant.size)
        active = np.ones(plant.size, dtype=bool)
        start = clock()
        for _ in range(periods):
            plant.measure()
            plant.truth()
            plant.apply(tau_L, tau_R)
            plant.advance(CONTROL_DT, active)
            plant.problems()
        return clock() - start

    return run


def scattered(n: int, seed: int = 0) -> Terrain:
    """``n`` patches: circles and rects over 100 m x 100 m around the origin, a few strips."""
    rng = np.random.default_rng(seed)
    patches = []
    for i in range(n):
        x, y = (float(v) for v in rng.uniform(-50.0, 50.0, 2))
        mu = float(rng.uniform(0.3, 0.9))
        if i % 50 == 49:
            patches.append(Patch("strip", mu, x=(x, x + 0.3)))
        elif i % 2:
            patches.append(Patch("circle", mu, center=(x, y), radius=0.3))
        else:
            patches.append(Patch("rect", mu, x=(x, x + 0.5), y=(y, y + 0.4)))
    return Terrain(0.9, tuple(patches))


def best(runs: dict[str, Callable[[], float]], repeats: int) -> dict[str, float]:
    times = dict.fromkeys(runs, float("inf"))
    for _ in range(repeats):
        for name, run in runs.items():
            times[name] = min(times[name], run())
    return times


def batch_sizes(periods: int, repeats: int, sizes: list[int]) -> None:
    print("Batched plant, per robot-step (ratio to bare mj_step(m_i, d_i, 2) of the same models):")
    for tire in ("coulomb", "fiala"):
        runs: dict[str, Callable[[], float]] = {}
        for n in sizes:
            plant = BatchMujocoPlant(members(n, tire), PHYSICS_DT)
            runs[f"bare {n}"] = bare(plant, periods)

            def build(n: int = n, tire: str = tire) -> BatchMujocoPlant:
                return BatchMujocoPlant(members(n, tire), PHYSICS_DT)

            runs[f"plant {n}"] = loop(build, periods)
        times = best(runs, repeats)
        for n in sizes:
            steps = periods * SUB * n
            b, p = times[f"bare {n}"], times[f"plant {n}"]
            print(
                f"  {tire:8s} B = {n:3d}: bare {b / steps * 1e6:6.2f} us, "
                f"plant {p / steps * 1e6:6.2f} us, x{p / b:5.2f}"
            )


def patch_counts(periods: int, repeats: int) -> None:
    print("Friction patches, one robot (Coulomb), per physics step and plant construction:")
    runs: dict[str, Callable[[], float]] = {}
    setup: dict[int, float] = {}
    for n in (0, 100, 10_000):
        terrain = scattered(n)
        start = clock()
        plant = BatchMujocoPlant(members(1, "coulomb", terrain), PHYSICS_DT)
        setup[n] = clock() - start
        runs[f"bare {n}"] = bare(plant, periods)

        def build(t: Terrain = terrain) -> BatchMujocoPlant:
            return BatchMujocoPlant(members(1, "coulomb", t), PHYSICS_DT)

        runs[f"plant {n}"] = loop(build, periods)
    times = best(runs, repeats)
    steps = periods * SUB
    base = times["plant 0"]
    for n in (0, 100, 10_000):
        b, p = times[f"bare {n}"], times[f"plant {n}"]
        print(
            f"  {n:6d} patches: setup {setup[n]:6.3f} s, bare {b / steps * 1e6:6.2f} us, "
            f"plant {p / steps * 1e6:6.2f} us (x{p / b:4.2f} bare, x{p / base:4.2f} no patches)"
        )


def one_world(n: int) -> mujoco.MjModel:
    """``n`` copies of the robot in one model, 3 m apart on one floor (no contacts between)."""
    xml = build_spec(RobotParams(), Terrain(0.9), MujocoParams(), PHYSICS_DT).to_xml()
    world = mujoco.MjSpec.from_string(xml)
    for i in range(1, n):
        frame = world.worldbody.add_frame()
        frame.pos = [3.0 * i, 0.0, 0.0]
        frame.attach_body(mujoco.MjSpec.from_string(xml).body("chassis"), f"r{i}_", "")
    return world.compile()


def world_and_threads(periods: int, repeats: int) -> None:
    print("64 robots: separate models against one world and against two threads:")
    plant = BatchMujocoPlant(members(64, "coulomb"), PHYSICS_DT)
    pairs = list(zip(plant.models, [mujoco.MjData(m) for m in plant.models], strict=True))
    for (m, d), src in zip(pairs, plant.datas, strict=True):
        mujoco.mj_copyData(d, m, src)
        d.ctrl[:] = (0.4, 0.6)
    step = mujoco.mj_step

    def serial() -> float:
        start = time.perf_counter()  # wall time, as the threads'
        for _ in range(periods):
            for m, d in pairs:
                step(m, d, SUB)
        return time.perf_counter() - start

    def threads() -> float:
        halves = [pairs[:32], pairs[32:]]

        def work(part: list[tuple[mujoco.MjModel, mujoco.MjData]]) -> None:
            for _ in range(periods):
                for m, d in part:
                    step(m, d, SUB)

        workers = [threading.Thread(target=work, args=(h,)) for h in halves]
        start = time.perf_counter()  # wall time: CPU time would add up both threads
        for w in workers:
            w.start()
        for w in workers:
            w.join()
        return time.perf_counter() - start

    runs = {"separate": serial, "threads": threads}
    try:
        world = one_world(64)
        wdata = mujoco.MjData(world)
        mujoco.mj_step(world, wdata, 200)
        wdata.ctrl[:] = 0.5

        def shared() -> float:
            start = time.perf_counter()
            for _ in range(periods):
                step(world, wdata, SUB)
            return time.perf_counter() - start

        runs["one world"] = shared
    except Exception as error:
        print(f"  one world: could not be built ({error})")
    times = best(runs, repeats)
    steps = periods * SUB * 64
    for name, t in times.items():
        print(f"  {name:9s}: {t / steps * 1e6:6.2f} us/robot-step, x{t / times['separate']:4.2f}")


def world_bits(steps: int) -> None:
    """Members of one world (copies at the origin, no contacts between them) against alone."""
    xml = build_spec(RobotParams(), Terrain(0.9), MujocoParams(), PHYSICS_DT).to_xml()
    alone = mujoco.MjModel.from_xml_string(xml)
    rng = np.random.default_rng(0)
    torques = rng.uniform(-2.0, 3.0, size=(steps, 64, 2))
    mus = rng.uniform(0.05, 1.0, size=(steps, 64, 2))

    def drive(model: mujoco.MjModel, n: int, first: int, friction: bool) -> np.ndarray:
        d = mujoco.MjData(model)
        for k in range(steps):
            d.ctrl[:] = torques[k, first : first + n].ravel()
            if friction:  # pairs in member order, two a member
                model.pair_friction[:, :2] = mus[k, first : first + n].reshape(-1, 1)
            mujoco.mj_step(model, d)
        return d.qpos.reshape(n, -1)

    for friction in (False, True):
        what = "random torques and pair friction" if friction else "random torques"
        print(f"One world against each member alone, {steps} steps of {what}:")
        lone = np.array([drive(alone, 1, i, friction)[0] for i in range(4)])
        for n in (2, 4, 64):
            spec = mujoco.MjSpec.from_string(xml)
            for i in range(1, n):
                spec.worldbody.add_frame().attach_body(
                    mujoco.MjSpec.from_string(xml).body("chassis"), f"r{i}_", ""
                )
            world = spec.compile()
            world.stat.meaninertia = alone.stat.meaninertia  # the solver's scale, as alone
            world.opt.jacobian = (
                mujoco.mjtJacobian.mjJAC_DENSE
            )  # as alone: auto is sparse at 60 dofs
            q = drive(world, n, 0, friction)[:4]
            same = [bool(np.array_equal(a, b)) for a, b in zip(q, lone, strict=False)]
            dq = np.abs(q - lone[: len(q)]).max()
            print(
                f"  world of {n:2d}: members 0-{len(q) - 1} equal alone {same}, max |dq| {dq:.1e}"
            )


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seconds", type=float, default=0.5, help="simulated time per run, s")
    parser.add_argument("--repeats", type=int, default=7, help="runs per timing (best kept)")
    parser.add_argument("--quick", action="store_true", help="1 repeat, 0.1 s, B = 1 and 8")
    parser.add_argument("--only", choices=["batch", "patches", "world", "bits"], help="one section")
    args = parser.parse_args()
    if args.quick:
        args.seconds, args.repeats = 0.1, 1
    periods = round(args.seconds / CONTROL_DT)
    sizes = [1, 8] if args.quick else [1, 8, 64]
    print(f"{periods} control periods ({periods * SUB} steps) a run, best of {args.repeats}")
    if args.only in (None, "batch"):
        batch_sizes(periods, args.repeats, sizes)
    if args.only in (None, "patches"):
        patch_counts(periods, args.repeats)
    if args.only in (None, "world"):
        world_and_threads(periods, args.repeats)
    if args.only in (None, "bits"):
        world_bits(periods * SUB * 8)


if __name__ == "__main__":
    main()
