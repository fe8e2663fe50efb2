"""The comparison: ensembles, JSON contract, engines that agree, and gates on statistics."""

from __future__ import annotations

import json
import math

import pytest
from rerun.chunk import RrdReader

import wmr_mj
from wmr_mj.cli import main
from wmr_mj.errors import InputError
from wmr_mj.experiments.comparison import member_metrics, run_ensembles
from wmr_mj.experiments.engine import LocalEngine, chunks
from wmr_mj.experiments.results import compare_results
from wmr_mj.experiments.suites import Expectation, load_suite

SHORT = ["--set", "duration=1.0", "--set", "eval_window=[0.0, 1.0]"]
SHORT_OVERRIDES = {"duration": 1.0, "eval_window": [0.0, 1.0]}


def _entity_paths(path):
    reader = RrdReader(str(path))
    return {str(chunk.entity_path) for chunk in reader.stream()}


@pytest.mark.slow
def test_compare_two_scenarios_two_controllers(tmp_path, capsys):
    report, js, rrd = tmp_path / "r.md", tmp_path / "r.json", tmp_path / "c.rrd"
    args = ["compare", "dry_circle", "split_mu", "--controllers", "paper,uncompensated"]
    out_args = ["--report", str(report), "--json", str(js), "--rrd", str(rrd)]
    assert main([*args, "--members", "3", *SHORT, *out_args]) == 0
    out = capsys.readouterr().out
    rows = [line for line in out.splitlines() if line.startswith("| ") and "---" not in line]
    assert len(rows) == 1 + 4  # header and 2 x 2 ensembles
    assert "| dry_circle | paper | 3 |" in out and "| split_mu | uncompensated | 3 |" in out
    text = report.read_text()
    assert text.startswith("# Comparison") and "Nominal members" in text and "win rate" in text
    data = json.loads(js.read_text())
    assert set(data) == {"dry_circle", "split_mu"}
    entry = data["split_mu"]["paper"]
    assert entry["sim_time_s"] == 1.0  # the nominal member's metrics at the top
    assert len(entry["members"]) == 3 and entry["members"][0] == {
        k: v for k, v in entry.items() if k not in ("members", "summary", "paired")
    }
    assert set(entry["summary"]["rms_position_error_m"]) >= {"mean", "median", "p90", "ci95"}
    assert set(entry["summary"]["diverged"]) >= {"rate", "ci95"}
    assert set(entry["paired"]["uncompensated"]["rms_position_error_m"]) >= {
        "mean_diff", "ci95", "win_rate"
    }  # fmt: skip
    for scenario in ("dry_circle", "split_mu"):
        paths = _entity_paths(tmp_path / f"c_{scenario}.rrd")
        assert any(p.startswith("/paper/") for p in paths), paths
        assert any(p.startswith("/uncompensated/") for p in paths), paths


def _numbers(results):
    return {
        (s, c, i, k): v
        for s, per in results.items()
        for c, ms in per.items()
        for i, m in enumerate(ms)
        for k, v in m.items()
        if k != "wall_time_s"
    }


def _same(a, b):
    assert a.keys() == b.keys()
    for key, v in a.items():
        w = b[key]
        both_nan = isinstance(v, float) and math.isnan(v) and math.isnan(w)
        assert w == v or both_nan, (key, v, w)


@pytest.mark.slow
def test_engines_and_chunks_give_identical_numbers():
    scenarios = [wmr_mj.load_scenario(s, SHORT_OVERRIDES) for s in ("wet_patch", "noisy_circle")]

    def go(workers, chunk):
        runs = run_ensembles(
            scenarios, ["paper", "uncompensated"], members=3, engine=LocalEngine(workers),
            chunk=chunk,
        )  # fmt: skip
        return member_metrics(runs)

    serial = go(1, 2)
    _same(_numbers(serial), _numbers(go(2, 2)))
    _same(_numbers(serial), _numbers(go(1, 1)))
    # Member k of the ensemble is exactly simulate(member k).
    m2 = wmr_mj.simulate(wmr_mj.ensemble(scenarios[1], 3)[2], "paper").metrics
    _same(
        {k: v for k, v in m2.items() if k != "wall_time_s"},
        {k: v for k, v in serial["noisy_circle"]["paper"][2].items() if k != "wall_time_s"},
    )


