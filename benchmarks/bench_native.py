"""Would a compiled per-member loop reach 1.5x bare? A C prototype of the batch's stepping.

Run: ``python benchmarks/bench_native.py [--members 64] [--seconds 2] [--repeats 3]``
(needs ``gcc``; the shim is compiled into a temporary directory against the installed
MuJoCo's headers and library, and nothing is installed).

The prototype replaces, for 64 members of ``dry_circle`` (Coulomb contact, uniform ground),
the Python part of each control period that goes member by member: their ``mj_step(m, d, k)``
calls and the copies of ``qpos``, ``qvel``, ``sensordata`` and the sensor history into the
batch arrays (``native/step_batch.c``). Everything else is the product's loop. Reported, each
as a ratio to bare ``mj_step`` of member 0 replaying its torques in the same process:

* the whole loop with the Python stepping and with the C stepping, and whether both give the
  same traces bit for bit (they must: the same calls on the same data);
* the C call alone: what the physics costs inside the closed loop once no Python is left
  between members. What is left of a 1.5x budget for controller, sensors and traces is
  1.5 minus this.

The prototype is not part of the package: see docs/performance.md for why it stays here.
"""

from __future__ import annotations

import argparse
import ctypes
import hashlib
import os
import subprocess
import sys
import tempfile
import time
from typing import Any

import mujoco
import numpy as np

import wmr_mj
from wmr_mj.plants.mujoco.lanes import ArrayLanes
from wmr_mj.plants.mujoco.model import HISTORY
from wmr_mj.plants.mujoco.stepping import PeriodStepper

sys.path.insert(0, os.path.dirname(__file__))
import bench  # the members and the bare timer of the main benchmark

SOURCE = os.path.join(os.path.dirname(__file__), "native", "step_batch.c")


def compile_shim() -> Any:
    """Compile ``native/step_batch.c`` against the installed MuJoCo and load it."""
    root = os.path.dirname(mujoco.__file__)
    lib = next(f for f in os.listdir(root) if f.startswith("libmujoco.so"))
    with tempfile.TemporaryDirectory() as tmp:
        out = os.path.join(tmp, "step_batch.so")
        cmd = ["gcc", "-O2", "-shared", "-fPIC", f"-I{root}/include", SOURCE, "-o", out]
        subprocess.run([*cmd, f"-L{root}", f"-l:{lib}", f"-Wl,-rpath,{root}"], check=True)
        shim = ctypes.CDLL(out)  # loaded: the file may go with the directory
    fn = shim.wmr_step_batch
    p = ctypes.c_void_p
    fn.argtypes = [p, p, p, ctypes.c_int, ctypes.c_int, p, p, p, p]
    fn.restype = None
    return fn


class NativeRun:
    """``PeriodStepper.run`` for Coulomb contact on uniform ground, stepping in C.

    Anything else (a tyre model, patches, more steps than the sensor history holds, a lone
    member on floats) goes to the Python stepping unchanged.
    """

    def __init__(self, fn: Any) -> None:
        self.fn, self.seconds = fn, 0.0
        self.python = PeriodStepper.run

    def method(self) -> Any:
        """A function to put in the class's place (bound as a method, unlike an instance)."""

        def run(stepper: PeriodStepper, n: int, ids: list[int]) -> None:
            self(stepper, n, ids)

        return run

    def __call__(self, stepper: PeriodStepper, n: int, ids: list[int]) -> None:
        lanes = stepper.lanes
        if (
            stepper.contact is not None
            or stepper.patchy
            or n > HISTORY
            or not isinstance(lanes, ArrayLanes)
        ):
            self.python(stepper, n, ids)
            return
        w = stepper.worlds
        if not hasattr(w, "addresses"):
            w.addresses = (  # type: ignore[attr-defined]
                np.array([m._address for m in w.models], dtype=np.uint64),
                np.array([d._address for d in w.datas], dtype=np.uint64),
            )
        rows = np.array(ids, dtype=np.int64)
        models, datas = w.addresses  # type: ignore[attr-defined]
        w.version += 1  # as Worlds.gather counts the copy of Q, V, S the shim makes
        start = time.perf_counter()
        self.fn(
            models.ctypes.data, datas.ctypes.data, rows.ctypes.data, len(rows), n,
            w.Q.ctypes.data, w.V.ctypes.data, w.S.ctypes.data, w.H.ctypes.data,
        )  # fmt: skip
        self.seconds += time.perf_counter() - start
        # the period's loads as PeriodStepper.run sums them: in time order, others at 0
        touch = w.touch_history(w.last_steps(n))  # (B, 2, n)
        on = lanes.mask(ids)
        B = len(w.models)
        sums, hit = np.zeros((B, 2)), np.zeros((B, 2), dtype=bool)
        for j in range(n):
            f = touch[:, :, j] if on is True else np.where(on[:, None], touch[:, :, j], 0.0)
            sums = sums + f
            hit = hit | (f > 0.0)
        if on is True:
            stepper.normal, stepper.hit = [sums / n], [hit]
        else:
            keep = on[:, None]
            stepper.normal = [np.where(keep, sums / n, stepper.normal[0])]
            stepper.hit = [np.where(keep, hit, stepper.hit[0])]


def digest(runs: list[Any]) -> str:
    """A hash of every channel of every run's trace."""
    h = hashlib.sha256()
    for run in runs:
        for name in sorted(run.trace):
            h.update(np.ascontiguousarray(run.trace[name]).tobytes())
    return h.hexdigest()[:16]


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--members", type=int, default=64)
    parser.add_argument("--seconds", type=float, default=2.0, help="simulated time, s")
    parser.add_argument("--repeats", type=int, default=3, help="turns of each (best kept)")
    args = parser.parse_args()
    native = NativeRun(compile_shim())
    batch = bench.members("dry_circle", args.members, args.seconds)
    timer, steps = bench.bare_timer(batch[0])
    robot_steps = steps * args.members
    best = {"python": np.inf, "c": np.inf, "c call": np.inf}
    hashes = {}
    for _ in range(args.repeats):  # taking turns: load from other processes hits all alike
        bare = timer() / steps
        for name in ("python", "c"):
            PeriodStepper.run = native.python if name == "python" else native.method()  # type: ignore[method-assign]
            native.seconds = 0.0
            runs = wmr_mj.simulate_batch(batch)
            hashes[name] = digest(runs)
            loop = sum(float(r.metrics["wall_time_s"]) for r in runs)
            best[name] = min(best[name], loop / robot_steps / bare)
            if name == "c":
                best["c call"] = min(best["c call"], native.seconds / robot_steps / bare)
        PeriodStepper.run = native.python  # type: ignore[method-assign]
    print(
        f"{args.members} x dry_circle, {args.seconds} s, best of {args.repeats}, load "
        f"{bench.load_average()}:"
    )
    print(f"  loop, Python stepping: {best['python']:.2f}x bare")
    print(f"  loop, C stepping:      {best['c']:.2f}x bare")
    print(f"  the C call alone:      {best['c call']:.2f}x bare (physics inside the loop)")
    same = hashes["python"] == hashes["c"]
    print(f"  traces bit for bit the same: {same}")
    if not same:
        sys.exit(1)


if __name__ == "__main__":
    main()
