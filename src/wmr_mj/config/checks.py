"""Every check that can be made from a scenario, as one table run at load.

Each :class:`Check` names a dotted key (``*`` stands for every controller, ``[*]`` for every
list item), a predicate and what was expected; each :class:`Rule` runs a constraint that the
layer owning it declares as a function raising :class:`~wmr_mj.errors.ParamError` (the MuJoCo
plant's step, time constants, robot and tyre; the control period in physics steps; each
controller's parameters, by its parameter class's ``check``), the same function that the
plant or the controller calls when it is built.
The first failure is reported as one line ``FILE: KEY: expected WHAT, got VALUE``.
Single-field ranges of a component's own parameters stay in its dataclass
(``__post_init__``); this table holds what relates fields to each other or to the physics,
what no dataclass says (names, finiteness of untyped fields, sensor rates) and the scale
guards (:mod:`.scale`).
"""

from __future__ import annotations

import functools
import re
from collections.abc import Callable, Iterator
from dataclasses import dataclass, fields, is_dataclass
from typing import Any

from ..errors import InputError, ParamError
from . import scale
from .schema import check_number

MAX_NAME_BYTES = 200
"""Longest scenario name, UTF-8 bytes: outputs are named ``NAME_CONTROLLER.metrics.json``
and must stay within the file systems' 255 bytes."""

MAX_SEED = 2**128 - 1
"""Largest seed: 128 bits, the size of numpy's own fresh seeds (``SeedSequence().entropy``),
room enough that seeds drawn at random never meet."""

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


@dataclass(frozen=True)
class Rule:
    """A constraint declared by its owner: ``check`` raises ParamError for what it refuses.

    ``at`` is the dotted path of the object handed to ``check`` (``*`` and ``[*]`` as in
    :class:`Check`); the key reported is ``key`` if given, else ``at``'s concrete path and
    the ParamError's own key (``plant.mujoco`` + ``contact_timeconst``); ``plant_robot``
    (the robot the plant simulates: a member's true robot) is reported as ``robot``.
    """

    at: str
    check: Callable[[Ctx], None]
    when: Callable[[Any], bool] = lambda s: True
    key: str | None = None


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
    elif isinstance(getattr(type(obj), part, None), property):  # plant_robot
        yield part, getattr(obj, part), obj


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


@functools.lru_cache(maxsize=64)
def compile_error(robot: Any, params: Any, physics_dt: float) -> str | None:
    """MuJoCo's complaint about the model of ``robot`` (on flat ground), or None if it builds.

    The robot is built by the plant's own :func:`~wmr_mj.plants.mujoco.build_model`, so
    whatever MuJoCo's compiler refuses (a body's mass or inertia under ``mjMINVAL``, for one)
    is found at load. Patches and textures are left out: they cost compile time, not validity.
    """
    from ..plants.mujoco import build_model
    from ..plants.terrain import Terrain

    try:
        build_model(robot, Terrain(), params, physics_dt, textures=False)
    except ParamError as exc:
        return str(exc)
    except ValueError as exc:  # MuJoCo's compiler
        lines = str(exc).strip().splitlines() or [type(exc).__name__]
        return lines[0].removeprefix("Error: ")
    return None


def _mujoco(s: Any) -> bool:
    return bool(s.plant.kind == "mujoco")


def _dt(c: Ctx) -> float:
    return float(c.s.plant.physics_dt)


def _control_period(c: Ctx) -> None:
    from ..plants.timing import whole_steps

    whole_steps(c.value, c.s.plant.physics_dt)


def _physics_step(c: Ctx) -> None:
    from ..plants.mujoco.params import check_step

    check_step(c.value)


def _time_constants(c: Ctx) -> None:
    from ..plants.mujoco.params import check_time_constants

    check_time_constants(c.value, _dt(c))


def _robot(c: Ctx) -> None:
    from ..plants.mujoco.model import check_robot

    check_robot(c.value)


def _compiles(c: Ctx) -> None:
    why = compile_error(c.value, c.s.plant.mujoco, _dt(c))
    if why is not None:
        raise ParamError("", f"a robot MuJoCo can build (MuJoCo: {why})", c.value)


def _tire(c: Ctx) -> None:
    from ..plants.mujoco.contact import check_stiffness
    from ..plants.mujoco.model import spin_mass

    p, robot = c.value, c.s.plant_robot
    if p.tire != "coulomb":
        why = check_stiffness(p, spin_mass(robot, p), robot.m, _dt(c))
        if why:
            raise ParamError("tire_relaxation_x", why, p.tire_relaxation_x)


def _controller(c: Ctx) -> None:
    # each controller's parameters against the robot and the control period, as declared by
    # its parameter class (``check``, see wmr_mj.control.registry.register)
    hook = getattr(c.value, "check", None) if is_dataclass(c.value) else None
    if callable(hook):
        hook(c.s.robot, c.s.plant.control_dt)


