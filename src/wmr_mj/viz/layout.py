"""Where runs go in a recording: entity prefixes, colours, panels and the map's extent.

Entity paths, with ``R`` the scenario root and ``P`` a run's prefix:

- one scenario: ``R = ""`` and ``P = /{controller}``; several scenarios: ``R = /{scenario}``
  and ``P = /{scenario}/{controller}`` (names sanitised to ``[A-Za-z0-9_-]``; a repeated
  prefix gets ``_2``, ``_3``, ...).
- ``R/terrain/ground``, ``R/terrain/patches``, ``R/terrain/circles``: the friction field,
  coloured by ``mu`` and labelled (once per scenario).
- ``R/reference/path`` (static line) and ``R/reference/target`` (moving point).
- ``R/robot_params/{tau_max, tau_min, m, I}``: constant lines for the time-series panels.
- ``P/path``: the driven path (static line).
- ``P/robot``: the pose (``Transform3D`` columns: axle centre at wheel height, yaw
  ``theta``) with ``chassis``, ``heading``, ``wheel_L``, ``wheel_R`` (and their ``spoke``)
  below it; the wheels spin with the integrated encoder rates ``psi_L``, ``psi_R``.
- ``P/trace/{channel}``: every trace channel as a scalar series (SI units as in
  :data:`wmr_mj.sim.CHANNELS`), plus ``P/trace/position_error`` = hypot(x_r - x, y_r - y), m.
  Samples that are NaN are left out; a channel that is NaN throughout is not logged.
- ``P/camera``: rendered MuJoCo frames, when a camera was asked for (``VideoStream`` H.264
  samples or JPEG ``EncodedImage``), on the same ``sim_time`` timeline.
"""

from __future__ import annotations

import re
from collections.abc import Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from .style import PALETTE

if TYPE_CHECKING:
    from ..sim import Run

TIMELINE = "sim_time"
"""Name of the timeline every time-varying entity is indexed by (a duration, s)."""

DERIVED = ("position_error",)
"""Series computed from the trace rather than copied from it."""


@dataclass(frozen=True)
class Panel:
    """One time-series panel of the blueprint.

    Attributes:
        title: the panel's name, with units.
        channels: trace channels (or :data:`DERIVED` names) overlaid for every run; the first
            is drawn in the run's colour, later ones in lighter tints of it.
        constants: names under ``R/robot_params`` drawn as grey reference lines.

    """

    title: str
    channels: tuple[str, ...]
    constants: tuple[str, ...] = ()


PANELS: tuple[Panel, ...] = (
    Panel("Position error [m]", ("position_error",)),
    Panel("Heading error e_theta [rad]", ("e_theta",)),
    Panel("Forward speed v, command v_c [m/s]", ("v", "v_c")),
    Panel("Yaw rate omega, command omega_c [rad/s]", ("omega", "omega_c")),
    Panel("Wheel torques tau_L, tau_R [N m]", ("tau_L", "tau_R"), ("tau_max", "tau_min")),
    Panel("Left slip: true slip_L, estimate slip_L_hat [-]", ("slip_L", "slip_L_hat")),
    Panel("Right slip: true slip_R, estimate slip_R_hat [-]", ("slip_R", "slip_R_hat")),
    Panel("Friction under the wheels mu_L, mu_R [-]", ("mu_L", "mu_R")),
    Panel("Observer d_hat_v [N], d_hat_omega [N m]", ("d_hat_v", "d_hat_omega")),
    Panel("Adaptive m_hat [kg], I_hat [kg m^2]", ("m_hat", "I_hat"), ("m", "I")),
)
"""The time-series panels, in display order (a grid of two columns)."""


@dataclass(frozen=True)
class RunSlot:
    """Where one run goes in the recording.

    Attributes:
        run: the run.
        prefix: its entity prefix (``/{controller}`` or ``/{scenario}/{controller}``).
        label: the prefix without its leading slash, used in legends.
        color: its RGB colour.

    """

    run: Run
    prefix: str
    label: str
    color: tuple[int, int, int]


