"""Scenarios: TOML files loaded into frozen dataclasses, with key-path overrides and validation.

Every table maps field by field onto a frozen parameter dataclass that has a default for every
field, so a scenario only states what differs from the defaults. Unknown keys, wrong types and
out-of-range values raise :class:`~wmr_mj.errors.InputError` with one line naming the file, the
dotted key and what was expected. Overrides name their keys by key path
(:mod:`wmr_mj.config.keys`, list items included: ``terrain.patches[0].mu``), whether given to
:func:`load_scenario` or to :meth:`Scenario.with_overrides` of a loaded scenario; both run
every load check.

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

import math
import os
from collections.abc import Mapping
from dataclasses import dataclass, field
from importlib import resources
from pathlib import Path
from typing import Any

from .config.checks import check_scenario
from .config.ensemble import EnsembleParams
from .config.ignored import warn_ignored
from .config.keys import KeyPath, Overrides, apply_overrides, parse_set
from .config.schema import convert, plain, to_dataclass
from .config.tomlfile import read_toml
from .control import registry
from .errors import InputError
from .plants.kinds import PLANTS
from .plants.terrain import Terrain
from .sensors import SensorParams
from .types import Pose, RobotParams

__all__ = [
    "ControllerConfig",
    "KeyPath",
    "PlantConfig",
    "Scenario",
    "apply_overrides",
    "bundled_dir",
    "bundled_names",
    "describe_all",
    "from_dict",
    "load_scenario",
    "parse_set",
    "resolve",
    "to_dataclass",
]


def _reference_params_cls() -> type:
    from .reference import ReferenceParams

    return ReferenceParams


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
        ensemble: members and perturbations (:mod:`wmr_mj.config.ensemble`).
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

    def tables(self) -> dict[str, Any]:
        """The scenario's values as a TOML tree: a file stating every key would load as it.

        Every table the scenario holds is there with every field (None being no key);
        ``source``, ``true_robot`` and ``member`` are not TOML keys and are not.
        """
        out = {k: plain(getattr(self, k)) for k in _TOP_SIMPLE}
        for k in _TOP_TABLES:
            if k != "controller" and getattr(self, k) is not None:
                out[k] = plain(getattr(self, k))
        out["controller"] = {"kind": self.controller.kind, **plain(self.controller.params)}
        return out

    def with_overrides(
        self,
        overrides: Overrides,
        where: str | None = None,
        *,
        true_robot: RobotParams | None = None,
        member: int | None = None,
    ) -> Scenario:
        """This scenario with ``overrides`` set in its :meth:`tables`, checked as a load is.

        ``s.with_overrides(ov)`` equals ``load_scenario(file, ov)`` where ``s`` was loaded
        from ``file`` (but that ``s`` holds every table it loaded: overriding ``plant.kind``
        keeps the other plant's parameters). A key the new settings ignore warns only when
        ``overrides`` sets it.

        Args:
            overrides: key paths to values, applied in order (as ``load_scenario``'s:
                ``{"terrain.patches[0].mu": 0.1, "reference.v": 1.5}``).
            where: the label errors and warnings start with (default: ``source``, which
                the result keeps).
            true_robot: the plant's robot when it differs from ``robot`` (an ensemble
                member's; not a TOML key); None keeps this scenario's.
            member: the ensemble member index (not a TOML key); None keeps this scenario's.

        Raises:
            InputError: a key or value the load checks refuse (``WHERE: KEY: expected ...``).
            TypeError: ``overrides`` is not a mapping.
        """
        if not isinstance(overrides, Mapping):
            raise TypeError(
                "with_overrides: overrides: expected a mapping of key paths to values like "
                f'{{"terrain.mu": 0.3}}, got {type(overrides).__name__} {overrides!r}'
            )
        label = self.source if where is None else where
        tree = self.tables()
        apply_overrides(tree, overrides, label)
        out = _build(
            tree,
            label,
            source=self.source,
            true_robot=self.true_robot if true_robot is None else true_robot,
            member=self.member if member is None else member,
        )
        check_scenario(out, label)
        warn_ignored(tree, out, label, only=list(overrides))
        return out


# --------------------------------------------------------------------------- finding files


def bundled_dir() -> Path:
    """Folder of the bundled scenarios inside the installed package."""
    return Path(str(resources.files("wmr_mj") / "scenarios"))


def bundled_names() -> list[str]:
    """Names of the bundled scenarios, sorted."""
    return sorted(p.stem for p in bundled_dir().glob("*.toml"))


def resolve(path_or_name: str | Path) -> tuple[Path, str]:
    """Map a path or a bundled scenario's name to ``(file, source label)``."""
    return resolve_file(path_or_name, bundled_dir(), "scenario")


def resolve_file(path_or_name: str | Path, folder: Path, what: str) -> tuple[Path, str]:
    """Map a path, or the name of a ``.toml`` file in ``folder``, to ``(file, source label)``.

    Args:
        path_or_name: a path (a ``.toml`` suffix or a ``/`` says so), or a bundled name.
        folder: where the bundled files are.
        what: the kind of file, for messages (``"scenario"``, ``"family"``).

    Raises:
        InputError: a folder, a missing file, or an unknown name (listing the bundled ones).
    """
    text = str(path_or_name)
    path = Path(text)
    if path.suffix == ".toml" or path.is_file() or "/" in text:
        if path.is_dir():
            raise InputError(f"{text}: is a folder; expected a {what} file")
        if not path.is_file():
            raise InputError(f"{text}: no such {what} file")
        return path, str(path)
    candidate = folder / f"{text}.toml"
    if candidate.is_file():
        return candidate, f"bundled:{text}"
    names = ", ".join(sorted(p.stem for p in folder.glob("*.toml")))
    raise InputError(f"unknown {what} {text!r}; expected a .toml path or one of: {names}")


# --------------------------------------------------------------------------- loading


def _plant(raw: Any, file: str) -> PlantConfig:
    if raw is None:
        raw = {}
    if not isinstance(raw, Mapping):
        raise InputError(f"{file}: plant: expected a table, got {raw!r}")
    raw = dict(raw)
    sub = {kind: raw.pop(kind, None) for kind in PLANTS}
    base = to_dataclass(_PlantBase, raw, "plant", file)
    if base.kind not in PLANTS:
        raise InputError(
            f"{file}: plant.kind: expected one of: {', '.join(PLANTS)}, got {base.kind!r}"
        )
    params = {}
    for kind, spec in PLANTS.items():
        # Only the selected plant's module must import; the other table is still checked
        # when it is given.
        if kind == base.kind or sub[kind] is not None:
            params[kind] = to_dataclass(spec.params_cls(), sub[kind], f"plant.{kind}", file)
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
    raw: Mapping[str, Any], file: str = "<memory>", overrides: Overrides | None = None
) -> Scenario:
    """Build a :class:`Scenario` from a raw TOML tree (after applying ``overrides``).

    An override indexing a list the tree lacks (``eval_window[1]`` in a file without
    ``eval_window``) indexes the default list.
    """
    tree: dict[str, Any] = plain(dict(raw))
    if overrides:
        apply_overrides(tree, overrides, file, _default_tables)
    scenario = _build(tree, file)
    check_scenario(scenario, file)
    warn_ignored(tree, scenario, file)
    return scenario


