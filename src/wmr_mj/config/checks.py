"""Every check that can be made from a scenario, as one table run at load.

Each :class:`Check` names a dotted key (``*`` stands for every controller, ``[*]`` for every
list item), a predicate and what was expected; the first failing one is reported as one line
``FILE: KEY: expected WHAT, got VALUE``. Single-field ranges of a component's own parameters
stay in its dataclass (``__post_init__``); this table holds what relates fields to each other
or to the physics (the observer gain and the control period, time constants and the physics
step, the robot's inertia and its wheels), what no dataclass says (names, finiteness of
untyped fields, sensor rates) and the scale guards (:mod:`.scale`). Several checks repeat one
that the plant or a controller makes again when it is built; those late copies can go.
"""

from __future__ import annotations

import functools
import math
import re
from collections.abc import Callable, Iterator
from dataclasses import dataclass, fields, is_dataclass
from typing import Any

from ..errors import InputError
from . import scale
from .schema import check_number

MAX_NAME_BYTES = 200
"""Longest scenario name, UTF-8 bytes: outputs are named ``NAME_CONTROLLER.metrics.json``
and must stay within the file systems' 255 bytes."""

MIN_SENSOR_RATE = 1e-6
"""Slowest pose sensor, Hz (one sample in 11.6 days: slower is no sensor at all)."""

_STEM = re.compile(r"[^/\\\x00-\x1f\x7f]*")


def is_stem(name: str) -> bool:
    """Whether ``name`` can be a file stem: no separator, control character or leading dot."""
    return (
        bool(name)
        and _STEM.fullmatch(name) is not None
        and not name.startswith(".")
        and name == name.strip()
        and len(name.encode("utf-8", "surrogatepass")) <= MAX_NAME_BYTES
    )


@dataclass(frozen=True)
class Ctx:
    """What a predicate sees: the value, the object holding it, and the whole scenario."""

    value: Any
    owner: Any
    s: Any


@dataclass(frozen=True)
class Check:
    """One declarative check: ``key`` must satisfy ``ok``; else ``expected`` is the message."""

    key: str
    ok: Callable[[Ctx], bool]
    expected: str | Callable[[Ctx], str]
    when: Callable[[Any], bool] = lambda s: True


def _children(obj: Any, part: str) -> Iterator[tuple[str, Any, Any]]:
    """``(name, value, owner)`` of ``obj``'s child ``part`` (``*``: every child)."""
    if type(obj).__name__ == "ControllerConfig":  # controller.<name>: that one's parameters
        items: dict[str, Any] = {"kind": obj.kind, **obj.params}
    elif is_dataclass(obj):
        items = {f.name: getattr(obj, f.name) for f in fields(obj)}
    elif isinstance(obj, tuple | list):
        items = {f"[{i}]": v for i, v in enumerate(obj)}
    else:
        return
    if part == "*":
        yield from ((k, v, obj) for k, v in items.items())
    elif part in items:
        yield part, items[part], obj


def lookup(s: Any, key: str) -> Iterator[tuple[str, Any, Any]]:
    """``(concrete dotted key, value, owner)`` for every field of ``s`` that ``key`` names."""
    parts = [p for seg in key.split(".") for p in re.split(r"(?=\[\*\])", seg)]
    level: list[tuple[str, Any, Any]] = [("", s, None)]
    for part in parts:
        nxt = []
        for name, obj, _ in level:
            sub = "*" if part == "[*]" else part
            for child, value, owner in _children(obj, sub):
                joined = f"{name}{child}" if child.startswith("[") else f"{name}.{child}"
                nxt.append((joined.lstrip("."), value, owner))
        level = nxt
    return iter(level)


def _numbers(obj: Any, key: str) -> Iterator[tuple[str, float]]:
    """Every number in ``obj``'s tree, with its dotted key (controller tables by name)."""
    if isinstance(obj, float | int) and not isinstance(obj, bool):
        yield key, obj
    elif isinstance(obj, tuple | list) or is_dataclass(obj) or hasattr(obj, "params"):
        for child, value, _ in _children(obj, "*"):
            sep = "" if child.startswith("[") or not key else "."
            yield from _numbers(value, f"{key}{sep}{child}")


@functools.cache
def wheel_geometry() -> tuple[float, float]:
    """``(wheel mass fraction, wheel half width m)`` of the bundled MJCF robot."""
    from importlib import resources

    import mujoco

    xml = (resources.files("wmr_mj") / "assets" / "wmr.xml").read_text(encoding="utf-8")
    spec = mujoco.MjSpec.from_string(xml)
    wheel, chassis = spec.body("wheel_L"), spec.body("chassis")
    frac = wheel.mass / (chassis.mass + 2 * wheel.mass)
    return float(frac), float(spec.geom("wheel_L").size[1])