@dataclass(frozen=True)
class ScenarioGroup:
    """The runs of one scenario and the root their shared entities live under.

    Attributes:
        name: the scenario's name.
        root: ``""`` when the recording holds one scenario, else ``/{scenario}``.
        slots: the scenario's runs, in the order given.

    """

    name: str
    root: str
    slots: tuple[RunSlot, ...]


def part(name: str) -> str:
    """Make an entity-path part of a free-text name: characters outside [A-Za-z0-9_-] become _."""
    return re.sub(r"[^A-Za-z0-9_\-]", "_", name) or "_"


def plan(runs: Sequence[Run]) -> list[ScenarioGroup]:
    """Group runs by scenario name and give each run its entity prefix and colour.

    Args:
        runs: the runs, in the order they should appear.

    Returns:
        One group per scenario, in order of first appearance.

    Raises:
        ValueError: ``runs`` is empty, or a run's trace has no samples.

    """
    if not runs:
        raise ValueError("write_recording needs at least one run")
    for run in runs:
        if len(run.trace.get("t", ())) == 0:
            raise ValueError(f"run {run.controller!r} of {run.scenario.name!r}: empty trace")
    names: list[str] = []
    for run in runs:
        if run.scenario.name not in names:
            names.append(run.scenario.name)
    single = len(names) == 1
    taken: set[str] = set()

    def unique(base: str) -> str:
        path, k = base, 1
        while path in taken:
            k += 1
            path = f"{base}_{k}"
        taken.add(path)
        return path

    groups: list[ScenarioGroup] = []
    for name in names:
        root = "" if single else unique(f"/{part(name)}")
        slots: list[RunSlot] = []
        for run in runs:
            if run.scenario.name != name:
                continue
            prefix = unique(f"{root}/{part(run.controller)}")
            color = PALETTE[len(slots) % len(PALETTE)]
            slots.append(RunSlot(run, prefix, prefix.lstrip("/"), color))
        groups.append(ScenarioGroup(name, root, tuple(slots)))
    return groups


def series_path(prefix: str, channel: str) -> str:
    """Entity path of a run's scalar series ``channel`` (a trace channel or derived name)."""
    return f"{prefix}/trace/{channel}"


def camera_path(prefix: str) -> str:
    """Entity path of a run's rendered camera frames."""
    return f"{prefix}/camera"


def extent(group: ScenarioGroup) -> tuple[float, float, float, float]:
    """``(xmin, xmax, ymin, ymax)`` of the group's paths and finite patches plus a margin, m."""
    xs: list[np.ndarray] = []
    ys: list[np.ndarray] = []
    for slot in group.slots:
        tr = slot.run.trace
        for cx, cy in (("x", "y"), ("x_r", "y_r")):
            if cx in tr and cy in tr:
                xs.append(np.asarray(tr[cx], dtype=np.float64))
                ys.append(np.asarray(tr[cy], dtype=np.float64))
    terrain = group.slots[0].run.scenario.terrain
    for p in terrain.patches:
        bounds = p.form.bounds  # None: open along an axis (a strip)
        if bounds is not None:
            xs.append(np.array(bounds[:2], dtype=np.float64))
            ys.append(np.array(bounds[2:], dtype=np.float64))
    x = np.concatenate(xs) if xs else np.zeros(1)
    y = np.concatenate(ys) if ys else np.zeros(1)
    x = x[np.isfinite(x)]
    y = y[np.isfinite(y)]
    if x.size == 0 or y.size == 0:
        x = y = np.zeros(1)
    margin = 1.0 + 0.1 * max(float(np.ptp(x)), float(np.ptp(y)))
    return (
        float(x.min()) - margin,
        float(x.max()) + margin,
        float(y.min()) - margin,
        float(y.max()) + margin,
    )
