"""wmr_mj: a MuJoCo testbed for slip-compensating tracking control of a differential-drive robot.

Public API::

    import wmr_mj
    scenario = wmr_mj.load_scenario("wet_patch", overrides={"terrain.mu": 0.3})
    run = wmr_mj.simulate(scenario, controller="paper")
    runs = wmr_mj.simulate_batch([scenario, other], controller="paper")
    run.trace["x"], run.metrics["rms_position_error_m"]
    wmr_mj.write_recording("wet.rrd", [run])
    members = wmr_mj.ensemble(scenario, members=8)  # member 0 is the scenario itself
    results = wmr_mj.compare([scenario], ["paper", "uncompensated"], members=8)  # compare JSON
    family = wmr_mj.load_family("wet_circles")  # family.draw(7).scenario: draw 7
    study = wmr_mj.tune(["wet_patch"], "paper_tc", trials=64, members=8)  # .json, .best_params

The names are imported on first use (PEP 562), so ``import wmr_mj`` and the ``wmr-mj``
command start without loading numpy and MuJoCo: a Ctrl-C during start-up then meets the
command's own handler, not a traceback from inside an import.
"""

from __future__ import annotations

import importlib

from .errors import InputError, ParamError, WmrError, WmrWarning

TYPE_CHECKING = False  # typing itself is not imported before the command's signal handlers
if TYPE_CHECKING:
    from typing import Any

    from .control.registry import controllers
    from .control.registry import register as register_controller
    from .experiments.comparison import compare
    from .experiments.ensemble import ensemble
    from .experiments.family import Family, load_family
    from .experiments.tune import tune
    from .scenario import Scenario, load_scenario
    from .sim import CHANNELS, Run, simulate, simulate_batch

__version__ = "0.1.0"

_LAZY = {
    "CHANNELS": "sim",
    "Run": "sim",
    "simulate": "sim",
    "simulate_batch": "sim",
    "Scenario": "scenario",
    "load_scenario": "scenario",
    "controllers": "control.registry",
    "compare": "experiments.comparison",
    "ensemble": "experiments.ensemble",
    "Family": "experiments.family",
    "load_family": "experiments.family",
    "tune": "experiments.tune",
}
"""Public name -> the module (under this package) that defines it."""

_LAZY["register_controller"] = "control.registry"
_RENAMED = {"register_controller": "register"}
"""Public names defined under another name in their module."""


def __getattr__(name: str) -> Any:
    if name in _LAZY:
        module = importlib.import_module(f".{_LAZY[name]}", __name__)
        value = getattr(module, _RENAMED.get(name, name))
        globals()[name] = value
        return value
    from importlib.util import find_spec

    if find_spec(f"{__name__}.{name}") is not None:  # a submodule: wmr_mj.sim
        return importlib.import_module(f".{name}", __name__)
    raise AttributeError(f"module 'wmr_mj' has no attribute {name!r}")


def write_recording(path: str, runs: list[Run]) -> None:
    """Write runs to one Rerun ``.rrd`` file (see :func:`wmr_mj.viz.write_recording`)."""
    from .viz import write_recording as _write

    _write(path, runs)


__all__ = [
    "CHANNELS",
    "Family",
    "InputError",
    "ParamError",
    "Run",
    "Scenario",
    "WmrError",
    "WmrWarning",
    "compare",
    "controllers",
    "ensemble",
    "load_family",
    "load_scenario",
    "register_controller",
    "simulate",
    "simulate_batch",
    "tune",
    "write_recording",
]
