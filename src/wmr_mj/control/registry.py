"""Named controllers: each registers a parameter dataclass, a batched factory, its channels.

A scenario's ``[controller.NAME]`` table is turned into ``NAME``'s parameter dataclass (unknown
keys are errors), and the factory builds one controller for a batch from one parameter object
and one nominal robot per member and the control period. Several names may share a factory
(the paper's four do); its parameter objects may then be of each name's class. A controller
declares the trace channels it fills beyond the common ones (:data:`wmr_mj.types.INTERNALS`),
with their units, and its parameter class may declare a ``check(robot, control_dt)`` that the
scenario loader runs (what relates the parameters to the robot or the control period).

This module imports none of the controllers: the built-in ones register themselves from
:mod:`wmr_mj.control`, others through :func:`wmr_mj.register_controller`, or from another
installed package through an entry point of the group :data:`ENTRY_POINTS`, loaded the first
time the registry is listed or queried.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field, is_dataclass
from typing import Any

from ..errors import InputError
from ..types import INTERNALS, BatchController, RobotParams

Factory = Callable[[Sequence[Any], Sequence[RobotParams], float], BatchController]
"""``factory(params, robots, control_dt)``: one parameter object and nominal robot a member."""

ENTRY_POINTS = "wmr_mj.controllers"
"""The entry-point group of controllers from other packages: each names a module (or an
object in one) whose import registers them."""


@dataclass(frozen=True)
class ControllerSpec:
    """A registered controller.

    Attributes:
        name: the name used in scenarios and on the command line.
        description: one line for ``wmr-mj list``.
        params_cls: frozen dataclass of its parameters, a default for every field.
        factory: ``factory(params, robots, control_dt) -> BatchController``.
        channels: the trace channels it fills in ``internals`` beyond the common ones
            (:data:`wmr_mj.types.INTERNALS`), name -> SI unit, in the trace's order.
    """

    name: str
    description: str
    params_cls: type
    factory: Factory
    channels: Mapping[str, str] = field(default_factory=dict)

    @property
    def tunable(self) -> dict[str, str]:
        """The parameters ``wmr-mj tune`` searches by default: name -> SPEC.

        Declared as a ``TUNABLE`` class attribute of :attr:`params_cls` (SPECs as in
        :mod:`wmr_mj.experiments.space`); empty when it declares none.
        """
        return dict(getattr(self.params_cls, "TUNABLE", None) or {})


_REGISTRY: dict[str, ControllerSpec] = {}
_plugins_loaded = False


def _check_channels(name: str, channels: Any) -> dict[str, str]:
    """``channels`` as a dict, or TypeError/ValueError naming what is wrong with it."""
    where = f"register_controller({name!r}): channels"
    if not isinstance(channels, Mapping):
        raise TypeError(f"{where} must map channel names to units, got {channels!r}")
    out: dict[str, str] = {}
    for channel, unit in channels.items():
        if not (isinstance(channel, str) and channel.isidentifier()):
            raise TypeError(f"{where}: a channel name must be an identifier, got {channel!r}")
        if not isinstance(unit, str) or not unit:
            raise TypeError(f"{where}: the unit of {channel!r} must be a non-empty str (SI, "
                            f"'1' for a ratio), got {unit!r}")  # fmt: skip
        if channel in INTERNALS:
            raise ValueError(f"{where}: {channel!r} is a common channel (in every trace); "
                             "declare only the channels it adds")  # fmt: skip
        out[channel] = unit
    return out


def register(
    name: str,
    description: str,
    params_cls: type,
    factory: Factory,
    channels: Mapping[str, str] | None = None,
) -> None:
    """Add a controller to the registry.

    Args:
        name: unique name (scenarios' ``controller.kind``, ``--controller``).
        description: one line for ``wmr-mj list``.
        params_cls: a dataclass whose fields all have defaults (the ``[controller.NAME]``
            table). It may define ``check(self, robot, control_dt)``, raising
            :class:`~wmr_mj.errors.ParamError` for parameters the nominal robot or the
            control period (s) cannot take; the scenario loader calls it for every
            controller's table (the factory should call it too).
        factory: builds the batched controller, see :data:`Factory`. A factory registered
            under several names (the same object) gets the members of all of them that
            share a batch of :func:`wmr_mj.simulate_batch`, each with its own parameter
            class; :class:`~wmr_mj.sim.closed_loop.ClosedLoop` builds one a run of
            neighbouring members of one factory.
        channels: the trace channels the controller fills in ``internals`` beyond the
            common ones, name -> SI unit (``{"sigma_v": "m/s"}``). They reach ``Run.trace``,
            the recording and ``--trace`` under their names; an internal that is neither
            common nor declared is an error when the run starts.

    Raises:
        TypeError: an argument of the wrong type.
        ValueError: the name is taken, or a channel is a common one.
    """
    if not isinstance(name, str) or not name:
        raise TypeError(f"register_controller: name must be a non-empty str, got {name!r}")
    if not isinstance(description, str):
        raise TypeError(f"register_controller: description must be a str, got {description!r}")
    if not (isinstance(params_cls, type) and is_dataclass(params_cls)):
        raise TypeError(f"register_controller: params_cls must be a dataclass, got {params_cls!r}")
    if not callable(factory):
        raise TypeError(f"register_controller: factory must be callable, got {factory!r}")
    declared = _check_channels(name, {} if channels is None else channels)
    if name in _REGISTRY:
        raise ValueError(f"controller {name!r} is registered twice")
    _REGISTRY[name] = ControllerSpec(name, description, params_cls, factory, declared)


def unregister(name: str) -> None:
    """Remove a controller (for tests that register a temporary one)."""
    _REGISTRY.pop(name, None)


def load_plugins() -> None:
    """Import the controllers of other packages' :data:`ENTRY_POINTS` (once a process).

    Raises:
        InputError: an entry point that cannot be loaded, named with its package, and why.
    """
    global _plugins_loaded
    if _plugins_loaded:
        return
    _plugins_loaded = True  # before loading: a plugin may list the registry itself
    from importlib import metadata  # 20-40 ms: only in a process that lists the registry

    for ep in metadata.entry_points(group=ENTRY_POINTS):
        try:
            ep.load()
        except Exception as exc:  # whatever a broken plugin raises, reported as one line
            dist = getattr(ep.dist, "name", None)
            where = f" (package {dist})" if dist else ""
            why = str(exc).strip().splitlines()[0] if str(exc).strip() else ""
            raise InputError(
                f"entry point {ep.name} = {ep.value!r} of group {ENTRY_POINTS}{where}: "
                f"cannot be loaded: {type(exc).__name__}{': ' + why if why else ''}"
            ) from exc


def controllers() -> dict[str, ControllerSpec]:
    """All registered controllers by name, in registration order (plugins' after)."""
    load_plugins()
    return dict(_REGISTRY)


def get(name: str) -> ControllerSpec:
    """The controller registered as ``name``; :class:`InputError` listing valid names if none."""
    if name not in _REGISTRY:
        load_plugins()
        if name not in _REGISTRY:
            raise InputError(
                f"unknown controller {name!r}; expected one of: {', '.join(_REGISTRY)}"
            )
    return _REGISTRY[name]


def build(
    name: str, params: Sequence[Any], robots: Sequence[RobotParams], control_dt: float
) -> BatchController:
    """Build controller ``name`` for a batch (``params`` instances of its ``params_cls``)."""
    return get(name).factory(params, robots, control_dt)
