"""``wmr-mj tune``: spaces, members disjoint from judging, one study for any worker count,
resume, the overlay into ``run``, and bad input before any run."""

from __future__ import annotations

import contextlib
import json
import sqlite3
import tomllib
from pathlib import Path

import numpy as np
import pytest

from wmr_mj import load_scenario, simulate
from wmr_mj.cli import main
from wmr_mj.cli.overrides import params_overlay
from wmr_mj.control import registry
from wmr_mj.errors import InputError
from wmr_mj.experiments.ensemble import MAX_MEMBERS, ensemble
from wmr_mj.experiments.pool import LocalEngine
from wmr_mj.experiments.space import check_space, parse_space, parse_spec
from wmr_mj.experiments.tune import TUNING_OFFSET, tune, tuning_members

QUICK = {"duration": 1.5, "eval_window": [0.5, 1.5]}
QUICK_ARGS = ["--set", "duration=1.5", "--set", "eval_window=[0.5, 1.5]"]
FAR_OFF = {"controller.kanayama_pi.kp": 0.2, "controller.kanayama_pi.ki": 0.5}
SPACE = ["kp=log:0.1:20", "ki=log:0.5:50"]


def _small(**kw):
    args = dict(
        space=SPACE,
        trials=4,
        members=2,
        judge_members=2,
        generation=2,
        overrides={**QUICK, **FAR_OFF},
        engine=LocalEngine(1),
    )
    args.update(kw)
    return tune(["dry_circle"], "kanayama_pi", **args)


def _strip(value):
    """``value`` without the keys that start with ``wall`` (wall times), at any depth."""
    if isinstance(value, dict):
        return {k: _strip(v) for k, v in value.items() if not k.startswith("wall")}
    if isinstance(value, list):
        return [_strip(v) for v in value]
    return value


def _same(a, b):
    assert json.dumps(_strip(a)) == json.dumps(_strip(b))


# --------------------------------------------------------------------------- spaces


@pytest.mark.parametrize(
    ("spec", "kind", "low", "high", "choices"),
    [
        ("1:5", "float", 1.0, 5.0, ()),
        ("log:0.1:10", "log", 0.1, 10.0, ()),
        ("int:1:8", "int", 1, 8, ()),
        ('sat,tanh,"sign"', "choice", None, None, ("sat", "tanh", "sign")),
        ("true,false", "choice", None, None, (True, False)),
        ("0.1,0.2", "choice", None, None, (0.1, 0.2)),
    ],
)
def test_specs_parse_into_dimensions(spec, kind, low, high, choices):
    d = parse_spec("controller.paper.k1", spec)
    assert (d.kind, d.low, d.high, d.choices) == (kind, low, high, choices)


@pytest.mark.parametrize(
    ("spec", "message"),
    [
        ("5", "expected LOW:HIGH"),
        ("5:1", "LOW < HIGH"),
        ("1:1", "LOW < HIGH"),
        ("log:0:1", "LOW > 0"),
        ("int:1.5:3", "an integer"),
        ("a:b", "a finite number"),
        ("1:inf", "a finite number"),
        ("cubic:1:2", "expected LOW:HIGH"),
        ("1,1", "distinct"),
        ("[1],[2]", "numbers, true/false or strings"),
    ],
)
def test_malformed_specs_are_one_line_errors(spec, message):
    with pytest.raises(InputError, match=message) as err:
        parse_spec("controller.paper.k1", spec)
    assert "\n" not in str(err.value) and "controller.paper.k1" in str(err.value)


def test_a_bare_name_is_the_controllers_parameter_and_others_are_refused():
    (d,) = parse_space(["k1=log:1:50"], "paper_tc")
    assert d.key == "controller.paper_tc.k1"
    assert parse_space(["terrain.mu=0.3:0.9"], "paper")[0].key == "terrain.mu"
    for items, message in [
        (["k9=1:2"], "not a parameter of paper"),
        (["controller.paper_tc.k1=1:2"], "not of the controller tuned"),
        (["k1=1:2", "controller.paper.k1=1:3"], "given twice"),
        (["k1"], "expected KEY=SPEC"),
    ]:
        with pytest.raises(InputError, match=message):
            parse_space(items, "paper")