def test_the_public_compare_is_the_commands_json():
    import wmr_mj.experiments.comparison as comparison

    assert "compare" in wmr_mj.__all__ and wmr_mj.compare is comparison.compare
    scenario = wmr_mj.load_scenario("dry_circle", SHORT_OVERRIDES)
    results = wmr_mj.compare(
        [scenario], ["paper", "uncompensated"], members=2, engine=LocalEngine(1)
    )
    entry = results["dry_circle"]["paper"]
    assert len(entry["members"]) == 2 and set(entry["paired"]) == {"uncompensated"}
    lone = wmr_mj.simulate(scenario, "paper").metrics  # member 0 is the scenario itself
    assert entry["rms_position_error_m"] == lone["rms_position_error_m"]


def test_chunks_are_fixed_by_size():
    assert chunks(7, 3) == [range(0, 3), range(3, 6), range(6, 7)]
    with pytest.raises(InputError):
        chunks(3, 0)


def test_units_of_work_that_would_not_fit_in_memory_are_refused(monkeypatch, tmp_path, capsys):
    # One 20 s trace (10,000 periods x 64 channels x 8 bytes = 4.9 MiB) passes the load check
    # of 10 MiB, but a unit of work holds all its members' traces: 4 members on two workers
    # at once would hold 39 MiB. Refused before anything runs, naming --chunk.
    from wmr_mj.config import scale
    from wmr_mj.experiments.engine import check_memory

    monkeypatch.setattr(scale, "trace_budget", lambda: 10 * 2**20)
    args = ["compare", "dry_circle", "--controllers", "paper", "--members", "4", "--workers", "2"]
    report = tmp_path / "r.md"
    assert main([*args, "--chunk", "4", "--report", str(report)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("wmr-mj: error: --chunk: 1 unit(s) of work"), err
    assert "would hold 0.0191 GiB of traces, over the budget of 0.00977 GiB" in err[0]
    assert not report.exists()
    members = wmr_mj.ensemble(wmr_mj.load_scenario("dry_circle"), 4)
    with pytest.raises(InputError, match=r"^chunk: 2 unit"):
        check_memory([members[:2], members[2:]], LocalEngine(2))
    check_memory([members[:1], members[1:2]], LocalEngine(2))  # 9.8 MiB: fits
    check_memory([members], object())  # not a local engine: its workers have their own memory


def test_engine_propagates_errors_intact():
    with pytest.raises(InputError, match="member: expected an integer"):
        LocalEngine(2).map(_bad_member, [1, -1])


def _bad_member(k):
    return wmr_mj.ensemble(wmr_mj.load_scenario("dry_circle"), 1) and __import__(
        "wmr_mj.experiments.ensemble", fromlist=["member"]
    ).member(wmr_mj.load_scenario("dry_circle"), k)


def test_without_a_suite_a_diverged_member_exits_1(capsys):
    # A 1 mm divergence bound: the start offset (0.22 m) counts as diverged at once.
    args = ["compare", "dry_circle", "--controllers", "paper", *SHORT]
    assert main([*args, "--set", "divergence_error=0.001"]) == 1
    assert "compare: members diverged: dry_circle / paper (1 of 1)" in capsys.readouterr().err


def test_failing_expectation_exits_1_naming_scenario_controller_metric(tmp_path, capsys):
    suites = tmp_path / "suites.toml"
    suites.write_text(
        '[strict]\nscenarios = ["dry_circle"]\ncontrollers = ["paper", "uncompensated"]\n'
        "members = 2\n"
        '[[strict.expect]]\nscenario = "dry_circle"\ncontroller = "paper"\n'
        'metric = "rms_position_error_m"\nmax = 1e-9\nwhy = "impossible on purpose"\n'
        '[[strict.expect]]\nscenario = "dry_circle"\ncontroller = "uncompensated"\n'
        'metric = "diverged"\nrate_max = 0\nwhy = "a short dry run does not diverge"\n'
    )
    code = main(["compare", "--suite", "strict", "--suites-file", str(suites), *SHORT])
    err = capsys.readouterr().err
    assert code == 1
    assert "FAIL dry_circle / paper / rms_position_error_m: mean" in err
    assert "impossible on purpose" in err
    assert "1 of 2 expectations met" in err
    assert "--members" not in err  # the suite's own size: no note
    code = main(
        ["compare", "--suite", "strict", "--suites-file", str(suites), *SHORT, "--members", "1"]
    )
    assert code == 1
    err = capsys.readouterr().err
    assert "(the suite's expectations were set for 2 members; --members 1 was given)" in err


def _results():
    def m(rms, diverged=False):
        return {k: 0.0 for k in wmr_mj.metrics.METRIC_NAMES} | {
            "rms_position_error_m": rms, "diverged": diverged
        }  # fmt: skip

    a = [m(0.20), m(0.21), m(0.22), m(0.23, True)]
    b = [m(0.19), m(0.20), m(0.20), m(0.22)]
    return compare_results({"s": {"A": a, "B": b}})


def _e(**kw):
    return Expectation(scenario="s", controller="A", metric="rms_position_error_m", why="w", **kw)


def test_gates_on_statistics_by_hand():
    r = _results()
    # A - B per member: 0.01, 0.01, 0.02, 0.01: mean 0.0125, interval within [0.01, 0.02].
    hi = r["s"]["A"]["paired"]["B"]["rms_position_error_m"]["ci95"][1]
    assert 0.0125 < hi <= 0.02
    assert _e(baseline="B", diff_max=0.02).check(r) is None
    assert "upper end > 0.01" in _e(baseline="B", diff_max=0.01).check(r)
    # diff_rel: bound 0 + 0.1 x mean(B) = 0.02025.
    assert _e(baseline="B", diff_max=0.0, diff_rel=0.1).check(r) is None
    assert _e(baseline="B", diff_max=0.0, diff_rel=0.05).check(r) is not None
    assert _e(baseline="B", win_rate_min=0.0).check(r) is None
    assert "win rate against B 0 < 0.5" in _e(baseline="B", win_rate_min=0.5).check(r)
    assert _e(max=0.215, stat="mean").check(r) is None
    assert _e(max=0.215, stat="median").check(r) is None
    assert _e(max=0.225, stat="worst").check(r) is not None
    assert _e(max=0.2, stat="nominal").check(r) is None
    div = Expectation(scenario="s", controller="A", metric="diverged", why="w", rate_max=0.25)
    assert div.check(r) is None
    assert "1 of 4 members diverged" in Expectation(
        scenario="s", controller="A", metric="diverged", why="w", rate_max=0.0
    ).check(r)


def test_bad_suites_name_the_key(tmp_path):
    f = tmp_path / "s.toml"
    head = '[s]\nscenarios = ["dry_circle"]\ncontrollers = ["paper", "uncompensated"]\n'
    item = '[[s.expect]]\nscenario = "dry_circle"\ncontroller = "paper"\nwhy = "w"\n'
    cases = {
        'metric = "rms_position_error_m"\n': "expected exactly one of",
        'metric = "rms_position_error_m"\ndiff_max = 0.0\n': "baseline: missing",
        'metric = "rms_position_error_m"\nrate_max = 0.0\n': "rate_max goes with metric diverged",
        'metric = "rms_position_error_m"\nmax = 1.0\nstat = "best"\n': "stat: expected one of",
        'metric = "x"\nmax = 1.0\n': "metric: expected one of",
        'metric = "effort_Nm2s"\nbaseline = "kanayama_pi"\nwin_rate_min = 1\n': "does not run",
    }
    for body, message in cases.items():
        f.write_text(head + item + body)
        with pytest.raises(InputError, match=message):
            load_suite("s", f)
    f.write_text(head + "membres = 3\n")
    with pytest.raises(InputError, match=r"s\.membres: unknown key"):
        load_suite("s", f)


@pytest.mark.parametrize("name", ["ci", "tires"])
def test_bundled_suites_gate_paper_tc_on_every_scenario(name):
    suite = load_suite(name)
    assert suite.members is not None and suite.members >= 8
    assert all(e.why for e in suite.expectations)
    for s in suite.scenarios:
        kinds = {
            "rate" if e.rate_max is not None else "diff" if e.diff_max is not None else "other"
            for e in suite.expectations
            if e.scenario == s and e.controller == "paper_tc"
        }
        assert {"rate", "diff"} <= kinds, f"paper_tc lacks a divergence or paired gate on {s}"


def test_a_suite_may_name_a_scenario_by_path(tmp_path, capsys):
    mine = tmp_path / "mine.toml"
    mine.write_text('name = "mine"\nduration = 0.5\n[reference]\nkind = "line"\n')
    suites = tmp_path / "suites.toml"
    suites.write_text(
        f'[s]\nscenarios = ["{mine}"]\ncontrollers = ["paper"]\nmembers = 2\n'
        f'[[s.expect]]\nscenario = "{mine}"\ncontroller = "paper"\nmetric = "diverged"\n'
        'rate_max = 0\nwhy = "a half-second line does not diverge"\n'
    )
    assert main(["compare", "--suite", "s", "--suites-file", str(suites)]) == 0
    assert "1 of 1 expectations met" in capsys.readouterr().err


@pytest.mark.slow
def test_run_member_k_reproduces_member_k_of_compare(tmp_path):
    js, metrics = tmp_path / "c.json", tmp_path / "m.json"
    args = ["--controllers", "paper_tc", "--members", "4", "--chunk", "3", *SHORT]
    assert main(["compare", "wet_patch", *args, "--json", str(js)]) == 0
    run = ["run", "wet_patch", "--controller", "paper_tc", "--member", "3", "--no-rrd"]
    assert main([*run, *SHORT, "--metrics", str(metrics)]) == 0
    got = json.loads(metrics.read_text())
    want = json.loads(js.read_text())["wet_patch"]["paper_tc"]["members"][3]
    assert got["member"] == 3
    _same(
        {k: v for k, v in got["metrics"].items() if k != "wall_time_s"},
        {k: v for k, v in want.items() if k != "wall_time_s"},
    )
    nominal = json.loads(js.read_text())["wet_patch"]["paper_tc"]["members"][0]
    assert got["metrics"]["rms_position_error_m"] != nominal["rms_position_error_m"]
    assert main([*run[:-2], "--member", "-1", "--no-rrd", *SHORT]) == 2


@pytest.mark.slow
def test_an_ensemble_recording_overlays_every_members_path(tmp_path):
    rrd = tmp_path / "e.rrd"
    args = ["compare", "split_mu", "--controllers", "paper_tc,uncompensated", "--members", "3"]
    assert main([*args, *SHORT, "--rrd", str(rrd)]) == 0
    paths = _entity_paths(rrd)
    for c in ("paper_tc", "uncompensated"):
        assert {f"/{c}/members/1", f"/{c}/members/2"} <= paths, paths
        assert f"/{c}/members/0" not in paths  # the nominal member is the full run itself
        assert f"/{c}/path" in paths and any(p.startswith(f"/{c}/trace/") for p in paths)


def test_a_short_ensemble_recording_has_the_other_members_paths(tmp_path):
    # The fast tier's ensemble recording: 2 members of 0.2 s, one controller, one process.
    rrd = tmp_path / "e.rrd"
    args = ["compare", "split_mu", "--controllers", "uncompensated", "--members", "2"]
    args += ["--set", "duration=0.2", "--set", "eval_window=[0.0, 0.2]", "--workers", "1"]
    assert main([*args, "--rrd", str(rrd)]) == 0
    paths = _entity_paths(rrd)
    assert "/uncompensated/members/1" in paths and "/uncompensated/members/0" not in paths
    assert "/uncompensated/path" in paths


def test_the_help_names_the_default_controllers(capsys):
    from wmr_mj.experiments.suites import DEFAULT_CONTROLLERS

    assert main(["compare", "--help"]) == 0
    text = " ".join(capsys.readouterr().out.split())
    assert f"or {','.join(DEFAULT_CONTROLLERS)})" in text
