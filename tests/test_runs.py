"""Every bundled scenario with every controller; determinism; divergence caught and kept."""

from __future__ import annotations

import json

import numpy as np
import pytest

import wmr_mj
from wmr_mj.cli import main
from wmr_mj.scenario import bundled_names
from wmr_mj.sim import CHANNELS

CONTROLLERS = list(wmr_mj.controllers())
TRUTH_AND_COMMANDS = [c for c in CHANNELS if c not in wmr_mj.sim.INTERNAL_CHANNELS]


def test_bundled_scenarios_exist():
    names = set(bundled_names())
    expected = {
        "paper_ideal",
        "dry_circle",
        "wet_patch",
        "icy_patch",
        "split_mu",
        "figure_eight_wet",
        "noisy_circle",
        "wet_start",
    }
    assert expected <= names, expected - names


# Every scenario with every controller: tests/test_batch.py (alone and in one batch).


@pytest.mark.parametrize("scenario", ["noisy_circle", "wet_patch"])
def test_same_scenario_and_seed_give_identical_traces(scenario):
    s = wmr_mj.load_scenario(scenario, {"duration": 1.0, "eval_window": [0.0, 1.0]})
    a = wmr_mj.simulate(s)
    b = wmr_mj.simulate(s)
    for c in CHANNELS:
        np.testing.assert_array_equal(a.trace[c], b.trace[c], err_msg=c)


def test_noise_seed_changes_noisy_trace():
    a = wmr_mj.simulate(
        wmr_mj.load_scenario(
            "noisy_circle", {"duration": 1.0, "seed": 1, "eval_window": [0.0, 1.0]}
        )
    )
    b = wmr_mj.simulate(
        wmr_mj.load_scenario(
            "noisy_circle", {"duration": 1.0, "seed": 2, "eval_window": [0.0, 1.0]}
        )
    )
    assert not np.array_equal(a.trace["tau_L"], b.trace["tau_L"])


def test_forced_divergence_is_caught_and_saved(tmp_path, capsys):
    # A 1 cm divergence bound with a 0.22 m initial offset trips at the first sample.
    rrd, metrics = tmp_path / "d.rrd", tmp_path / "d.json"
    code = main(
        [
            "run",
            "dry_circle",
            "--set",
            "divergence_error=0.01",
            "--set",
            "duration=1.0",
            "--set",
            "eval_window=[0.0, 1.0]",
            "--rrd",
            str(rrd),
            "--metrics",
            str(metrics),
        ]
    )
    assert code == 1
    data = json.loads(metrics.read_text())
    assert data["metrics"]["diverged"] is True
    assert "position error" in data["diverged_reason"]
    assert rrd.stat().st_size > 0
    assert "diverged" in capsys.readouterr().out


def test_unstable_physics_is_caught():
    # A wheel torque far beyond the robot's design on a tiny time step is fine; what must be
    # caught is a non-finite state: the ideal plant with an absurd gain blows up numerically.
    s = wmr_mj.load_scenario(
        "paper_ideal",
        {
            "duration": 2.0,
            "eval_window": [0.0, 2.0],
            "controller.paper.k1": 1e9,
            "robot.torque_limit": 1e12,
        },
    )
    run = wmr_mj.simulate(s)
    assert run.metrics["diverged"] is True
    assert run.diverged_reason
    assert len(run.trace["t"]) < round(2.0 / s.plant.control_dt)
