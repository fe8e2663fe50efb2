"""A controller written as docs/controllers.md's "Adding a controller" says runs alone."""

from __future__ import annotations

import re
from pathlib import Path

import numpy as np
import pytest

import wmr_mj
from wmr_mj.control import registry


def test_readme_controller_runs_alone_and_batched(my_pd) -> None:
    assert "pd" in wmr_mj.controllers()
    s = wmr_mj.load_scenario(
        "dry_circle", {"duration": 2.0, "eval_window": [1.0, 2.0], "controller.pd.k_forward": 25.0}
    )
    assert s.controller.params["pd"].k_forward == 25.0
    alone = wmr_mj.simulate(s, "pd")
    assert not alone.metrics["diverged"], alone.diverged_reason
    assert alone.metrics["rms_position_error_m"] < 0.5  # it steers toward the path
    runs = wmr_mj.simulate_batch([s, s], "pd")
    for run in runs:
        np.testing.assert_array_equal(run.trace["tau_L"], alone.trace["tau_L"])
    bad = wmr_mj.load_scenario
    with pytest.raises(wmr_mj.InputError, match="k_forward"):
        bad("dry_circle", {"controller.pd.k_forward": -1.0})


def test_registry_imports_no_controller_module() -> None:
    source = Path(registry.__file__).read_text(encoding="utf-8")
    imports = re.findall(r"^\s*(?:from|import) (\S+)", source, flags=re.M)
    assert all(
        not m.startswith((".paper", ".baselines", ".open_loop", ".traction")) for m in imports
    )
    assert all(
        m
        in (
            "__future__",
            "collections.abc",
            "dataclasses",
            "importlib",
            "typing",
            "..errors",
            "..types",
        )
        for m in imports
    ), imports


def test_register_rejects_wrong_types_and_duplicates() -> None:
    spec = registry.get("paper")
    with pytest.raises(TypeError, match="name"):
        wmr_mj.register_controller(3, "x", spec.params_cls, spec.factory)  # type: ignore[arg-type]
    with pytest.raises(TypeError, match="params_cls"):
        wmr_mj.register_controller("x", "x", int, spec.factory)
    with pytest.raises(ValueError, match="twice"):
        wmr_mj.register_controller("paper", "x", spec.params_cls, spec.factory)


def test_names_sharing_a_factory_batch_whatever_the_factory_is(my_pd) -> None:
    # Two names with equal but distinct bound methods, two with one unhashable callable:
    # simulate_batch groups factories by identity, so each runs, its members as alone.
    class Maker:
        __hash__ = None  # type: ignore[assignment]

        def __eq__(self, other: object) -> bool:
            return isinstance(other, Maker)

        def __call__(self, params, robots, control_dt):
            return my_pd.PD(params, robots, control_dt)

        def make(self, params, robots, control_dt):
            return my_pd.PD(params, robots, control_dt)

    maker = Maker()
    names = ["pd_a", "pd_b", "pd_c", "pd_d"]
    factories = [maker.make, maker.make, maker, maker]
    assert factories[0] == factories[1] and factories[0] is not factories[1]
    try:
        for name, factory in zip(names, factories, strict=True):
            channels = registry.get("pd").channels
            wmr_mj.register_controller(name, "PD", my_pd.PDParams, factory, channels=channels)
        s = wmr_mj.load_scenario("dry_circle", {"duration": 0.2, "eval_window": [0.0, 0.2]})
        order = ["pd_c", "pd_a", "pd_d", "pd_b"]
        runs = wmr_mj.simulate_batch([s] * len(order), order)
        assert [r.controller for r in runs] == order
        alone = wmr_mj.simulate(s, "pd")
        for run in runs:
            np.testing.assert_array_equal(run.trace["tau_L"], alone.trace["tau_L"])
    finally:
        for name in names:
            registry.unregister(name)
