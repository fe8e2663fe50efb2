"""Named controllers: each registers a parameter dataclass and a batched factory.

A scenario's ``[controller.NAME]`` table is turned into ``NAME``'s parameter dataclass (unknown
keys are errors), and the factory builds one controller for a batch from one parameter object
and one nominal robot per member and the control period. Several names may share a factory
(the paper's four do); its parameter objects may then be of each name's class. This module
imports none of the controllers: the built-in ones register themselves from
:mod:`wmr_mj.control`, others through :func:`wmr_mj.register_controller`.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass, is_dataclass
from typing import Any

from ..errors import InputError
from ..types import BatchController, RobotParams

Factory = Callable[[Sequence[Any], Sequence[RobotParams], float], BatchController]
"""``factory(params, robots, control_dt)``: one parameter object and nominal robot a member."""


@dataclass(frozen=True)
class ControllerSpec:
    """A registered controller.

    Attributes:
        name: the name used in scenarios and on the command line.
        description: one line for ``wmr-mj list``.
        params_cls: frozen dataclass of its parameters, a default for every field.
        factory: ``factory(params, robots, control_dt) -> BatchController``.
    """

    name: str
    description: str
    params_cls: type
    factory: Factory

    @property
    def tunable(self) -> dict[str, str]:
        """The parameters ``wmr-mj tune`` searches by default: name -> SPEC.

        Declared as a ``TUNABLE`` class attribute of :attr:`params_cls` (SPECs as in
        :mod:`wmr_mj.experiments.space`); empty when it declares none.
        """
        return dict(getattr(self.params_cls, "TUNABLE", None) or {})


_REGISTRY: dict[str, ControllerSpec] = {}


def register(name: str, description: str, params_cls: type, factory: Factory) -> None:
    """Add a controller to the registry.

    Args:
        name: unique name (scenarios' ``controller.kind``, ``--controller``).
        description: one line for ``wmr-mj list``.
        params_cls: a dataclass whose fields all have defaults (the ``[controller.NAME]``
            table).
        factory: builds the batched controller, see :data:`Factory`. A factory registered
            under several names (the same object) gets the members of all of them that
            share a batch of :func:`wmr_mj.simulate_batch`, each with its own parameter
            class; :class:`~wmr_mj.sim.closed_loop.ClosedLoop` builds one a run of
            neighbouring members of one factory.

    Raises:
        TypeError: an argument of the wrong type.
        ValueError: the name is taken.
    """
    if not isinstance(name, str) or not name:
        raise TypeError(f"register_controller: name must be a non-empty str, got {name!r}")
    if not isinstance(description, str):
        raise TypeError(f"register_controller: description must be a str, got {description!r}")
    if not (isinstance(params_cls, type) and is_dataclass(params_cls)):
        raise TypeError(f"register_controller: params_cls must be a dataclass, got {params_cls!r}")
    if not callable(factory):
        raise TypeError(f"register_controller: factory must be callable, got {factory!r}")
    if name in _REGISTRY:
        raise ValueError(f"controller {name!r} is registered twice")
    _REGISTRY[name] = ControllerSpec(name, description, params_cls, factory)


def unregister(name: str) -> None:
    """Remove a controller (for tests that register a temporary one)."""
    _REGISTRY.pop(name, None)


def controllers() -> dict[str, ControllerSpec]:
    """All registered controllers by name, in registration order."""
    return dict(_REGISTRY)


def get(name: str) -> ControllerSpec:
    """The controller registered as ``name``; :class:`InputError` listing valid names if none."""
    if name not in _REGISTRY:
        raise InputError(f"unknown controller {name!r}; expected one of: {', '.join(_REGISTRY)}")
    return _REGISTRY[name]


def build(
    name: str, params: Sequence[Any], robots: Sequence[RobotParams], control_dt: float
) -> BatchController:
    """Build controller ``name`` for a batch (``params`` instances of its ``params_cls``)."""
    return get(name).factory(params, robots, control_dt)
