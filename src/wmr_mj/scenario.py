"""Scenarios: TOML files loaded into frozen dataclasses, with dotted overrides and validation.

Every table maps field by field onto a frozen parameter dataclass that has a default for every
field, so a scenario only states what differs from the defaults. Unknown keys, wrong types and
out-of-range values raise :class:`~wmr_mj.errors.InputError` with one line naming the file, the
dotted key and what was expected.

Layout of a scenario file::

    name, description, duration (s), seed, eval_window = [t0, t1] (s), divergence_error (m),
    settling_threshold (m)
    [plant]        kind = "mujoco" | "ideal", physics_dt (s), control_dt (s)
    [plant.mujoco] MujocoParams      [plant.ideal]  IdealPlantParams
    [robot]        RobotParams       [terrain]      mu, [[terrain.patches]]
    [reference]    ReferenceParams   [initial]      x, y, theta
    [controller]   kind = NAME, and [controller.NAME] for each controller's own parameters
    [sensors]      SensorParams
    [ensemble]     EnsembleParams (members and their perturbations)
"""

from __future__ import annotations

import dataclasses
import importlib
import math
import re
import tomllib
import types
import typing
from collections.abc import Mapping
from dataclasses import dataclass, field
from importlib import resources
from pathlib import Path
from typing import Any

from .control import registry
from .errors import InputError, ParamError, require
from .experiments.ensemble import EnsembleParams
from .plants.terrain import Terrain
from .sensors import SensorParams
from .types import Pose, RobotParams

PLANT_KINDS = ("mujoco", "ideal")
MAX_PERIODS = 25_000_000
"""Longest run in control periods: its preallocated trace then takes about 8 GB."""
_PLANT_PARAMS = {
    "mujoco": ("wmr_mj.plants.mujoco", "MujocoParams"),
    "ideal": ("wmr_mj.plants.ideal", "IdealPlantParams"),
}


def _plant_params_cls(kind: str) -> type:
    module, name = _PLANT_PARAMS[kind]
    return getattr(importlib.import_module(module), name)


def _reference_params_cls() -> type:
    return importlib.import_module("wmr_mj.reference").ReferenceParams


@dataclass(frozen=True)
class PlantConfig:
    """Which plant, its time steps, and each plant's own parameters.

    Attributes:
        kind: ``"mujoco"`` or ``"ideal"``.
        physics_dt: physics (integrator) step, s.
        control_dt: control period, s; a whole multiple of ``physics_dt``.
        mujoco: :class:`wmr_mj.plants.mujoco.MujocoParams`.
        ideal: :class:`wmr_mj.plants.ideal.IdealPlantParams`.
    """

    kind: str = "mujoco"
    physics_dt: float = 0.001
    control_dt: float = 0.002
    mujoco: Any = None
    ideal: Any = None

    @property
    def substeps(self) -> int:
        """Physics steps per control period."""
        return round(self.control_dt / self.physics_dt)


@dataclass(frozen=True)
class ControllerConfig:
    """The controller a run uses and every controller's parameters.

    Attributes:
        kind: name of the controller ``run`` uses.
        params: controller name -> its parameter dataclass (defaults where the scenario has no
            table), for every registered controller.
    """

    kind: str = "paper"
    params: Mapping[str, Any] = field(default_factory=dict)


@dataclass(frozen=True)
class Scenario:
    """A named experiment.

    Attributes:
        name: short identifier.
        description: what the scenario shows, one or two sentences.
        duration: simulated time, s.
        seed: seed of every random draw (sensor noise).
        eval_window: ``[t0, t1]`` over which metrics are computed, s; ``t1`` beyond the run
            means its end, ``t0`` must lie inside the run.
        divergence_error: position error that stops the run as diverged, m.
        settling_threshold: position error under which a run counts as settled, m.
        plant, robot, terrain, reference, initial, controller, sensors: the components.
        source: where the scenario came from (a path or ``"bundled:NAME"``); not a TOML key.
        true_robot: the robot the plant simulates when it differs from ``robot``, the one the
            controllers nominally know (an ensemble member's perturbed mass and inertia); None
            means the same robot. Not a TOML key.
        ensemble: members and perturbations (:mod:`wmr_mj.experiments.ensemble`).
        member: which member of the ensemble this is (0: the nominal scenario). Not a TOML
            key.
    """

    name: str = "unnamed"
    description: str = ""
    duration: float = 10.0
    seed: int = 0
    eval_window: tuple[float, float] = (0.0, math.inf)
    divergence_error: float = 5.0
    settling_threshold: float = 0.05
    plant: PlantConfig = field(default_factory=PlantConfig)
    robot: RobotParams = field(default_factory=RobotParams)
    terrain: Terrain = field(default_factory=Terrain)
    reference: Any = None
    initial: Pose = field(default_factory=Pose)
    controller: ControllerConfig = field(default_factory=ControllerConfig)
    sensors: SensorParams = field(default_factory=SensorParams)
    source: str = "<memory>"
    true_robot: RobotParams | None = None
    ensemble: EnsembleParams = field(default_factory=EnsembleParams)
    member: int = 0

    @property
    def plant_robot(self) -> RobotParams:
        """The robot the plant simulates: ``true_robot`` if set, else ``robot``."""
        return self.true_robot if self.true_robot is not None else self.robot

    @property
    def controller_params(self) -> Any:
        """Parameters of the controller named by ``controller.kind``."""
        return self.controller.params[self.controller.kind]


