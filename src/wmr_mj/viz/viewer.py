"""The closed loop in MuJoCo's own interactive viewer, at real time.

:class:`ViewerObserver` is a loop observer (:mod:`wmr_mj.loop_observers`): it opens
``mujoco.viewer.launch_passive`` on the plant's model and data at the first call, draws the
reference path into the viewer's user scene (the friction patches are geoms of the model),
and every frame period (1/60 s of simulated time) syncs the viewer and sleeps so simulated
time runs at ``speed`` times the wall clock. Keys: space pauses and resumes, ``-`` halves
the speed (slow motion, down to 1/16), ``=`` doubles it (up to real time). Closing the
window ends the run there (the observer returns True), so outputs are still written.
"""

from __future__ import annotations

import os
import threading
import time
from collections.abc import Callable, Mapping
from typing import TYPE_CHECKING, Any

import numpy as np

from ..errors import InputError
from ..gl import no_display
from .scene import add_path, path_points

if TYPE_CHECKING:
    from ..scenario import Scenario

FRAME_S = 1.0 / 60.0
"""Simulated seconds between viewer syncs."""
MIN_SPEED = 1.0 / 16.0
KEY_SPACE, KEY_MINUS, KEY_EQUAL = 32, 45, 61  # GLFW key codes


def check_display() -> None:
    """Fail with one line (exit 2) where no display can open a window.

    Raises:
        InputError: no ``DISPLAY`` / ``WAYLAND_DISPLAY`` (Linux), or GLFW cannot start.

    """
    if no_display():
        raise InputError(
            "view: no display (DISPLAY is not set); for pictures without one use "
            "`wmr-mj run SCENARIO --camera chase`"
        )
    import glfw

    if not glfw.init():
        raise InputError(f"view: cannot open the display {os.environ.get('DISPLAY', '')!r}")
    glfw.terminate()  # the viewer's own thread initialises GLFW again


class ViewerObserver:
    """Show the run in MuJoCo's passive viewer while it goes.

    Attributes:
        every: control periods between syncs.
        speed: simulated seconds per wall second (1 = real time).
        paused: whether the run waits (space toggles).
        closed_at: simulated time at which the window was closed, or None.
        frames: syncs done.

    """

    def __init__(
        self,
        scenario: Scenario,
        *,
        speed: float = 1.0,
        launch: Callable[..., Any] | None = None,
        on_open: Callable[[], None] | None = None,
    ) -> None:
        """Prepare the viewer (the window opens at the loop's first call).

        Args:
            scenario: the scenario being run.
            speed: initial speed, simulated per wall second (0 < speed <= 1).
            launch: ``mujoco.viewer.launch_passive`` or a stand-in (tests).
            on_open: called once the window is up.

        """
        if not (MIN_SPEED <= speed <= 1.0):
            raise InputError(f"--speed {speed}: expected a number in [{MIN_SPEED}, 1]")
        self.dt = scenario.plant.control_dt
        self.every = max(1, round(FRAME_S / self.dt))
        self.speed = speed
        self.paused = False
        self.closed_at: float | None = None
        self.frames = 0
        self._launch = launch
        self._on_open = on_open
        self._path = path_points(scenario)
        self._handle: Any = None
        self._threads: list[threading.Thread] = []
        self._lock = threading.Lock()
        self._clock = (0.0, 0.0)  # (wall, simulated) at the last change of speed or pause

    def key(self, keycode: int) -> None:
        """Key callback (the viewer's thread): pause, slower, faster."""
        with self._lock:
            if keycode == KEY_SPACE:
                self.paused = not self.paused
            elif keycode == KEY_MINUS:
                self.speed = max(MIN_SPEED, 0.5 * self.speed)
            elif keycode == KEY_EQUAL:
                self.speed = min(1.0, 2.0 * self.speed)
            else:
                return
            self._rebase = True

    _rebase = False

    def _open(self, plant: Any) -> None:
        launch = self._launch
        if launch is None:
            import mujoco.viewer

            launch = mujoco.viewer.launch_passive
        before = set(threading.enumerate())
        self._handle = handle = launch(plant.model, plant.data, key_callback=self.key)
        # The viewer's own thread: joined on close, so it has torn its GL context down before
        # the interpreter exits (killing it mid-teardown can crash the process).
        self._threads = [t for t in threading.enumerate() if t not in before]
        with handle.lock():
            scn = handle.user_scn
            if scn is not None:
                scn.ngeom = 0
                add_path(scn, self._path)
            cam = handle.cam
            if cam is not None:  # follow the robot from behind-left, above
                import mujoco

                cam.type = mujoco.mjtCamera.mjCAMERA_TRACKING
                cam.trackbodyid = mujoco.mj_name2id(
                    plant.model, mujoco.mjtObj.mjOBJ_BODY, "chassis"
                )
                cam.distance, cam.elevation, cam.azimuth = 4.5, -30.0, -120.0
        if self._on_open is not None:
            self._on_open()

    def __call__(self, k: int, plant: Any, trace: Mapping[str, np.ndarray]) -> bool:
        """Loop hook: sync the viewer, keep to the wall clock; True once the window closed."""
        sim_t = k * self.dt
        if self._handle is None:
            self._open(plant)
            self._clock = (time.perf_counter(), sim_t)
        handle = self._handle
        while True:
            if not handle.is_running():
                self.closed_at = sim_t
                return True
            with self._lock:
                paused, speed = self.paused, self.speed
                if self._rebase:  # a new speed or a resume counts from now
                    self._clock = (time.perf_counter(), sim_t)
                    self._rebase = False
            if not paused:
                break
            handle.sync()
            time.sleep(FRAME_S)
        wall0, sim0 = self._clock
        ahead = wall0 + (sim_t - sim0) / speed - time.perf_counter()
        if ahead > 0:
            time.sleep(ahead)
        handle.sync()
        self.frames += 1
        return False

    def close(self) -> None:
        """Close the window (if it is still open) and wait for the viewer's thread to end."""
        if self._handle is not None:
            self._handle.close()
            self._handle = None
        for thread in self._threads:
            thread.join(timeout=10.0)
        self._threads = []