CHECKS: tuple[Check | Rule, ...] = (
    # Names and single values the top level owns.
    Check("name", lambda c: is_stem(c.value),
          f"a file stem: 1 to {MAX_NAME_BYTES} bytes, no '/', '\\', control character, "
          "leading '.' or surrounding space"),
    Check("duration", lambda c: c.value > 0, "a number > 0 (s)"),
    Check("eval_window", lambda c: 0 <= c.value[0] < c.value[1] and c.value[0] < c.s.duration,
          lambda c: f"[t0, t1] with 0 <= t0 < t1 and t0 < duration ({c.s.duration})"),
    Check("divergence_error", lambda c: c.value > 0, "a number > 0 (m)"),
    Check("settling_threshold", lambda c: c.value > 0, "a number > 0 (m)"),
    Check("seed", lambda c: 0 <= c.value <= MAX_SEED, "an integer in 0..2**128 - 1"),
    Check("plant.physics_dt", lambda c: c.value > 0, "a number > 0 (s)"),
    Check("plant.control_dt", lambda c: c.value > 0, "a number > 0 (s)"),
    # Scale: what the run will cost (before anything divides by a tiny step).
    Check("duration", lambda c: scale.trace_bytes(c.s) <= scale.trace_budget(),
          lambda c: f"at most {scale.trace_budget() / scale.trace_bytes(c.s) * c.s.duration:.4g}"
          f" s at control_dt = {c.s.plant.control_dt} s, for the trace (this duration's: "
          f"{scale.gib(scale.trace_bytes(c.s))}) to fit the budget of "
          f"{scale.gib(scale.trace_budget())} (half the memory available)"),
    Check("plant.physics_dt", lambda c: scale.physics_steps(c.s) <= scale.MAX_PHYSICS_STEPS,
          lambda c: f"a step giving at most {scale.MAX_PHYSICS_STEPS:.0e} physics steps "
          f"(this one gives {scale.physics_steps(c.s):.3g} over duration {c.s.duration} s)"),
    Rule("plant.control_dt", _control_period, key="plant.control_dt"),
    Check("duration", lambda c: c.value >= c.s.plant.control_dt,
          lambda c: f"at least one control period ({c.s.plant.control_dt} s)"),
    # The MuJoCo plant: what its constructor and build_spec check, declared there.
    Rule("plant.physics_dt", _physics_step, _mujoco, key="plant.physics_dt"),
    Rule("plant.mujoco", _time_constants, _mujoco),
    Rule("plant_robot", _robot, _mujoco),
    Rule("plant_robot", _compiles, _mujoco, key="robot"),
    Rule("plant.mujoco", _tire, _mujoco),
    # Sensors: the hold between samples is 1 / (rate control_dt) periods; a tiny rate
    # overflows it.
    Check("sensors.rate", lambda c: c.value == 0 or c.value >= MIN_SENSOR_RATE,
          f"0 (every control period) or a rate >= {MIN_SENSOR_RATE:g} Hz"),
    # Controllers: what each parameter class checks against the robot and the control period.
    Rule("controller.*", _controller),
)  # fmt: skip
"""The checks, in the order they run: the first failure is the one reported."""


def _got(value: Any) -> str:
    got = repr(list(value) if isinstance(value, tuple) else value)
    return got if len(got) <= 80 else f"{got[:60]}... ({len(got)} characters)"


def _shown(key: str) -> str:
    """The scenario key of a concrete path: a member's ``true_robot`` is its ``robot``."""
    for alias in ("true_robot", "plant_robot"):
        if key == alias or key.startswith((f"{alias}.", f"{alias}[")):
            return "robot" + key[len(alias) :]
    return key


def _failure(check: Check | Rule, ctx: Ctx, key: str) -> tuple[str, str, Any] | None:
    """``(key, expected, got)`` if ``check`` refuses ``ctx``, else None."""
    if isinstance(check, Rule):
        try:
            check.check(ctx)
        except ParamError as exc:
            shown = check.key or ".".join(p for p in (_shown(key), exc.key) if p)
            return shown, exc.expected, exc.got
        except ArithmeticError:
            what = "a value whose check can be computed (this one under- or overflows)"
            return check.key or _shown(key), what, ctx.value
        return None
    try:
        ok = check.ok(ctx)
    except ArithmeticError:  # a degenerate value (a product that under- or overflows)
        ok = False
    if ok:
        return None
    try:
        what = check.expected if isinstance(check.expected, str) else check.expected(ctx)
    except ArithmeticError:
        what = "a value whose check can be computed (this one under- or overflows)"
    return _shown(key), what, ctx.value


def check_scenario(s: Any, file: str) -> None:
    """Run every check on the scenario ``s`` loaded from ``file``.

    Args:
        s: the scenario, or one of its ensemble members (whose ``true_robot`` the physical
            checks then judge, reported under ``robot``).
        file: what the message names first: the scenario's file, and for a member the
            member too (``bundled:dry_circle: member 3``).

    Raises:
        InputError: ``FILE: KEY: expected WHAT, got VALUE`` for the first failure.
    """
    for key, value in _numbers(s, ""):  # what untyped fields hold too
        check_number(value, _shown(key), file)
    for check in CHECKS:
        if not check.when(s):
            continue
        for key, value, owner in lookup(s, check.at if isinstance(check, Rule) else check.key):
            failure = _failure(check, Ctx(value, owner, s), key)
            if failure is not None:
                shown, what, got = failure
                raise InputError(
                    f"{file}: {shown}: expected {what}, got {_got(got)}{_drawn(s, key)}"
                )


def _drawn(s: Any, key: str) -> str:
    """Where a member's true robot came from, for a failure of ``key`` on it; else ``""``."""
    if s.true_robot is None or _shown(key) == key:
        return ""
    e = s.ensemble
    return (
        f" (the true robot of the member, drawn with ensemble.mass_sd = {e.mass_sd:g} and "
        f"ensemble.inertia_sd = {e.inertia_sd:g})"
    )
