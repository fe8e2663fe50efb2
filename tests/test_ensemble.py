"""Ensembles: member 0 is the scenario, member k depends on (seed, k) alone, draws as stated."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

import wmr_mj
from wmr_mj.errors import InputError
from wmr_mj.experiments.ensemble import member


def test_member_zero_is_the_scenario():
    s = wmr_mj.load_scenario("wet_patch")
    assert wmr_mj.ensemble(s, 3)[0] is s
    assert len(wmr_mj.ensemble(s)) == s.ensemble.members == 1


def test_member_k_depends_on_seed_and_k_only():
    s = wmr_mj.load_scenario("wet_patch")
    assert wmr_mj.ensemble(s, 6)[4] == member(s, 4) == wmr_mj.ensemble(s, 9)[4]
    assert member(s, 4) != member(s, 5)
    other = dataclasses.replace(s, seed=1)
    assert member(other, 4).initial != member(s, 4).initial
    # Other keys of the scenario do not move the draws: same start offset on other ground.
    wet = wmr_mj.load_scenario("wet_patch", {"terrain.mu": 0.5})
    d = member(wet, 4).initial.x - wet.initial.x
    assert d == pytest.approx(member(s, 4).initial.x - s.initial.x, abs=1e-15)


def test_switching_one_perturbation_off_keeps_the_others_draws():
    s = wmr_mj.load_scenario("wet_patch")
    still = wmr_mj.load_scenario("wet_patch", {"ensemble.mass_sd": 0.0, "ensemble.mu_sd": 0.0})
    a, b = member(s, 7), member(still, 7)
    assert a.initial == b.initial and a.terrain.patches == b.terrain.patches
    assert b.terrain.mu == s.terrain.mu and b.true_robot.m == s.robot.m
    assert b.true_robot.I == a.true_robot.I != s.robot.I


def test_no_perturbation_gives_copies_but_own_noise_seeds():
    zero = {
        f"ensemble.{k}": 0.0
        for k in (
            "initial_x_sd", "initial_y_sd", "initial_theta_sd", "mu_sd", "patch_mu_sd",
            "patch_shift_sd", "mass_sd", "inertia_sd",
        )
    }  # fmt: skip
    s = wmr_mj.load_scenario("noisy_circle", zero)
    m = member(s, 2)
    assert dataclasses.replace(m, seed=s.seed, member=0) == s
    assert m.seed != s.seed
    same = wmr_mj.load_scenario("noisy_circle", {**zero, "ensemble.sensor_seed": False})
    assert member(same, 2).seed == same.seed


@pytest.mark.slow  # 400 members, each through the load checks (a MuJoCo compile, ~6 ms)
def test_draws_have_the_stated_spread():
    s = wmr_mj.load_scenario("wet_patch", {"ensemble.initial_x_sd": 0.01})
    ms = wmr_mj.ensemble(s, 401)[1:]
    dx = np.array([m.initial.x - s.initial.x for m in ms])
    log_mu = np.log([m.terrain.patches[0].mu / s.terrain.patches[0].mu for m in ms])
    log_m = np.log([m.true_robot.m / s.robot.m for m in ms])
    shift = np.array([m.terrain.patches[0].x[0] - s.terrain.patches[0].x[0] for m in ms])
    # Sample sd of 400 normal draws: within 10 % of the true one (4 standard errors).
    assert dx.std() == pytest.approx(0.01, rel=0.1)
    assert log_mu.std() == pytest.approx(s.ensemble.patch_mu_sd, rel=0.1)
    assert log_m.std() == pytest.approx(s.ensemble.mass_sd, rel=0.1)
    assert shift.std() == pytest.approx(s.ensemble.patch_shift_sd, rel=0.1)
    # The patch moves rigidly: its width is kept.
    widths = [m.terrain.patches[0].x[1] - m.terrain.patches[0].x[0] for m in ms]
    assert np.allclose(widths, 2.5)


def test_a_strip_moves_across_its_band_only():
    s = wmr_mj.load_scenario("split_mu")
    p0 = s.terrain.patches[0]
    p = member(s, 3).terrain.patches[0]
    assert (
        p.shape == "strip" and (p.x is None) == (p0.x is None) and (p.y is None) == (p0.y is None)
    )


def test_the_controllers_keep_the_nominal_robot():
    s = wmr_mj.load_scenario("wet_patch")
    m = member(s, 1)
    assert m.robot == s.robot and m.plant_robot != s.robot


def test_bad_ensemble_input_names_the_key(tmp_path):
    with pytest.raises(InputError, match=r"ensemble\.members: expected an integer in 1\.\."):
        wmr_mj.load_scenario("dry_circle", {"ensemble.members": 0})
    with pytest.raises(InputError, match=r"ensemble\.spread: unknown key"):
        wmr_mj.load_scenario("dry_circle", {"ensemble.spread": 1.0})
    with pytest.raises(InputError, match=r"ensemble\.mu_sd: expected a number >= 0"):
        wmr_mj.load_scenario("dry_circle", {"ensemble.mu_sd": -0.1})
    with pytest.raises(InputError, match="member: expected an integer >= 0"):
        member(wmr_mj.load_scenario("dry_circle"), -1)
    with pytest.raises(InputError, match="expected the nominal scenario"):
        member(member(wmr_mj.load_scenario("dry_circle"), 1), 2)


def test_an_ensemble_table_in_a_scenario_file(tmp_path):
    f = tmp_path / "e.toml"
    f.write_text('name = "e"\n[ensemble]\nmembers = 5\ninitial_x_sd = 0.0\n')
    s = wmr_mj.load_scenario(f)
    assert len(wmr_mj.ensemble(s)) == 5
    assert all(m.initial.x == 0.0 for m in wmr_mj.ensemble(s))


# ---------------------------------------------------------------- members pass the load checks

LIGHT = {"robot.I": 1.2, "ensemble.inertia_sd": 1.5}
"""The issue's example: a light robot whose inertia draws can fall below the wheels' share."""


def test_a_member_that_fails_a_load_check_names_scenario_member_and_key():
    s = wmr_mj.load_scenario("dry_circle", LIGHT)
    with pytest.raises(InputError) as info:
        wmr_mj.ensemble(s, 32)
    message = str(info.value)
    assert message.startswith("bundled:dry_circle: member 7: robot.I: expected a yaw inertia > ")
    assert "(the true robot of the member, drawn with ensemble.mass_sd = 0.03 and " in message
    assert "ensemble.inertia_sd = 1.5)" in message
    assert len(message.splitlines()) == 1
    # The same member alone, and the members before it pass.
    with pytest.raises(InputError, match=r"^bundled:dry_circle: member 7: robot\.I: "):
        member(s, 7)
    assert [m.member for m in wmr_mj.ensemble(s, 7)] == list(range(7))


def test_members_get_every_load_check_not_only_the_inertia():
    # A mass drawn beyond the scale guard: the member's true robot, under its scenario key.
    s = wmr_mj.load_scenario("dry_circle", {"ensemble.mass_sd": 40.0, "ensemble.inertia_sd": 0})
    with pytest.raises(InputError, match=r"^bundled:dry_circle: member 1: robot\.m: expected a"):
        wmr_mj.ensemble(s, 32)


@pytest.mark.parametrize("command", ["compare", "sweep"])
def test_compare_and_sweep_check_every_member_before_running_anything(command, tmp_path, capsys):
    from wmr_mj.cli import main

    out = tmp_path / "out.json"
    argv = [command, "dry_circle", "--members", "32", "--json", str(out)]
    argv += ["--set", "robot.I=1.2", "--set", "ensemble.inertia_sd=1.5"]
    if command == "sweep":
        argv += ["--grid", "terrain.mu=0.5,0.9", "--controllers", "paper"]
    assert main(argv) == 2
    err = capsys.readouterr().err
    assert "bundled:dry_circle: member 7: robot.I: expected a yaw inertia > " in err, err
    assert len(err.strip().splitlines()) == 1 and "Traceback" not in err
    assert not out.exists() and list(tmp_path.iterdir()) == []


def test_run_member_k_is_checked(tmp_path, capsys):
    from wmr_mj.cli import main

    argv = ["run", "dry_circle", "--member", "7", "--set", "robot.I=1.2"]
    argv += ["--set", "ensemble.inertia_sd=1.5", "--out", str(tmp_path)]
    assert main(argv) == 2
    assert "bundled:dry_circle: member 7: robot.I: " in capsys.readouterr().err
