"""MuJoCo's GL backend headless: chosen before mujoco is imported, else frames refused in a line."""

from __future__ import annotations

import ctypes.util
import os
import re
import subprocess
import sys

import pytest

import wmr_mj
from wmr_mj.gl import default_gl, no_display, offscreen_ready

linux = pytest.mark.skipif(not sys.platform.startswith("linux"), reason="MUJOCO_GL is Linux's")


@pytest.fixture
def headless(monkeypatch):
    monkeypatch.delenv("DISPLAY", raising=False)
    monkeypatch.delenv("WAYLAND_DISPLAY", raising=False)
    return monkeypatch


@linux
def test_frames_without_a_display_need_an_offscreen_backend(headless) -> None:
    from wmr_mj.errors import ArgumentError
    from wmr_mj.viz.camera import check_camera

    scenario = wmr_mj.load_scenario("dry_circle")
    assert no_display()
    for value in ("", "glfw", "GLFW "):
        headless.setenv("MUJOCO_GL", value)
        assert not offscreen_ready()
        with pytest.raises(ArgumentError) as caught:
            check_camera("chase", scenario, 64, 48, 10.0)
        assert re.match(r"^--camera chase: no display.*MUJOCO_GL=egl", caught.value.flag())
    for value in ("egl", "osmesa", " EGL"):
        headless.setenv("MUJOCO_GL", value)
        assert offscreen_ready()
        check_camera("chase", scenario, 64, 48, 10.0)
    headless.setenv("DISPLAY", ":0")
    headless.setenv("MUJOCO_GL", "glfw")
    assert not no_display() and offscreen_ready()
    check_camera("chase", scenario, 64, 48, 10.0)


@linux
def test_default_gl_leaves_a_set_backend_and_an_imported_mujoco_alone(headless) -> None:
    headless.setenv("MUJOCO_GL", "glfw")
    assert default_gl() is None and os.environ["MUJOCO_GL"] == "glfw"
    headless.delenv("MUJOCO_GL")
    import mujoco  # noqa: F401  (imported: too late to choose)

    assert default_gl() is None and "MUJOCO_GL" not in os.environ


@linux
def test_the_env_refuses_frames_it_cannot_render(headless) -> None:
    gym = pytest.importorskip("gymnasium")
    import wmr_mj.envs

    headless.setenv("MUJOCO_GL", "glfw")
    with pytest.raises(
        wmr_mj.InputError, match=r"^Track-v0: camera chase: no display.*MUJOCO_GL=egl"
    ):
        gym.make("wmr_mj/Track-v0", scenario="dry_circle", render_mode="rgb_array")
    with pytest.raises(wmr_mj.InputError, match=r"render_mode 'human': no display"):
        gym.make("wmr_mj/Track-v0", scenario="dry_circle", render_mode="human")


@linux
@pytest.mark.slow
def test_importing_the_envs_picks_an_offscreen_backend() -> None:
    pytest.importorskip("gymnasium")
    env = {
        k: v for k, v in os.environ.items() if k not in ("MUJOCO_GL", "DISPLAY", "WAYLAND_DISPLAY")
    }
    code = "import os, wmr_mj.envs; print(os.environ.get('MUJOCO_GL'))"
    out = subprocess.run(
        [sys.executable, "-c", code], capture_output=True, text=True, env=env, check=True
    ).stdout.strip()
    expected = (
        "egl"
        if ctypes.util.find_library("EGL")
        else ("osmesa" if ctypes.util.find_library("OSMesa") else "None")
    )
    assert out == expected
