"""Robust tuning: the objective statistics against hand-worked values, tuning on a family."""

from __future__ import annotations

import math

import pytest

from wmr_mj.errors import InputError
from wmr_mj.experiments.study import check_stat, summarize
from wmr_mj.experiments.tune import tune


def _members(values, diverged=()):
    return [{"rms_position_error_m": v, "diverged": i in diverged} for i, v in enumerate(values)]


VALUES = [0.4, 0.1, 1.0, 0.2, 0.3]  # sorted worst first: 1.0, 0.4, 0.3, 0.2, 0.1


@pytest.mark.parametrize(
    ("stat", "expected"),
    [
        ("mean", 0.4),  # 2.0 / 5
        ("max", 1.0),
        ("cvar:0.2", 1.0),  # the worst 1 of 5
        ("cvar:0.4", 0.7),  # (1.0 + 0.4) / 2
        ("cvar:0.5", (1.0 + 0.4 + 0.3) / 3),  # ceil(2.5) = 3 of 5
        ("cvar:1", 0.4),  # all of them: the mean
        ("cvar:0.01", 1.0),  # at least one value
    ],
)
def test_statistics_against_hand_worked_values(stat, expected):
    value, bad = summarize(_members(VALUES), "rms_position_error_m", stat)
    assert value == pytest.approx(expected, rel=1e-12)
    assert bad == 0


def test_a_diverged_member_is_counted_infeasible_and_a_missing_value_left_out():
    members = _members([*VALUES, None], diverged={1})
    value, bad = summarize(members, "rms_position_error_m", "cvar:0.4")
    assert bad == 2  # member 1 diverged, member 5 has no value
    assert value == pytest.approx(0.7)
    assert math.isnan(summarize(_members([None]), "rms_position_error_m", "max")[0])


@pytest.mark.parametrize("stat", ["median", "cvar", "cvar:0", "cvar:1.5", "cvar:x", "max:1"])
def test_bad_statistics_are_refused_naming_the_flag(stat):
    with pytest.raises(InputError, match="--objective-stat"):
        check_stat(stat)


def test_tuning_on_a_family_with_cvar(tmp_path):
    """Trial 0 is the loaded parameters (objective 1.0); the study says its statistic."""
    short = {"duration": 0.6, "eval_window": [0.0, 0.6]}
    result = tune(
        [],
        "kanayama_pi",
        families=["wet_eights"],
        space=["controller.kanayama_pi.kx=0.5:3"],
        trials=3,
        members=3,
        generation=3,
        objective_stat="cvar:0.5",
        overrides=short,
        judge_members=2,
    )
    data = result.json
    assert data["families"] == ["wet_eights"] and data["scenarios"] == []
    assert data["objective_stat"] == "cvar:0.5"
    assert data["trials"][0]["objective"] == pytest.approx(1.0)
    assert set(data["held_out"]) == {"wet_eights"}
    judged = data["held_out"]["wet_eights"]["default"]["members"]
    assert len(judged) == 2