# --------------------------------------------------------------------------- finding files


def bundled_dir() -> Path:
    """Folder of the bundled scenarios inside the installed package."""
    return Path(str(resources.files("wmr_mj") / "scenarios"))


def bundled_names() -> list[str]:
    """Names of the bundled scenarios, sorted."""
    return sorted(p.stem for p in bundled_dir().glob("*.toml"))


def resolve(path_or_name: str | Path) -> tuple[Path, str]:
    """Map a path or a bundled scenario's name to ``(file, source label)``."""
    text = str(path_or_name)
    path = Path(text)
    if path.suffix == ".toml" or path.is_file() or "/" in text:
        if not path.is_file():
            raise InputError(f"{text}: no such scenario file")
        return path, str(path)
    candidate = bundled_dir() / f"{text}.toml"
    if candidate.is_file():
        return candidate, f"bundled:{text}"
    raise InputError(
        f"unknown scenario {text!r}; expected a .toml path or one of: {', '.join(bundled_names())}"
    )


# --------------------------------------------------------------------------- overrides

_BARE = re.compile(r"^[A-Za-z_][A-Za-z0-9_\-]*$")
_KEY = re.compile(r"^[A-Za-z_][A-Za-z0-9_]*(\.[A-Za-z_][A-Za-z0-9_]*)*$")


def parse_set(text: str) -> tuple[str, Any]:
    """Parse one ``--set KEY=VALUE``: a dotted key and a TOML value (a bare word is a string)."""
    key, sep, raw = text.partition("=")
    key = key.strip()
    if not sep or not _KEY.match(key):
        raise InputError(f"--set {text!r}: expected KEY=VALUE with a dotted KEY like terrain.mu")
    raw = raw.strip()
    try:
        value = tomllib.loads(f"v = {raw}")["v"]
    except tomllib.TOMLDecodeError:
        if _BARE.match(raw):
            return key, raw
        raise InputError(
            f'--set {key}: expected a TOML value (number, true/false, "string", [list], '
            f"{{table}}), got {raw!r}"
        ) from None
    return key, value


def apply_overrides(raw: dict[str, Any], overrides: Mapping[str, Any], file: str) -> None:
    """Set each dotted key of ``overrides`` in the raw TOML tree ``raw`` (in place)."""
    for key, value in overrides.items():
        if not isinstance(key, str) or not _KEY.match(key):
            raise InputError(f"{file}: override {key!r}: expected a dotted key like terrain.mu")
        parts = key.split(".")
        node = raw
        for depth, part in enumerate(parts[:-1]):
            child = node.setdefault(part, {})
            if not isinstance(child, dict):
                where = ".".join(parts[: depth + 1])
                raise InputError(f"{file}: override {key}: {where} is a value, not a table")
            node = child
        node[parts[-1]] = _plain(value)


def _plain(value: Any) -> Any:
    """Python override values in the shape TOML would give (tuples become lists)."""
    if isinstance(value, tuple | list):
        return [_plain(v) for v in value]
    if isinstance(value, Mapping):
        return {k: _plain(v) for k, v in value.items()}
    if dataclasses.is_dataclass(value) and not isinstance(value, type):
        return {f.name: _plain(getattr(value, f.name)) for f in dataclasses.fields(value)}
    return value


# --------------------------------------------------------------------------- conversion


_TYPE_NAMES = {bool: "true or false", str: "a string"}


