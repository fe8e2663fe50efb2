"""Scenario families: distributions, draws by index, refusals, bundled families, runs."""

from __future__ import annotations

import json
import math
import subprocess
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import wmr_mj
from wmr_mj.errors import InputError
from wmr_mj.experiments.comparison import member_metrics, run_ensembles
from wmr_mj.experiments.distributions import parse
from wmr_mj.experiments.family import ATTEMPTS, load_family
from wmr_mj.experiments.family_files import bundled_names
from wmr_mj.experiments.training import TUNING_OFFSET, tuning_set


def _family(tmp_path: Path, body: str, name: str = "fam") -> Path:
    path = tmp_path / f"{name}.toml"
    path.write_text(f'name = "{name}"\nbase = "dry_circle"\n{body}', encoding="utf-8")
    return path


# ------------------------------------------------------------------------- distributions


def test_int_draws_both_ends_and_nothing_else():
    d = parse({"int": [2, 4]}, "k")
    rng = np.random.default_rng(0)
    values = {d.draw(rng) for _ in range(200)}
    assert values == {2, 3, 4}


def test_log_uniform_is_uniform_in_the_log():
    d = parse({"log_uniform": [0.01, 1.0]}, "k")
    rng = np.random.default_rng(1)
    logs = np.log10([d.draw(rng) for _ in range(4000)])
    # log10 uniform on [-2, 0]: mean -1, a quarter of the draws below -1.5
    assert abs(logs.mean() + 1) < 0.03
    assert abs(np.mean(logs < -1.5) - 0.25) < 0.03


def test_every_key_takes_one_call_a_constant_too():
    """Fixing one key to a constant leaves the other keys' draws as they were."""
    a, c = parse({"uniform": [0, 1]}, "a"), parse({"uniform": [0, 1]}, "c")
    varied, fixed = [a, parse({"choice": [1, 2]}, "b"), c], [a, parse(0.5, "b"), c]
    rng = np.random.default_rng(7)
    one = [d.draw(rng) for d in varied]
    rng = np.random.default_rng(7)
    two = [d.draw(rng) for d in fixed]
    assert one[0] == two[0] and one[2] == two[2] and two[1] == 0.5


@pytest.mark.parametrize(
    ("spec", "words"),
    [
        ({"uniform": [1.0]}, "[LO, HI]"),
        ({"uniform": [2.0, 1.0]}, "LO < HI"),
        ({"log_uniform": [0.0, 1.0]}, "0 < LO"),
        ({"int": [1.5, 3]}, "integers"),
        ({"choice": []}, "non-empty"),
        ({"uniform": [0, 1], "int": [0, 1]}, "one distribution"),
    ],
)
def test_bad_distributions_name_the_key(spec, words):
    with pytest.raises(InputError, match=r"f\.toml: vary\.k") as err:
        parse(spec, "f.toml: vary.k")
    assert words in str(err.value)


# ----------------------------------------------------------------------------- draws


def test_draw_k_depends_on_the_seed_and_k_only(tmp_path):
    path = _family(tmp_path, '[vary]\n"terrain.mu" = { uniform = [0.3, 0.9] }\n')
    a = load_family(path).draws(6)[4]
    b = load_family(path).draw(4)
    assert a.values == b.values and a.scenario == b.scenario
    other = _family(tmp_path, 'seed = 3\n[vary]\n"terrain.mu" = { uniform = [0.3, 0.9] }\n', "o")
    assert load_family(other).draw(4).values != b.values


def test_a_draw_is_an_ensemble_member_of_itself(tmp_path):
    """Draw K carries the base's perturbations: member K of the drawn scenario."""
    path = _family(tmp_path, '[vary]\n"reference.v" = { uniform = [0.8, 1.2] }\n')
    d = load_family(path).draw(3)
    assert d.scenario.member == 3
    nominal = wmr_mj.load_scenario("dry_circle", {**d.values, "name": "fam"})
    assert d.scenario.initial != nominal.initial  # the ensemble moved the start
    assert d.scenario.reference == nominal.reference