def test_every_builtin_controller_declares_a_space_its_scenarios_accept():
    for name in ("paper", "paper_tc", "uncompensated", "no_dob", "kanayama_pi"):
        declared = registry.get(name).tunable
        assert declared, name
        dims = parse_space(None, name)
        assert [d.key for d in dims] == [f"controller.{name}.{k}" for k in declared]
    check_space(parse_space(None, "paper_tc"), ["wet_patch"], {})
    assert "l1" not in registry.get("no_dob").tunable  # its observer does not run


def test_a_bound_the_scenario_checks_refuse_is_named_before_any_run():
    dims = parse_space(["l1=log:1:1000"], "paper")
    with pytest.raises(InputError, match=r"--space controller.paper.l1=log:1:1000: 1000"):
        check_space(dims, ["wet_patch"], {})


# --------------------------------------------------------------------------- members


def test_tuning_members_are_disjoint_from_every_judging_ensemble():
    s = load_scenario("wet_patch")
    tuning = tuning_members(s, 50)
    assert [m.member for m in tuning] == list(range(TUNING_OFFSET, TUNING_OFFSET + 50))
    assert TUNING_OFFSET >= MAX_MEMBERS  # a judging ensemble has members 0..MAX_MEMBERS-1
    judging = ensemble(s, 200)

    def draws(m):
        patch = m.terrain.patches[0]
        return (m.initial.x, m.initial.y, m.initial.theta, m.terrain.mu, patch.mu, m.seed)

    seen = {draws(m) for m in judging}
    assert len(seen) == 200
    assert not seen & {draws(m) for m in tuning}
    assert all(m.member != 0 for m in tuning)  # the nominal scenario is a judging member


# --------------------------------------------------------------------------- studies


@pytest.mark.slow
def test_one_study_on_one_and_two_workers_is_identical():
    one = _small(engine=LocalEngine(1))
    two = _small(engine=LocalEngine(2))
    _same(one.json, two.json)
    assert [t["number"] for t in one.json["trials"]] == [0, 1, 2, 3]
    assert one.json["tuning_members"] == [TUNING_OFFSET, TUNING_OFFSET + 1]


@pytest.mark.slow
def test_a_short_study_improves_gains_that_start_far_off_and_helps_held_out():
    result = _small(trials=8, generation=4)
    data = result.json
    first = data["trials"][0]  # the parameters as loaded, on the same members: exactly 1
    assert first["params"] == {
        f"controller.kanayama_pi.{k}": v for k, v in (("kp", 0.2), ("ki", 0.5))
    }
    assert first["objective"] == 1.0
    assert data["best"]["objective"] < 0.85, data["best"]
    ratios = [t["objective"] for t in data["trials"] if t["feasible"]]
    assert min(ratios) == data["best"]["objective"]
    assert result.held_out_line.startswith("held out (2 judging members")
    assert "tuning helped" in result.held_out_line
    entry = data["held_out"]["dry_circle"]
    tuned = np.mean([m["rms_position_error_m"] for m in entry["tuned"]["members"]])
    default = np.mean([m["rms_position_error_m"] for m in entry["default"]["members"]])
    assert tuned < default
    # the judging members are the ensemble compare runs: members 0 and 1
    nominal = load_scenario("dry_circle", {**QUICK, **FAR_OFF})
    assert entry["default"]["members"][0]["rms_position_error_m"] == pytest.approx(
        simulate(nominal, "kanayama_pi").metrics["rms_position_error_m"],
        abs=0,
    )


@pytest.mark.slow
def test_resume_continues_the_stored_study_as_if_never_stopped(tmp_path):
    whole = _small(storage=f"sqlite:///{tmp_path / 'whole.db'}")
    storage = f"sqlite:///{tmp_path / 'parts.db'}"
    _small(trials=2, storage=storage, judge_members=0)
    with pytest.raises(InputError, match="expected --resume"):
        _small(storage=storage)
    with pytest.raises(InputError, match="other settings"):
        _small(storage=storage, resume=True, members=3)
    resumed = _small(storage=storage, resume=True)
    _same(whole.json, resumed.json)


class _Interrupting(LocalEngine):
    """Ctrl-C in the middle of the second generation's runs."""

    calls = 0

    def map(self, fn, items, on_done=None):
        type(self).calls += 1
        if type(self).calls == 3:  # baseline, generation 0, generation 1
            raise KeyboardInterrupt
        return super().map(fn, items, on_done)


