"""What watching a run costs: live streaming's share, camera frames, recording sizes (issue 14).

Run: ``python benchmarks/watch.py`` (a few minutes on two cores; ``--quick`` for one repeat
and 2 s of camera). Measured in one process, with ``MUJOCO_GL=egl``:

* **streaming**: ``dry_circle`` (20 s simulated) run bare and with a :class:`LiveObserver`
  sending to a real ``rerun --serve-grpc`` on 127.0.0.1, interleaved, ``--repeats`` times;
  the share is the wall time spent sending over the run's wall time (best of N each).
* **camera**: ``icy_patch`` for ``--camera-s`` simulated seconds with the ``chase`` camera at
  10 fps and 640x360, H.264 (PyAV) and JPEG: rendering and encoding per frame (ms), and how
  much the frames add to the recording, scaled to a simulated minute; the recording without
  frames for comparison.
* **picture** (``--picture PATH``): the ``icy_patch`` skid as an animated WebP, chase and top
  views side by side, rendered during the run from 5 to 10 s (docs/img/icy_patch_skid.webp).
"""

from __future__ import annotations

import argparse
import math
import os
import tempfile
import time
from pathlib import Path
from typing import Any

os.environ.setdefault("MUJOCO_GL", "egl")

import numpy as np

from wmr_mj import load_scenario
from wmr_mj.sim import simulate
from wmr_mj.viz import LiveObserver, LiveOptions, LiveSession, write_recording
from wmr_mj.viz.camera import CameraObserver


def streaming(repeats: int) -> None:
    import sys

    sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests"))
    from rerun_server import grpc_server  # the tests' helper: a real server, stopped cleanly

    scenario = load_scenario("dry_circle")
    bare, live_wall, sends = [], [], []
    with tempfile.TemporaryDirectory() as tmp, grpc_server(Path(tmp) / "got.rrd") as url:
        for _ in range(repeats):
            bare.append(simulate(scenario, "paper").metrics["wall_time_s"])
            session = LiveSession(LiveOptions(connect=url))
            live = LiveObserver(session, scenario, "paper")
            run = simulate(scenario, "paper", observers=[live])
            live.finish(run)
            session.close()
            live_wall.append(float(run.metrics["wall_time_s"]))
            sends.append((live.send_s, live.sends))
    b, w = min(bare), min(live_wall)
    shares = sorted(100 * s / wall for (s, _), wall in zip(sends, live_wall, strict=True))
    print(f"streaming: bare run {b:.2f} s, with live {w:.2f} s (best of {repeats})")
    print(
        f"  sending: {np.median([s for s, _ in sends]):.3f} s in {sends[0][1]} sends (median); "
        f"share of the run {np.median(shares):.1f} % (median; {shares[0]:.1f}-{shares[-1]:.1f})"
    )


def bare_step_s(scenario) -> float:
    """Seconds of one bare ``mj_step`` on the scenario's model (best of 5 runs of 2000 steps)."""
    import mujoco

    from wmr_mj.plants import build_plant

    plant: Any = build_plant(scenario)  # a MuJoCo plant: its model and data
    m, d = plant.model, mujoco.MjData(plant.model)
    d.qpos[:] = plant.data.qpos
    best = math.inf
    for _ in range(5):
        t0 = time.perf_counter()
        mujoco.mj_step(m, d, 2000)
        best = min(best, (time.perf_counter() - t0) / 2000)
    return best


def camera(seconds: float) -> None:
    scenario = load_scenario("icy_patch", {"duration": seconds, "eval_window": [0.0, seconds]})
    step = bare_step_s(scenario)
    print(f"bare mj_step: {1e6 * step:.1f} us")
    with tempfile.TemporaryDirectory() as tmp:
        plain = simulate(scenario, "paper")
        write_recording(Path(tmp) / "plain.rrd", [plain])
        base = (Path(tmp) / "plain.rrd").stat().st_size
        per_min = 60.0 / seconds
        print(f"recording without frames: {base * per_min / 1e6:.1f} MB a simulated minute")
        for video in (True, False):
            cam = CameraObserver(scenario, "chase", video=video)
            run = simulate(scenario, "paper", observers=[cam])
            f = cam.close()
            path = Path(tmp) / f"{f.codec}.rrd"
            write_recording(path, [run], footage=[f])
            n = len(f.times)
            # The first frame pays for the GL context: leave it out of the per-frame figure.
            print(
                f"camera {f.codec}: {n} frames 640x360; {1e3 * f.render_s / n:.0f} ms rendering "
                f"+ {1e3 * f.encode_s / n:.1f} ms encoding a frame (mean, context included); "
                f"frames {sum(map(len, f.samples)) * per_min / 1e6:.2f} MB, recording "
                f"{path.stat().st_size * per_min / 1e6:.1f} MB a simulated minute; a frame "
                f"costs {f.render_s / n / step:,.0f} bare mj_steps"
            )


def picture(path: Path) -> None:
    from PIL import Image, ImageDraw  # rerun-sdk's own dependency

    scenario = load_scenario("icy_patch", {"duration": 10.0, "eval_window": [0.0, 10.0]})
    w, h = 320, 180
    chase = CameraObserver(scenario, "chase", width=w, height=h, video=False)
    top = CameraObserver(
        scenario, "top", width=w, height=h, video=False, extent=(-2.6, 2.6, 1.6, 5.0)
    )
    frames: list[Image.Image] = []
    dt = scenario.plant.control_dt

    class Film:
        every = chase.every

        def __call__(self, k, plant, trace) -> bool:
            t = k * dt
            if t < 5.0 - 1e-9:
                return False
            a = chase.frame(plant.model, plant.data)
            b = top.frame(plant.model, plant.data)
            img = Image.fromarray(np.concatenate([a, b], axis=1))
            dx = trace["x_r"][-1] - trace["x"][-1]
            err = float(np.hypot(dx, trace["y_r"][-1] - trace["y"][-1]))
            label = f"t = {t:4.1f} s   error {100 * err:4.1f} cm"
            ImageDraw.Draw(img).text((6, 4), label, fill=(0, 0, 0))
            frames.append(img)
            return False

    simulate(scenario, "paper", observers=[Film()])
    chase.close()
    top.close()
    frames[0].save(
        path, save_all=True, append_images=frames[1:], duration=100, loop=0, quality=60, method=6
    )
    print(f"picture: {path} ({len(frames)} frames, {path.stat().st_size / 1e6:.2f} MB)")


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--quick", action="store_true")
    p.add_argument("--repeats", type=int, default=5)
    p.add_argument("--camera-s", type=float, default=6.0)
    p.add_argument("--picture", type=Path)
    p.add_argument("--only", choices=("streaming", "camera", "picture"))
    args = p.parse_args()
    repeats, seconds = (1, 2.0) if args.quick else (args.repeats, args.camera_s)
    print(f"load average before: {os.getloadavg()}")
    t0 = time.perf_counter()
    if args.only in (None, "streaming"):
        streaming(repeats)
    if args.only in (None, "camera"):
        camera(seconds)
    if args.picture is not None and args.only in (None, "picture"):
        picture(args.picture)
    print(f"load average after: {os.getloadavg()}; {time.perf_counter() - t0:.0f} s in all")


if __name__ == "__main__":
    main()