@settings(max_examples=25, deadline=None)
@given(k=st.integers(0, 10**6))
def test_drawn_values_lie_inside_their_ranges(k):
    family = load_family("wet_circles")
    d = family.draw(k)
    for key, dist in family.vary:
        assert dist.contains(d.values[key]), (key, d.values[key])
    p = family.patches
    assert p is not None
    assert p.count.contains(d.values["patches.count"])
    assert len(d.scenario.terrain.patches) == d.values["patches.count"]
    if d.values["patches.count"]:
        assert p.mu.contains(d.values["patches.mu_min"])
        assert p.radius.contains(d.values["patches.radius_max"])


def test_patches_are_placed_on_the_path(tmp_path):
    """With no offset, every patch's centre lies on the reference circle."""
    body = "[patches]\ncount = 3\noffset = 0.0\nradius = 0.3\nmu = 0.1\n"
    d = load_family(_family(tmp_path, body)).draw(0)
    ref = d.scenario.reference
    radius = ref.v / ref.omega
    for patch in d.scenario.terrain.patches:
        cx, cy = patch.center
        assert math.hypot(cx, cy - radius) == pytest.approx(radius, abs=1e-9)


def test_a_refused_draw_is_drawn_again_deterministically(tmp_path):
    # terrain.mu below 0 is refused: about half the first attempts fail
    path = _family(tmp_path, '[vary]\n"terrain.mu" = { uniform = [-0.5, 0.5] }\n')
    family = load_family(path)
    draws = family.draws(12)
    assert any(d.attempt > 0 for d in draws)
    assert all(0 <= d.values["terrain.mu"] <= 0.5 for d in draws)
    assert [d.values for d in draws] == [d.values for d in load_family(path).draws(12)]


def test_a_family_whose_draws_keep_failing_is_bad_input_naming_the_key(tmp_path):
    path = _family(tmp_path, '[vary]\n"terrain.mu" = { uniform = [-2.0, -1.0] }\n')
    with pytest.raises(InputError, match=rf"draw 0: all {ATTEMPTS} attempts") as err:
        load_family(path)
    assert "terrain.mu" in str(err.value)


def test_an_unknown_key_is_refused_at_once(tmp_path):
    path = _family(tmp_path, '[vary]\n"terrain.muu" = { uniform = [0.2, 0.4] }\n')
    with pytest.raises(InputError, match=r"draw 0: .*terrain\.muu") as err:
        load_family(path)
    assert "attempts" not in str(err.value)


@pytest.mark.parametrize(
    ("body", "words"),
    [
        ("colour = 1\n", "unknown key 'colour'"),
        ("seed = -1\n", "seed: expected an integer >= 0"),
        ("members = 0\n", "members: expected an integer >= 1"),
        ("[patches]\ncount = 1.5\n", "patches.count"),
        ("[patches]\nshape = 'rect'\n", "patches: unknown key 'shape'"),
    ],
)
def test_bad_family_files_name_the_key(tmp_path, body, words):
    with pytest.raises(InputError, match=r"fam\.toml") as err:
        load_family(_family(tmp_path, body))
    assert words in str(err.value)


def test_a_fixed_value_of_a_varied_key_is_refused(tmp_path):
    path = _family(tmp_path, '[vary]\n"terrain.mu" = { uniform = [0.3, 0.9] }\n')
    with pytest.raises(InputError, match=r"terrain\.mu: the family varies it"):
        load_family(path, {"terrain.mu": 0.5})


def test_tuning_draws_never_meet_judging_draws():
    family = load_family("wet_eights")
    tuning = tuning_set(family, 4)
    assert [s.member for s in tuning] == [TUNING_OFFSET + j for j in range(4)]
    assert tuning[1] == family.draw(TUNING_OFFSET + 1).scenario
    judged = {json.dumps(d.values) for d in family.draws(64)}
    assert not judged & {json.dumps(family.draw(s.member).values) for s in tuning}