def _convert(value: Any, hint: Any, key: str, file: str) -> Any:
    """Check ``value`` against the type ``hint``; convert lists to tuples, ints to floats."""
    origin = typing.get_origin(hint)
    if origin in (typing.Union, types.UnionType):
        options = [a for a in typing.get_args(hint) if a is not type(None)]
        if value is None:
            return None
        errors = []
        for option in options:
            try:
                return _convert(value, option, key, file)
            except InputError as exc:
                errors.append(exc)
        raise errors[0]
    if hint is Any:
        return value
    if hint is float:
        if isinstance(value, bool) or not isinstance(value, int | float):
            raise InputError(f"{file}: {key}: expected a number, got {value!r}")
        return float(value)
    if hint is int:
        if isinstance(value, bool) or not isinstance(value, int):
            raise InputError(f"{file}: {key}: expected an integer, got {value!r}")
        return value
    if hint in (bool, str):
        if not isinstance(value, hint):
            raise InputError(f"{file}: {key}: expected {_TYPE_NAMES[hint]}, got {value!r}")
        return value
    if origin is tuple:
        args = typing.get_args(hint)
        if not isinstance(value, list | tuple):
            raise InputError(f"{file}: {key}: expected a list, got {value!r}")
        if len(args) == 2 and args[1] is Ellipsis:
            return tuple(_convert(v, args[0], f"{key}[{i}]", file) for i, v in enumerate(value))
        if len(value) != len(args):
            raise InputError(
                f"{file}: {key}: expected a list of {len(args)} items, got {list(value)!r}"
            )
        return tuple(
            _convert(v, a, f"{key}[{i}]", file)
            for i, (v, a) in enumerate(zip(value, args, strict=True))
        )
    if dataclasses.is_dataclass(hint):
        return to_dataclass(hint, value, key, file)  # type: ignore[arg-type]
    raise TypeError(f"unsupported parameter type {hint!r} at {key}")


def to_dataclass(cls: type, table: Any, where: str, file: str) -> Any:
    """Build the frozen dataclass ``cls`` from a TOML table, validating every key.

    Args:
        cls: a dataclass whose fields all have defaults.
        table: the TOML table (a dict); ``None`` gives the defaults.
        where: the dotted key of the table, for messages (``""`` at the top).
        file: the scenario's file, for messages.
    """
    if table is None:
        table = {}
    prefix = f"{where}." if where else ""
    if not isinstance(table, Mapping):
        raise InputError(f"{file}: {where}: expected a table, got {table!r}")
    hints = typing.get_type_hints(cls)
    fields = {f.name: f for f in dataclasses.fields(cls) if f.init}
    unknown = [k for k in table if k not in fields]
    if unknown:
        raise InputError(
            f"{file}: {prefix}{unknown[0]}: unknown key; expected one of: {', '.join(fields)}"
        )
    kwargs = {k: _convert(v, hints[k], prefix + k, file) for k, v in table.items()}
    try:
        return cls(**kwargs)
    except ParamError as exc:
        raise InputError(
            f"{file}: {prefix}{exc.key}: expected {exc.expected}, got {exc.got!r}"
        ) from None


# --------------------------------------------------------------------------- loading


def _plant(raw: Any, file: str) -> PlantConfig:
    if raw is None:
        raw = {}
    if not isinstance(raw, Mapping):
        raise InputError(f"{file}: plant: expected a table, got {raw!r}")
    raw = dict(raw)
    sub = {kind: raw.pop(kind, None) for kind in PLANT_KINDS}
    base = to_dataclass(_PlantBase, raw, "plant", file)
    if base.kind not in PLANT_KINDS:
        raise InputError(
            f"{file}: plant.kind: expected one of: {', '.join(PLANT_KINDS)}, got {base.kind!r}"
        )
    for key in ("physics_dt", "control_dt"):
        value = getattr(base, key)
        if not (math.isfinite(value) and value > 0):
            raise InputError(f"{file}: plant.{key}: expected a number > 0 (s), got {value!r}")
    ratio = base.control_dt / base.physics_dt
    if abs(ratio - round(ratio)) > 1e-9 * max(1.0, ratio) or round(ratio) < 1:
        raise InputError(
            f"{file}: plant.control_dt: expected a whole multiple of plant.physics_dt "
            f"({base.physics_dt}), got {base.control_dt}"
        )
    params = {}
    for kind in PLANT_KINDS:
        # Only the selected plant's module must import; the other table is still checked
        # when it is given.
        if kind == base.kind or sub[kind] is not None:
            params[kind] = to_dataclass(_plant_params_cls(kind), sub[kind], f"plant.{kind}", file)
        else:
            params[kind] = None
    return PlantConfig(
        base.kind, base.physics_dt, base.control_dt, params["mujoco"], params["ideal"]
    )


@dataclass(frozen=True)
class _PlantBase:
    kind: str = "mujoco"
    physics_dt: float = 0.001
    control_dt: float = 0.002


def _controller(raw: Any, file: str) -> ControllerConfig:
    if raw is None:
        raw = {}
    if not isinstance(raw, Mapping):
        raise InputError(f"{file}: controller: expected a table, got {raw!r}")
    specs = registry.controllers()
    kind = raw.get("kind", "paper")
    if not isinstance(kind, str) or kind not in specs:
        raise InputError(
            f"{file}: controller.kind: expected one of: {', '.join(specs)}, got {kind!r}"
        )
    for key in raw:
        if key != "kind" and key not in specs:
            raise InputError(
                f"{file}: controller.{key}: unknown key; expected kind or one of: "
                f"{', '.join(specs)}"
            )
    params = {
        name: to_dataclass(spec.params_cls, raw.get(name), f"controller.{name}", file)
        for name, spec in specs.items()
    }
    return ControllerConfig(kind, params)