def _build(
    raw: Mapping[str, Any],
    file: str,
    source: str | None = None,
    true_robot: RobotParams | None = None,
    member: int = 0,
) -> Scenario:
    """The scenario of a TOML tree, each table converted and range checked by its dataclass.

    The checks across tables (:func:`check_scenario`) are the caller's.
    """
    for key in raw:
        if key not in _TOP_SIMPLE and key not in _TOP_TABLES:
            raise InputError(
                f"{file}: {key}: unknown key; expected one of: "
                f"{', '.join([*_TOP_SIMPLE, *_TOP_TABLES])}"
            )
    top = {k: convert(raw[k], hint, k, file) for k, hint in _TOP_SIMPLE.items() if k in raw}
    return Scenario(
        **top,
        plant=_plant(raw.get("plant"), file),
        robot=to_dataclass(RobotParams, raw.get("robot"), "robot", file),
        terrain=to_dataclass(Terrain, raw.get("terrain"), "terrain", file),
        reference=to_dataclass(_reference_params_cls(), raw.get("reference"), "reference", file),
        initial=to_dataclass(Pose, raw.get("initial"), "initial", file),
        controller=_controller(raw.get("controller"), file),
        sensors=to_dataclass(SensorParams, raw.get("sensors"), "sensors", file),
        source=file if source is None else source,
        true_robot=true_robot,
        ensemble=to_dataclass(EnsembleParams, raw.get("ensemble"), "ensemble", file),
        member=member,
    )


def _default_tables() -> dict[str, Any]:
    """The tables of a scenario that states nothing, both plants' included."""
    return _build({"plant": {kind: {} for kind in PLANTS}}, "<defaults>").tables()


def load_scenario(path_or_name: str | Path, overrides: Mapping[str, Any] | None = None) -> Scenario:
    """Load a scenario file or a bundled scenario by name.

    Args:
        path_or_name: a ``.toml`` path, or the name of a bundled scenario (``wmr-mj list``).
        overrides: key paths to values, applied in order before validation with the same
            meaning as ``--set`` (``{"terrain.mu": 0.3, "terrain.patches[0].mu": 0.1}``).

    Raises:
        InputError: the file is missing or malformed, or a key is unknown or out of range.
        TypeError: ``path_or_name`` is not a string or path, or ``overrides`` not a mapping.
    """
    if not isinstance(path_or_name, str | os.PathLike):
        raise TypeError(
            "load_scenario: path_or_name: expected a str or a path, got "
            f"{type(path_or_name).__name__} {path_or_name!r}"
        )
    if overrides is not None and not isinstance(overrides, Mapping):
        raise TypeError(
            "load_scenario: overrides: expected a mapping of dotted keys to values like "
            f'{{"terrain.mu": 0.3}}, got {type(overrides).__name__} {overrides!r}'
        )
    path, label = resolve(path_or_name)
    raw = read_toml(path, label)
    return from_dict(raw, label, overrides)


def describe_all() -> list[tuple[str, str]]:
    """``(name, description)`` of every bundled scenario."""
    out = []
    for name in bundled_names():
        path = bundled_dir() / f"{name}.toml"
        raw = read_toml(path, name)
        out.append((name, str(raw.get("description", ""))))
    return out