@pytest.mark.slow
def test_an_interrupted_study_resumes_to_the_same_trials(tmp_path):
    whole = _small(storage=f"sqlite:///{tmp_path / 'whole.db'}")
    storage = f"sqlite:///{tmp_path / 'cut.db'}"
    with pytest.raises(KeyboardInterrupt):
        _small(storage=storage, engine=_Interrupting(1))
    resumed = _small(storage=storage, resume=True)
    _same(whole.json, resumed.json)


# --------------------------------------------------------------------------- the command


@pytest.mark.slow
def test_the_command_writes_json_report_and_an_overlay_run_accepts(tmp_path, capsys):
    out = tmp_path / "s.json"
    argv = ["tune", "dry_circle", "--controller", "kanayama_pi", "--trials", "2"]
    argv += ["--members", "1", "--judge-members", "2", "--generation", "2", *QUICK_ARGS]
    argv += ["--set", "controller.kanayama_pi.kp=0.2", "--space", "kp=log:0.1:20"]
    argv += ["--json", str(out), "--report", str(tmp_path / "s.md")]
    argv += ["--params-out", str(tmp_path / "best.toml"), "--workers", "1"]
    plots = tmp_path / "img"
    try:
        import matplotlib  # noqa: F401

        argv += ["--plots", str(plots)]
    except ImportError:
        plots = None
    assert main(argv) == 0
    if plots is not None:
        assert sorted(p.name for p in plots.iterdir()) == ["history.png", "importances.png"]
    data = json.loads(out.read_text())
    assert set(data) >= {"controller", "scenarios", "objective", "space", "trials", "best"}
    assert data["space"] == {"controller.kanayama_pi.kp": "log:0.1:20"}
    assert set(data["held_out"]["dry_circle"]) == {"tuned", "default"}
    assert (tmp_path / "s.optuna.db").exists()  # the storage beside the outputs
    text = (tmp_path / "best.toml").read_text()
    assert text.startswith("# wmr-mj tune dry_circle --controller kanayama_pi")
    assert "# held out (2 judging members" in text
    overlay = tomllib.loads(text)
    assert overlay == {
        "controller": {"kanayama_pi": {"kp": data["best"]["params"]["controller.kanayama_pi.kp"]}}
    }
    s = load_scenario("dry_circle", params_overlay(str(tmp_path / "best.toml")))
    assert (
        s.controller.params["kanayama_pi"].kp == data["best"]["params"]["controller.kanayama_pi.kp"]
    )
    metrics = tmp_path / "m.json"
    run = ["run", "dry_circle", "--controller", "kanayama_pi", *QUICK_ARGS]
    assert main([*run, "--params", str(tmp_path / "best.toml"), "--metrics", str(metrics)]) == 0
    # --set after --params wins
    assert (
        main(
            [
                *run,
                "--params",
                str(tmp_path / "best.toml"),
                "--set",
                "controller.kanayama_pi.kp=0.2",
                "--metrics",
                str(tmp_path / "m2.json"),
            ]
        )
        == 0
    )
    tuned, far = (json.loads(p.read_text()) for p in (metrics, tmp_path / "m2.json"))
    assert tuned != far
    assert "tuning" in capsys.readouterr().out


@pytest.mark.parametrize(
    ("extra", "message"),
    [
        (["--space", "k1=5"], "expected LOW:HIGH"),
        (["--space", "k9=1:2"], "not a parameter of paper"),
        (["--space", "l1=log:1:1000"], "l1=log:1:1000: 1000"),
        (["--sampler", "grid"], "invalid choice"),
        (["--objective", "diverged"], "--objective 'diverged'"),
        (["--trials", "0"], "--trials: expected an integer >= 1"),
        (["--judge-members", "100001"], "--judge-members: expected at most 100000, got 100001"),
        (["--space", "plant.mujoco.iterations=int:1:99999999999"], "expected an integer in 1.."),
        (["--resume"], "--resume: needs --storage"),
        (["--storage", "study.db"], "expected an Optuna storage URL"),
        (["--params", "missing.toml"], "--params missing.toml: cannot read"),
        (["--workers", "2", "--scheduler", "tcp://127.0.0.1:1"], "goes with the local engine"),
    ],
)
def test_bad_input_is_one_line_and_exit_2_before_any_run(extra, message, capsys, monkeypatch):
    def no_runs(*a, **k):
        raise AssertionError("ran")

    monkeypatch.setattr(LocalEngine, "map", no_runs)
    assert main(["tune", "wet_patch", "--controller", "paper", *extra]) == 2
    err = capsys.readouterr().err
    assert message in err and err.count("\n") == 1, err