_TOP_SIMPLE = {
    "name": str,
    "description": str,
    "duration": float,
    "seed": int,
    "eval_window": tuple[float, float],
    "divergence_error": float,
    "settling_threshold": float,
}
_TOP_TABLES = (
    "plant", "robot", "terrain", "reference", "initial", "controller", "sensors", "ensemble"
)  # fmt: skip


def from_dict(
    raw: Mapping[str, Any], file: str = "<memory>", overrides: Mapping[str, Any] | None = None
) -> Scenario:
    """Build a :class:`Scenario` from a raw TOML tree (after applying ``overrides``)."""
    tree: dict[str, Any] = _plain(dict(raw))
    if overrides:
        apply_overrides(tree, overrides, file)
    raw = tree
    for key in raw:
        if key not in _TOP_SIMPLE and key not in _TOP_TABLES:
            raise InputError(
                f"{file}: {key}: unknown key; expected one of: "
                f"{', '.join([*_TOP_SIMPLE, *_TOP_TABLES])}"
            )
    top = {k: _convert(raw[k], hint, k, file) for k, hint in _TOP_SIMPLE.items() if k in raw}
    scenario = Scenario(
        **top,
        plant=_plant(raw.get("plant"), file),
        robot=to_dataclass(RobotParams, raw.get("robot"), "robot", file),
        terrain=to_dataclass(Terrain, raw.get("terrain"), "terrain", file),
        reference=to_dataclass(_reference_params_cls(), raw.get("reference"), "reference", file),
        initial=to_dataclass(Pose, raw.get("initial"), "initial", file),
        controller=_controller(raw.get("controller"), file),
        sensors=to_dataclass(SensorParams, raw.get("sensors"), "sensors", file),
        source=file,
        ensemble=to_dataclass(EnsembleParams, raw.get("ensemble"), "ensemble", file),
    )
    _check_top(scenario, file)
    return scenario


def _check_top(s: Scenario, file: str) -> None:
    try:
        require(
            math.isfinite(s.duration) and s.duration > 0, "duration", "a number > 0 (s)", s.duration
        )
        lo, hi = s.eval_window
        require(
            lo >= 0 and hi > lo and lo < s.duration,
            "eval_window",
            f"[t0, t1] with 0 <= t0 < t1 and t0 < duration ({s.duration})",
            list(s.eval_window),
        )
        require(s.divergence_error > 0, "divergence_error", "a number > 0 (m)", s.divergence_error)
        require(
            s.settling_threshold > 0, "settling_threshold", "a number > 0 (m)", s.settling_threshold
        )
        require(s.seed >= 0, "seed", "an integer >= 0", s.seed)
        periods = s.duration / s.plant.control_dt
        require(
            periods <= MAX_PERIODS,
            "duration",
            f"at most {MAX_PERIODS * s.plant.control_dt:g} s at control_dt = "
            f"{s.plant.control_dt} s (the trace holds {MAX_PERIODS:.0e} periods)",
            s.duration,
        )
        require(
            s.duration >= s.plant.control_dt,
            "duration",
            f"at least one control period ({s.plant.control_dt} s)",
            s.duration,
        )
    except ParamError as exc:
        raise InputError(f"{file}: {exc.key}: expected {exc.expected}, got {exc.got!r}") from None


def load_scenario(path_or_name: str | Path, overrides: Mapping[str, Any] | None = None) -> Scenario:
    """Load a scenario file or a bundled scenario by name.

    Args:
        path_or_name: a ``.toml`` path, or the name of a bundled scenario (``wmr-mj list``).
        overrides: dotted keys to values, applied before validation with the same meaning as
            ``--set`` (``{"terrain.mu": 0.3, "terrain.patches": []}``).

    Raises:
        InputError: the file is missing or malformed, or a key is unknown or out of range.
    """
    path, label = resolve(path_or_name)
    try:
        raw = tomllib.loads(path.read_text(encoding="utf-8"))
    except tomllib.TOMLDecodeError as exc:
        raise InputError(f"{label}: not valid TOML: {exc}") from None
    except (OSError, UnicodeDecodeError) as exc:
        raise InputError(f"{label}: cannot read: {exc}") from None
    return from_dict(raw, label, overrides)


def describe_all() -> list[tuple[str, str]]:
    """``(name, description)`` of every bundled scenario."""
    out = []
    for name in bundled_names():
        path = bundled_dir() / f"{name}.toml"
        raw = tomllib.loads(path.read_text(encoding="utf-8"))
        out.append((name, str(raw.get("description", ""))))
    return out
