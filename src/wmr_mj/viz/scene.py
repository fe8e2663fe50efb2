"""The reference path: sampled over a scenario, and drawn into a MuJoCo scene.

The live stream plots the sampled path; the offscreen camera and the interactive viewer
draw it as thin flat capsules just above the floor, so the rendered frames show where the
robot should drive.
"""

from __future__ import annotations

import itertools
from typing import TYPE_CHECKING, Any

import numpy as np

if TYPE_CHECKING:
    from ..scenario import Scenario

PATH_RGBA = np.array([1.0, 0.55, 0.1, 1.0], dtype=np.float32)
"""Colour of the drawn path: orange, apart from the grey floor and the pale patches."""
PATH_WIDTH = 0.02
"""Capsule radius of the drawn path, m."""
PATH_Z = 0.004
"""Height of the drawn path above the floor, m (above the patch geoms)."""
PATH_SPACING_S = 0.05
"""Time between two points of the drawn path, s of the reference."""


def reference_trace(scenario: Scenario, spacing: float = 0.02) -> dict[str, np.ndarray]:
    """The reference path ``t, x_r, y_r`` sampled every ``spacing`` s over the scenario."""
    from ..reference import make_reference

    ref = make_reference(scenario.reference)
    t = np.arange(0.0, scenario.duration + 0.5 * spacing, spacing)
    samples = [ref.at(float(ti)) for ti in t]
    return {
        "t": t,
        "x_r": np.array([s.x_r for s in samples]),
        "y_r": np.array([s.y_r for s in samples]),
    }


def path_points(scenario: Scenario, spacing: float = PATH_SPACING_S) -> np.ndarray:
    """The reference path ``(N, 3)``, m, sampled every ``spacing`` s, at :data:`PATH_Z`."""
    tr = reference_trace(scenario, spacing)
    x, y = tr["x_r"], tr["y_r"]
    ok = np.isfinite(x) & np.isfinite(y)
    return np.column_stack([x[ok], y[ok], np.full(int(ok.sum()), PATH_Z)])


def add_path(scn: Any, points: np.ndarray, rgba: np.ndarray = PATH_RGBA) -> int:
    """Append the polyline ``points`` (``(N, 3)``, m) to ``scn`` as capsules; returns how many.

    Stops quietly when the scene is full (``maxgeom``): a path is decoration.
    """
    import mujoco

    added = 0
    zero3, eye9 = np.zeros(3), np.eye(3).ravel()
    capsule = mujoco.mjtGeom.mjGEOM_CAPSULE
    for a, b in itertools.pairwise(points):
        if scn.ngeom >= scn.maxgeom:
            break
        if np.allclose(a, b):
            continue
        g = scn.geoms[scn.ngeom]
        mujoco.mjv_initGeom(g, capsule, zero3, zero3, eye9, rgba)
        mujoco.mjv_connector(g, capsule, PATH_WIDTH, a, b)
        scn.ngeom += 1
        added += 1
    return added