def wheels_yaw(robot: Any) -> float:
    """Yaw inertia the two wheels take of ``robot.I`` in the MuJoCo model, kg m^2."""
    frac, hw = wheel_geometry()
    m_w = frac * robot.m
    return 2 * (m_w * robot.b**2 + m_w * (3 * robot.r**2 + 4 * hw * hw) / 12)


def shortest_relaxation(s: Any) -> float:
    """Shortest ``tire_relaxation_x`` whose contact spring the physics step resolves, m.

    The spring ``c_kappa m g / sigma_x`` against the wheel's spin inertia at its rim must have
    ``omega_n physics_dt <= 0.7`` (it is integrated explicitly).
    """
    p, robot, dt = s.plant.mujoco, s.plant_robot, s.plant.physics_dt
    m_w = wheel_geometry()[0] * robot.m
    spin_mass = (0.5 * m_w * robot.r**2 + p.wheel_armature) / robot.r**2
    return p.tire_slip_stiffness * robot.m * 9.81 * (dt / 0.7) ** 2 / spin_mass


def _observer_floor(c: Ctx, which: str) -> float:
    """Smallest estimate (m or I) the adaptive law can reach: the observer's pole bound."""
    from ..control.adaptive import outer_bounds

    lo, hi = c.owner.m_bounds_rel if which == "m" else c.owner.I_bounds_rel
    nominal = c.s.robot.m if which == "m" else c.s.robot.I
    return outer_bounds(lo * nominal, hi * nominal)[0]


@functools.lru_cache(maxsize=64)
def compile_error(robot: Any, params: Any, physics_dt: float) -> str | None:
    """MuJoCo's complaint about the model of ``robot`` (on flat ground), or None if it builds.

    The robot is built by the plant's own :func:`build_model`, so whatever MuJoCo's compiler
    refuses (a body's mass or inertia under ``mjMINVAL``, for one) is found at load. Friction
    patches are visual geoms only and are left out: they cost compile time, not validity.
    """
    import importlib

    from ..errors import ParamError
    from ..plants.terrain import Terrain

    build = importlib.import_module("wmr_mj.plants.mujoco").build_model
    try:
        build(robot, Terrain(), params, physics_dt)
    except ParamError as exc:
        return str(exc)
    except ValueError as exc:  # MuJoCo's compiler
        lines = str(exc).strip().splitlines() or [type(exc).__name__]
        return lines[0].removeprefix("Error: ")
    return None


def _max_physics_dt() -> float:
    import importlib

    return float(importlib.import_module("wmr_mj.plants.mujoco").MAX_PHYSICS_DT)


def _mujoco(s: Any) -> bool:
    return bool(s.plant.kind == "mujoco")


def _dt(c: Ctx) -> float:
    return float(c.s.plant.physics_dt)


def _multiple(c: Ctx) -> bool:
    ratio = c.value / c.s.plant.physics_dt
    if not math.isfinite(ratio):
        return False
    return round(ratio) >= 1 and abs(ratio - round(ratio)) <= 1e-9 * max(1.0, ratio)


