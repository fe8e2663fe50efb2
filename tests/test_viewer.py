"""``wmr-mj view``: MuJoCo's viewer on the closed loop (under Xvfb), pause, close, no display."""

from __future__ import annotations

import contextlib
import json
import os
import shlex
import shutil
import subprocess
import threading
import time

import mujoco
import numpy as np
import pytest

from wmr_mj.sim import simulate
from wmr_mj.viz.viewer import KEY_EQUAL, KEY_MINUS, KEY_SPACE, ViewerObserver
from xwd import read_xwd


class FakeHandle:
    """Stands in for mujoco.viewer.Handle: a window that is closed after ``close_after`` syncs."""

    def __init__(self, model, close_after: int, keys: dict[int, int] | None = None) -> None:
        self.user_scn = mujoco.MjvScene(model, 2000)
        self.cam = mujoco.MjvCamera()
        self.syncs = 0
        self.close_after = close_after
        self.keys = keys or {}
        self.key_callback = None
        self.times: list[float] = []

    def is_running(self) -> bool:
        return self.syncs < self.close_after

    def lock(self):
        return contextlib.nullcontext()

    def sync(self) -> None:
        self.syncs += 1
        if self.syncs in self.keys:
            self.key_callback(self.keys[self.syncs])

    def close(self) -> None:
        self.close_after = 0


def launcher(close_after: int, keys: dict[int, int] | None = None):
    made: list[FakeHandle] = []

    def launch(model, data, key_callback):
        handle = FakeHandle(model, close_after, keys)
        handle.key_callback = key_callback
        made.append(handle)
        return handle

    return launch, made


def test_closing_the_window_ends_the_run_with_the_trace_so_far(short):
    scenario = short()
    launch, made = launcher(close_after=10)
    viewer = ViewerObserver(scenario, launch=launch)
    run = simulate(scenario, "paper", observers=[viewer])
    (handle,) = made
    # The window closes at the 10th sync (period 9 * every); the next call sees it and
    # ends the run there, at period 10 * every.
    assert viewer.every == 8  # 1/60 s at a 2 ms control period
    assert viewer.closed_at == pytest.approx(10 * 8 * scenario.plant.control_dt)
    assert len(run.trace["t"]) == 10 * 8 and run.diverged_reason is None
    # The reference path is drawn in the viewer's own scene; the camera follows the chassis.
    assert handle.user_scn.ngeom > 5
    assert handle.cam.type == mujoco.mjtCamera.mjCAMERA_TRACKING


def test_pause_holds_the_run_and_speed_keys_halve_and_double(short):
    scenario = short(duration=0.2)
    keys = {3: KEY_SPACE, 6: KEY_SPACE, 8: KEY_MINUS, 9: KEY_MINUS, 10: KEY_EQUAL}
    launch, made = launcher(close_after=1000, keys=keys)
    viewer = ViewerObserver(scenario, launch=launch)
    simulate(scenario, "paper", observers=[viewer])
    (handle,) = made
    # Paused from the 3rd to the 6th sync: those syncs redraw without advancing the run.
    calls = 0.2 / (viewer.every * scenario.plant.control_dt)
    assert handle.syncs == pytest.approx(round(calls) + 1 + 3, abs=1)
    assert viewer.frames == handle.syncs - 3
    assert viewer.speed == 0.5  # halved twice, doubled once
    assert not viewer.paused


def test_speed_out_of_range_is_bad_input(short):
    from wmr_mj.errors import InputError

    with pytest.raises(InputError, match=r"--speed 2\.0: expected a number in"):
        ViewerObserver(short(), speed=2.0)