def test_a_params_file_is_checked_like_the_scenario_and_named(tmp_path, capsys):
    bad = tmp_path / "bad.toml"
    bad.write_text("[controller.paper]\nk9 = 1.0\n")
    assert main(["run", "dry_circle", "--params", str(bad)]) == 2
    err = capsys.readouterr().err
    assert f"--params {bad}" in err and "k9" in err
    bad.write_text("controller.paper.k1 = \n")
    assert main(["compare", "dry_circle", "--params", str(bad)]) == 2
    assert "not valid TOML" in capsys.readouterr().err


@pytest.mark.slow
@pytest.mark.cluster
def test_a_study_on_dask_equals_the_local_one():
    distributed = pytest.importorskip("distributed", reason="the cluster extra is not installed")
    from wmr_mj.experiments.dask_engine import DaskEngine

    local = _small(engine=LocalEngine(1))
    with (
        distributed.LocalCluster(
            n_workers=1, threads_per_worker=1, processes=True, dashboard_address=None
        ) as cluster,
        DaskEngine(cluster.scheduler_address) as engine,
    ):
        on_dask = _small(engine=engine)
    _same(local.json, on_dask.json)


def _a_trial_runs(db: Path) -> bool:
    """Whether the study in ``db`` has a running trial, read without optuna.

    Opening the storage with optuna while the tuner still creates its tables races it
    ("table ... already exists"): read-only sqlite never creates anything.
    """
    if not db.exists():
        return False
    with contextlib.closing(sqlite3.connect(f"file:{db}?mode=ro", uri=True)) as con:
        try:
            rows = con.execute("SELECT count(*) FROM trials WHERE state = 'RUNNING'").fetchone()
        except sqlite3.OperationalError:  # no tables yet, or locked for a moment
            return False
    return bool(rows[0])


@pytest.mark.slow
def test_ctrl_c_exits_130_and_leaves_a_study_resume_finishes(tmp_path):
    import os
    import signal
    import subprocess
    import sys
    import time

    import optuna

    entry = "import sys; from wmr_mj.cli.entry import main; sys.exit(main())"
    argv = [sys.executable, "-c", entry, "tune", "dry_circle"]
    argv += ["--controller", "kanayama_pi", "--space", "kp=log:0.1:20", "--trials", "12"]
    argv += ["--members", "3", "--judge-members", "0", "--generation", "4", *QUICK_ARGS]
    argv += ["--workers", "1", "--json", str(tmp_path / "s.json")]
    url = f"sqlite:///{tmp_path / 's.optuna.db'}"
    env = {**os.environ, "MUJOCO_GL": "egl"}
    proc = subprocess.Popen(
        argv,
        env=env,
        stdout=subprocess.DEVNULL,
        stderr=subprocess.PIPE,
        preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL),
    )
    deadline = time.monotonic() + 120
    db = tmp_path / "s.optuna.db"
    while not _a_trial_runs(db) and time.monotonic() < deadline and proc.poll() is None:
        time.sleep(0.2)
    names = optuna.get_all_study_names(url)
    proc.send_signal(signal.SIGINT)
    assert proc.wait(timeout=60) == 130
    assert "interrupted" in proc.stderr.read().decode()
    study = optuna.load_study(study_name=names[0], storage=url)
    assert all(t.state.name in ("COMPLETE", "RUNNING") for t in study.trials)
    assert subprocess.run([*argv, "--resume"], env=env, capture_output=True).returncode == 0
    whole = [*argv[:-1], str(tmp_path / "w.json")]
    assert subprocess.run(whole, env=env, capture_output=True).returncode == 0
    resumed, uninterrupted = (json.loads((tmp_path / n).read_text()) for n in ("s.json", "w.json"))
    _same(resumed, uninterrupted)
