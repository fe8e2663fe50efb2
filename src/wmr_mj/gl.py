"""MuJoCo's GL backend on a machine without a display.

MuJoCo reads ``MUJOCO_GL`` once, when it is imported, and without it tries GLFW, which needs
a display: headless, a frame then fails deep inside MuJoCo. :func:`default_gl` picks an
offscreen backend before mujoco is imported (``wmr-mj`` and ``import wmr_mj.envs`` call it);
:func:`offscreen_ready` says whether frames can render (the camera check asks it).
"""

from __future__ import annotations

import os
import sys

OFFSCREEN = ("egl", "osmesa")
"""MuJoCo's backends that render without a display (Linux)."""


def no_display() -> bool:
    """Whether this is Linux with neither ``DISPLAY`` nor ``WAYLAND_DISPLAY`` set."""
    return sys.platform.startswith("linux") and not (
        os.environ.get("DISPLAY") or os.environ.get("WAYLAND_DISPLAY")
    )


def default_gl() -> str | None:
    """Pick MuJoCo's offscreen GL backend where none is set and no display is there.

    Headless on Linux this sets ``MUJOCO_GL`` to ``egl`` where libEGL is found, else to
    ``osmesa`` where libOSMesa is; an explicit ``MUJOCO_GL`` is left alone, and so is a
    process that has imported mujoco already (too late to choose).

    Returns:
        The backend set, or None when nothing was changed.
    """
    import ctypes.util

    if "MUJOCO_GL" in os.environ or not no_display() or "mujoco" in sys.modules:
        return None
    for backend, lib in zip(OFFSCREEN, ("EGL", "OSMesa"), strict=True):
        if ctypes.util.find_library(lib):
            os.environ["MUJOCO_GL"] = backend
            return backend
    return None


def offscreen_ready() -> bool:
    """Whether camera frames can render: a display, or ``MUJOCO_GL`` an offscreen backend."""
    return not no_display() or os.environ.get("MUJOCO_GL", "").strip().lower() in OFFSCREEN