def test_no_display_is_bad_input_before_the_run(tmp_path, monkeypatch, capsys):
    # The fast tier's view command, in-process; the test below runs the console script.
    from wmr_mj.cli import main

    monkeypatch.delenv("DISPLAY", raising=False)
    monkeypatch.delenv("WAYLAND_DISPLAY", raising=False)
    out = tmp_path / "v.rrd"
    assert main(["view", "dry_circle", "--rrd", str(out), "--metrics", str(tmp_path / "m")]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "no display" in err
    assert not list(tmp_path.iterdir())


@pytest.mark.slow
def test_no_display_is_one_line_and_exit_2(tmp_path, wmr_mj_exe):
    env = {k: v for k, v in os.environ.items() if k not in ("DISPLAY", "WAYLAND_DISPLAY")}
    out = tmp_path / "v.rrd"
    done = subprocess.run(
        [wmr_mj_exe, "view", "dry_circle", "--rrd", str(out)],
        capture_output=True,
        text=True,
        env=env,
        timeout=120,
    )
    assert done.returncode == 2, done.stderr
    assert done.stderr.count("\n") == 1 and "no display" in done.stderr
    assert not out.exists()


def _xvfb_ready() -> str | None:
    missing = [p for p in ("Xvfb", "xwd") if shutil.which(p) is None]
    return f"needs {' and '.join(missing)} (.ci/run installs them)" if missing else None


@pytest.fixture
def xvfb():
    reason = _xvfb_ready()
    if reason:
        pytest.skip(reason)
    r, w = os.pipe()
    proc = subprocess.Popen(
        ["Xvfb", "-displayfd", str(w), "-screen", "0", "1024x640x24", "-nolisten", "tcp"],
        pass_fds=(w,),
        stdout=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL,
    )
    os.close(w)
    with os.fdopen(r) as f:
        number = f.readline().strip()
    try:
        if not number:
            pytest.skip("Xvfb did not start")
        yield f":{number}"
    finally:
        proc.terminate()
        proc.wait(timeout=10)


def _orange(img: np.ndarray) -> np.ndarray:
    r, g, b = (img[..., i].astype(int) for i in range(3))
    return (r > 200) & (g > 90) & (g < 200) & (b < 90)


def _shows_scene(img: np.ndarray) -> bool:
    lit = img.max(axis=2) > 30
    return bool(np.unique(img[lit], axis=0).shape[0] > 200 and _orange(img).sum() > 50)


@pytest.mark.gui
def test_view_under_xvfb_shows_the_scene_and_writes_outputs(xvfb, tmp_path, wmr_mj_exe):
    """docs/watching.md's ``view`` command, shortened to 4 s, with screenshots while it runs."""
    from test_watch_cli import watching_commands

    (command,) = [c for c in watching_commands() if c.startswith("wmr-mj view ")]
    argv = [*shlex.split(command)[1:], "--set", "duration=4", "--set", "eval_window=[0, 4]"]
    rrd, metrics = tmp_path / argv[argv.index("--rrd") + 1], tmp_path / "v.json"
    proc = subprocess.Popen(
        [wmr_mj_exe, *argv, "--metrics", str(metrics)],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        env={**os.environ, "DISPLAY": xvfb, "PYTHONFAULTHANDLER": "1"},
        cwd=tmp_path,
    )
    opened = threading.Event()
    err: list[str] = []

    def read_err() -> None:
        for line in proc.stderr:  # type: ignore[union-attr]
            err.append(line)
            if "window open" in line:
                opened.set()

    threading.Thread(target=read_err, daemon=True).start()
    shots: list[np.ndarray] = []
    try:
        assert opened.wait(90), "".join(err)
        # Screenshots until one shows the scene with the path (a loaded machine may take a
        # while to draw the first frames), or the run ends.
        while proc.poll() is None and not (shots and _shows_scene(shots[-1])):
            time.sleep(0.3)
            shot = subprocess.run(
                ["xwd", "-root", "-silent", "-display", xvfb], capture_output=True, timeout=30
            )
            if shot.returncode == 0:
                shots.append(read_xwd(shot.stdout))
        out, _ = proc.communicate(timeout=120)
    finally:
        if proc.poll() is None:
            proc.kill()
    assert proc.returncode == 0, "".join(err)
    assert shots, "no screenshot while the viewer ran"
    img = next((s for s in reversed(shots) if _shows_scene(s)), shots[-1])
    lit = img.max(axis=2) > 30  # the window; Xvfb's root around it is black
    assert lit.mean() > 0.1
    assert np.unique(img[lit], axis=0).shape[0] > 200  # a rendered scene, not a flat fill
    assert _orange(img).sum() > 50  # the reference path is drawn
    assert "icy_patch / uncompensated: ran to t = 4 s" in out
    assert json.loads(metrics.read_text())["metrics"]["sim_time_s"] == pytest.approx(4.0)
    assert rrd.stat().st_size > 0


def test_the_viewer_is_handed_the_data_the_loop_steps(short):
    """Each sync shows the state one frame period on: the plant's exposed MjData is stepped."""
    scenario = short(duration=0.2)
    seen: list[tuple[float, np.ndarray]] = []

    def launch(model, data, key_callback):
        handle = FakeHandle(model, close_after=1000)
        sync = handle.sync

        def record() -> None:
            seen.append((data.time, data.qpos[:2].copy()))
            sync()

        handle.sync = record  # type: ignore[method-assign]
        return handle

    viewer = ViewerObserver(scenario, launch=launch)
    simulate(scenario, "paper", observers=[viewer])
    frame = viewer.every * scenario.plant.control_dt
    times = np.array([t for t, _ in seen])
    assert len(seen) > 5
    np.testing.assert_allclose(np.diff(times), frame, rtol=1e-9)
    moved = np.linalg.norm(seen[-1][1] - seen[0][1])
    assert moved > 0.01  # a frozen copy stays put; the ramp has covered about 3 cm by 0.2 s