CHECKS: tuple[Check, ...] = (
    # Names and single values the top level owns.
    Check("name", lambda c: is_stem(c.value),
          f"a file stem: 1 to {MAX_NAME_BYTES} bytes, no '/', '\\', control character, "
          "leading '.' or surrounding space"),
    Check("duration", lambda c: c.value > 0, "a number > 0 (s)"),
    Check("eval_window", lambda c: 0 <= c.value[0] < c.value[1] and c.value[0] < c.s.duration,
          lambda c: f"[t0, t1] with 0 <= t0 < t1 and t0 < duration ({c.s.duration})"),
    Check("divergence_error", lambda c: c.value > 0, "a number > 0 (m)"),
    Check("settling_threshold", lambda c: c.value > 0, "a number > 0 (m)"),
    Check("seed", lambda c: c.value >= 0, "an integer >= 0"),
    Check("plant.physics_dt", lambda c: c.value > 0, "a number > 0 (s)"),
    Check("plant.control_dt", lambda c: c.value > 0, "a number > 0 (s)"),
    # Scale: what the run will cost (before anything divides by a tiny step).
    Check("duration", lambda c: scale.trace_bytes(c.s) <= scale.trace_budget(),
          lambda c: f"at most {scale.trace_budget() / scale.trace_bytes(c.s) * c.s.duration:.4g}"
          f" s at control_dt = {c.s.plant.control_dt} s: the trace would take "
          f"{scale.gib(scale.trace_bytes(c.s))}, over the budget of "
          f"{scale.gib(scale.trace_budget())} (half the memory available)"),
    Check("plant.physics_dt", lambda c: scale.physics_steps(c.s) <= scale.MAX_PHYSICS_STEPS,
          lambda c: f"a step giving at most {scale.MAX_PHYSICS_STEPS:.0e} physics steps "
          f"(got {scale.physics_steps(c.s):.3g} over duration {c.s.duration} s)"),
    Check("plant.control_dt", _multiple,
          lambda c: f"a whole multiple of plant.physics_dt ({c.s.plant.physics_dt})"),
    Check("duration", lambda c: c.value >= c.s.plant.control_dt,
          lambda c: f"at least one control period ({c.s.plant.control_dt} s)"),
    # The MuJoCo plant (its constructor and build_spec check these again when built).
    Check("plant.physics_dt", lambda c: c.value <= _max_physics_dt(),
          lambda c: f"a step in (0, {_max_physics_dt()}] s for the MuJoCo plant", _mujoco),
    Check("plant.mujoco.contact_timeconst", lambda c: c.value >= 2 * _dt(c),
          lambda c: f"at least two physics steps ({2 * _dt(c)} s)", _mujoco),
    Check("plant.mujoco.friction_timeconst", lambda c: c.value >= 2 * _dt(c),
          lambda c: f"at least two physics steps ({2 * _dt(c)} s)", _mujoco),
    Check("robot.b", lambda c: c.value > 2 * wheel_geometry()[1],
          lambda c: f"a half track > {2 * wheel_geometry()[1]} m (the wheel width)", _mujoco),
    Check("robot.I", lambda c: c.value > wheels_yaw(c.s.robot),
          lambda c: f"a yaw inertia > {wheels_yaw(c.s.robot):.4g} kg m^2 (the wheels' own "
          f"share at m = {c.s.robot.m}, b = {c.s.robot.b}, r = {c.s.robot.r})", _mujoco),
    Check("robot", lambda c: compile_error(c.s.plant_robot, c.s.plant.mujoco, _dt(c)) is None,
          lambda c: "a robot MuJoCo can build (MuJoCo: "
          f"{compile_error(c.s.plant_robot, c.s.plant.mujoco, _dt(c))})", _mujoco),
    Check("plant.mujoco.tire_relaxation_x",
          lambda c: c.owner.tire == "coulomb" or c.value >= shortest_relaxation(c.s),
          lambda c: f"a relaxation length >= {shortest_relaxation(c.s):.4g} m at physics_dt = "
          f"{c.s.plant.physics_dt} s (a stiffer contact needs a shorter step)", _mujoco),
    # Sensors: the hold between samples is 1 / (rate control_dt) periods; a tiny rate
    # overflows it.
    Check("sensors.rate", lambda c: c.value == 0 or c.value >= MIN_SENSOR_RATE,
          f"0 (every control period) or a rate >= {MIN_SENSOR_RATE:g} Hz"),
    # Controllers (their constructors check the observer again when built).
    Check("controller.*.l1",
          lambda c: not c.owner.use_observer
          or c.value * c.s.plant.control_dt < _observer_floor(c, "m"),
          lambda c: f"l * control_dt < {_observer_floor(c, 'm'):.4g} (the smallest reachable "
          "estimate) so the discrete observer converges"),
    Check("controller.*.l2",
          lambda c: not c.owner.use_observer
          or c.value * c.s.plant.control_dt < _observer_floor(c, "I"),
          lambda c: f"l * control_dt < {_observer_floor(c, 'I'):.4g} (the smallest reachable "
          "estimate) so the discrete observer converges"),
)  # fmt: skip
"""The checks, in the order they run: the first failure is the one reported."""


def check_scenario(s: Any, file: str) -> None:
    """Run every check on the scenario ``s`` loaded from ``file``.

    Raises:
        InputError: ``FILE: KEY: expected WHAT, got VALUE`` for the first failure.
    """
    for key, value in _numbers(s, ""):  # what untyped fields hold too
        check_number(value, key, file)
    for check in CHECKS:
        if not check.when(s):
            continue
        for key, value, owner in lookup(s, check.key):
            ctx = Ctx(value, owner, s)
            try:
                ok = check.ok(ctx)
            except ArithmeticError:  # a degenerate value (a product that under- or overflows)
                ok = False
            if not ok:
                expected = check.expected
                try:
                    what = expected if isinstance(expected, str) else expected(ctx)
                except ArithmeticError:
                    what = "a value whose check can be computed (this one under- or overflows)"
                got = repr(list(value) if isinstance(value, tuple) else value)
                got = got if len(got) <= 80 else f"{got[:60]}... ({len(got)} characters)"
                raise InputError(f"{file}: {key}: expected {what}, got {got}")