# ----------------------------------------------------------------------- bundled families


def test_bundled_families_load_and_their_shifted_siblings_lie_outside():
    names = bundled_names()
    assert len(names) >= 10
    for name in names:
        family = load_family(name)
        if family.shifted is None:
            continue
        shifted = dict(load_family(family.shifted).vary)
        disjoint = 0
        for key, dist in family.vary:
            other = shifted[key]
            if other == dist or dist.kind == "choice":
                continue
            lo, hi = dist.args
            olo, ohi = other.args
            assert ohi <= lo or olo >= hi, (name, key, dist, other)
            disjoint += 1
        assert disjoint, name


# ------------------------------------------------------------------------------ running


def test_draw_k_alone_equals_draw_k_in_a_family_run(tmp_path):
    body = 'members = 3\n[vary]\n"terrain.mu" = { uniform = [0.3, 0.9] }\n'
    path = _family(tmp_path, body + "")
    family = load_family(path, {"duration": 0.4, "eval_window": [0.0, 0.4]})
    runs = run_ensembles([family], ["uncompensated"], engine=None)
    members = member_metrics(runs)["fam"]["uncompensated"]
    alone = wmr_mj.simulate(family.draw(2).scenario, controller="uncompensated")
    ours = {k: v for k, v in members[2].items() if k not in ("wall_time_s", "draw")}
    assert ours == {k: v for k, v in alone.metrics.items() if k != "wall_time_s"}
    assert members[2]["draw"] == family.draw(2).values


@pytest.mark.slow
def test_compare_family_one_answer_on_one_and_two_workers(tmp_path, wmr_mj_exe):
    out = {}
    for workers in (1, 2):
        path = tmp_path / f"w{workers}.json"
        subprocess.run(
            [wmr_mj_exe, "compare", "--family", "wet_circles", "--members", "4",
             "--controllers", "paper_tc,uncompensated", "--set", "duration=3",
             "--set", "eval_window=[0,3]", "--workers", str(workers), "--chunk", "3",
             "--json", str(path)],
            check=True, capture_output=True,
        )  # fmt: skip
        text = path.read_text()
        data = json.loads(text)
        for entry in data["wet_circles"].values():
            entry.pop("wall_time_s")
            for m in entry["members"]:
                m.pop("wall_time_s")
        out[workers] = data
    assert out[1] == out[2]
    drawn = load_family("wet_circles", {"duration": 3.0, "eval_window": [0.0, 3.0]}).draws(4)
    members = out[1]["wet_circles"]["paper_tc"]["members"]
    assert [m["draw"] for m in members] == [json.loads(json.dumps(d.values)) for d in drawn]


def test_run_family_member_is_exactly_that_draw(tmp_path, wmr_mj_exe):
    metrics = tmp_path / "m.json"
    proc = subprocess.run(
        [wmr_mj_exe, "run", "--family", "wet_eights", "--member", "2", "--no-rrd",
         "--set", "duration=0.3", "--set", "eval_window=[0,0.3]", "--metrics", str(metrics)],
        capture_output=True, text=True,
    )  # fmt: skip
    assert proc.returncode == 0, proc.stderr
    got = json.loads(metrics.read_text())
    family = load_family("wet_eights", {"duration": 0.3, "eval_window": [0.0, 0.3]})
    alone = wmr_mj.simulate(family.draw(2).scenario)
    assert got["scenario"] == "wet_eights" and got["member"] == 2
    assert got["metrics"]["rms_position_error_m"] == alone.metrics["rms_position_error_m"]


@pytest.mark.parametrize(
    ("argv", "words"),
    [
        (["run", "--family", "nope"], "unknown family 'nope'"),
        (["run", "dry_circle", "--family", "wet_eights"], "a SCENARIO or --family"),
        (["compare", "--family", "wet_eights", "--set", "terrain.mu=0.5"], "varies it"),
    ],
)
def test_bad_family_arguments_are_one_line_exit_2(tmp_path, wmr_mj_exe, argv, words):
    proc = subprocess.run([wmr_mj_exe, *argv], capture_output=True, text=True, cwd=tmp_path)
    assert proc.returncode == 2
    assert words in proc.stderr and len(proc.stderr.strip().splitlines()) == 1
    assert not (tmp_path / "out").exists()


@pytest.mark.parametrize(
    ("extra", "words"),
    [
        (["--plots", "p"], "--plots: draws a family's effects; add --family FILE"),
        (["--family", "wet_eights", "--map", "a,b"], "--map: goes with --plots DIR"),
        (
            ["--family", "wet_eights", "--plots", "p", "--map", "terrain.mu,reference.v"],
            "--map reference.v: not a key family wet_eights draws",
        ),
        (
            ["--family", "wet_eights", "--plots", "p", "--baseline", "no_dob"],
            "--baseline 'no_dob': expected one of the compared controllers",
        ),
    ],
)
def test_bad_plot_requests_are_refused_before_anything_runs(tmp_path, wmr_mj_exe, extra, words):
    argv = [wmr_mj_exe, "compare", "dry_circle", "--controllers", "paper,uncompensated", *extra]
    if "--family" in extra:
        argv.remove("dry_circle")
    proc = subprocess.run(argv, capture_output=True, text=True, cwd=tmp_path)
    assert proc.returncode == 2, proc.stderr
    assert words in proc.stderr and len(proc.stderr.strip().splitlines()) == 1
    assert not (tmp_path / "p").exists()


@pytest.mark.slow
def test_compare_family_plots_and_map_and_a_suite_of_a_family(tmp_path, wmr_mj_exe):
    suites = tmp_path / "suites.toml"
    suites.write_text(
        '[fam]\nfamilies = ["wet_eights"]\ncontrollers = ["paper", "uncompensated"]\n'
        "members = 4\n[[fam.expect]]\n"
        'scenario = "wet_eights"\ncontroller = "paper"\nmetric = "diverged"\nrate_max = 0.0\n'
        'why = "a short run on wet ground"\n',
        encoding="utf-8",
    )
    proc = subprocess.run(
        [wmr_mj_exe, "compare", "--suite", "fam", "--suites-file", str(suites),
         "--set", "duration=1", "--set", "eval_window=[0,1]", "--json", "s.json",
         "--plots", "p", "--map", "terrain.mu,reference.eight_period"],
        capture_output=True, text=True, cwd=tmp_path,
    )  # fmt: skip
    assert proc.returncode == 0, proc.stderr
    assert "suite fam: 1 of 1 expectations met" in proc.stderr
    data = json.loads((tmp_path / "s.json").read_text())
    assert len(data["wet_eights"]["paper"]["members"]) == 4
    pays = json.loads((tmp_path / "p" / "wet_eights_pays.json").read_text())
    assert pays["baseline"] == "uncompensated"
    assert set(pays["along"]["paper"]) == {"terrain.mu", "reference.eight_period"}
    assert sum(c["n"] for row in pays["map"]["paper"]["cells"] for c in row) == 4
    for name in ("wet_eights_along.png", "wet_eights_map_paper.png"):
        assert (tmp_path / "p" / name).read_bytes()[:4] == b"\x89PNG"


def test_plots_without_a_map_draw_the_bins_alone(tmp_path, wmr_mj_exe):
    proc = subprocess.run(
        [wmr_mj_exe, "compare", "--family", "wet_eights", "--members", "2",
         "--controllers", "paper,uncompensated", "--set", "duration=0.3",
         "--set", "eval_window=[0,0.3]", "--plots", "p"],
        capture_output=True, text=True, cwd=tmp_path,
    )  # fmt: skip
    assert proc.returncode == 0, proc.stderr
    assert sorted(p.name for p in (tmp_path / "p").iterdir()) == [
        "wet_eights_along.png",
        "wet_eights_pays.json",
    ]
    assert "map" not in json.loads((tmp_path / "p" / "wet_eights_pays.json").read_text())
