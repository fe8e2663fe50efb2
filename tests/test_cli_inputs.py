"""Bad input: one clear line naming file, key and expectation; exit 2; older outputs untouched."""

from __future__ import annotations

from pathlib import Path

import pytest

from wmr_mj.cli import main

# (extra argv after "run", expected message fragment). Each case is bad in exactly one way.
BAD_INPUTS = [
    (["no_such_scenario"], "unknown scenario 'no_such_scenario'; expected a .toml path or one of"),
    (["missing/file.toml"], "missing/file.toml: no such scenario file"),
    (["/"], "/: is a folder; expected a scenario file"),
    (
        ["dry_circle", "--set", "terrain.mu=-0.3"],
        "bundled:dry_circle: terrain.mu: expected a number >= 0",
    ),
    (["dry_circle", "--set", 'terrain.mu="high"'], "terrain.mu: expected a number, got 'high'"),
    (
        ["dry_circle", "--set", "terrain.bogus=1"],
        "terrain.bogus: unknown key; expected one of: mu, patches",
    ),
    (["dry_circle", "--set", "terrain=5"], "terrain: expected a table"),
    (["dry_circle", "--set", "plant.physics_dt=0"], "plant.physics_dt: expected a number > 0"),
    (
        ["dry_circle", "--set", "plant.control_dt=0.0015"],
        "plant.control_dt: expected a whole multiple",
    ),
    (["dry_circle", "--set", 'plant.kind="gazebo"'], "plant.kind: expected one of: mujoco, ideal"),
    (["dry_circle", "--set", "duration=-1"], "duration: expected a number > 0"),
    (["dry_circle", "--set", "eval_window=[5.0, 1.0]"], "eval_window: expected [t0, t1]"),
    (["dry_circle", "--set", "robot.r=0"], "robot.r: expected a number > 0"),
    (["dry_circle", "--set", "initial.x=true"], "initial.x: expected a number, got True"),
    (
        ["dry_circle", "--set", "sensors.encoder_counts=1.5"],
        "sensors.encoder_counts: expected an integer",
    ),
    (
        ["dry_circle", "--set", 'terrain.patches=[{shape = "hexagon", mu = 0.1}]'],
        "terrain.patches[0].shape: expected one of rect, circle, strip",
    ),
    (
        ["dry_circle", "--set", 'terrain.patches=[{shape = "rect", mu = 0.1, y = [0, 1]}]'],
        "terrain.patches[0].x: expected [xmin, xmax] for a rect",
    ),
    (
        [
            "dry_circle",
            "--set",
            'terrain.patches=[{shape = "circle", mu = 0.1, center = [0, 0], radius = -1}]',
        ],
        "terrain.patches[0].radius: expected a number > 0",
    ),
    (["dry_circle", "--set", 'controller.kind="nope"'], "controller.kind: expected one of: "),
    (["dry_circle", "--set", "controller.paper.bogus=1"], "controller.paper.bogus: unknown key"),
    (["dry_circle", "--set", "controller.paper.k1=-5"], "controller.paper.k1: expected"),
    (["dry_circle", "--set", "controller.nope.k1=1"], "controller.nope: unknown key"),
    (["dry_circle", "--controller", "nope"], "unknown controller 'nope'; expected one of: "),
    (["dry_circle", "--set", "terrain.mu"], "--set 'terrain.mu': expected KEY=VALUE"),
    (
        ["dry_circle", "--set", "terrain.patches[0].mu=0.1"],
        "bundled:dry_circle: terrain.patches[0].mu: terrain.patches is empty; [0] indexes no",
    ),
    (
        ["wet_patch", "--set", "terrain.patches[1].mu=0.1"],
        "terrain.patches[1].mu: terrain.patches has 1 element(s); expected an index below 1",
    ),
    (["dry_circle", "--set", "terrain.patches[x].mu=0.1"], "--set 'terrain.patches[x].mu': "),
    (["dry_circle", "--set", "terrain..mu=0.1"], "expected a dotted key like terrain.mu"),
    (["dry_circle", "--set", "terrain.mu=1 2"], "--set terrain.mu: expected a TOML value"),
    (["dry_circle", "--set", "terrain.mu.x=1"], "terrain.mu is a value, not a table"),
    (["dry_circle", "--bogus-flag"], "unrecognized arguments: --bogus-flag"),
]


@pytest.fixture
def outputs(tmp_path: Path) -> tuple[Path, Path]:
    rrd = tmp_path / "old.rrd"
    metrics = tmp_path / "old.json"
    rrd.write_bytes(b"an older recording")
    metrics.write_text("older metrics")
    return rrd, metrics


@pytest.mark.parametrize(("argv", "fragment"), BAD_INPUTS, ids=[a[-1] for a, _ in BAD_INPUTS])
def test_bad_input_exit_2_one_line_outputs_untouched(argv, fragment, outputs, capsys):
    rrd, metrics = outputs
    code = main(["run", *argv, "--rrd", str(rrd), "--metrics", str(metrics)])
    err = capsys.readouterr().err
    assert code == 2, f"exit {code}, stderr: {err}"
    assert fragment in err, err
    assert len(err.strip().splitlines()) == 1, f"expected one line, got:\n{err}"
    assert "Traceback" not in err
    assert rrd.read_bytes() == b"an older recording"
    assert metrics.read_text() == "older metrics"
    assert sorted(p.name for p in rrd.parent.iterdir()) == ["old.json", "old.rrd"]


def test_bad_toml_file(tmp_path, capsys):
    bad = tmp_path / "bad.toml"
    bad.write_text("name = 'x'\nduration = = 3\n")
    assert main(["run", str(bad)]) == 2
    err = capsys.readouterr().err
    assert f"{bad}: not valid TOML" in err


def test_output_is_a_folder(tmp_path, capsys):
    assert main(["run", "dry_circle", "--rrd", str(tmp_path)]) == 2
    assert "is a folder; expected a file path" in capsys.readouterr().err


def test_unknown_top_level_key(tmp_path, capsys):
    bad = tmp_path / "typo.toml"
    bad.write_text("name = 'x'\ndurration = 3.0\n")
    assert main(["run", str(bad)]) == 2
    err = capsys.readouterr().err
    assert f"{bad}: durration: unknown key; expected one of: name, description, duration" in err


def test_compare_bad_suite_and_workers(capsys):
    assert main(["compare", "--suite", "nope"]) == 2
    assert "unknown suite 'nope'; expected one of: " in capsys.readouterr().err
    assert main(["compare", "dry_circle", "--workers", "0", "--controllers", "open_loop"]) == 2
    assert "--workers: expected an integer >= 1" in capsys.readouterr().err


MORE_BAD = [
    (["run", "dry_circle", "--set", "duration=1e9"], "duration: expected at most"),
    (["compare", "dry_circle", "--controllers", ","], "--controllers ',': expected names"),
]


@pytest.mark.parametrize(("argv", "fragment"), MORE_BAD, ids=[a[-1] for a, _ in MORE_BAD])
def test_more_bad_inputs(argv, fragment, capsys):
    assert main(argv) == 2
    err = capsys.readouterr().err
    assert fragment in err and len(err.strip().splitlines()) == 1, err


def test_unwritable_output_is_refused_before_the_run(tmp_path, capsys):
    blocker = tmp_path / "afile"
    blocker.write_text("x")
    assert main(["run", "dry_circle", "--rrd", str(blocker / "x.rrd")]) == 2
    err = capsys.readouterr().err
    assert f"--rrd {blocker / 'x.rrd'}: cannot write there" in err
    assert "Traceback" not in err


def test_outputs_are_readable_by_others(tmp_path):
    # mkstemp creates 0600 files; the rename must not make recordings private.
    import os

    from wmr_mj.atomic import write_text

    target = tmp_path / "m.json"
    write_text(target, "{}")
    mask = os.umask(0o022)
    os.umask(mask)
    assert target.stat().st_mode & 0o777 == 0o666 & ~mask


def test_a_folder_does_not_hide_a_bundled_scenario(tmp_path, monkeypatch):
    from wmr_mj.scenario import resolve

    monkeypatch.chdir(tmp_path)
    (tmp_path / "dry_circle").mkdir()
    assert resolve("dry_circle")[1] == "bundled:dry_circle"


def test_two_scenarios_of_one_name_are_refused(tmp_path, capsys):
    copy = tmp_path / "mine.toml"
    copy.write_text('name = "dry_circle"\nduration = 1.0\n')
    assert main(["compare", "dry_circle", str(copy), "--controllers", "paper"]) == 2
    assert "name 'dry_circle' is also the name of dry_circle" in capsys.readouterr().err


SUITE_HEAD = '[s]\nscenarios = ["dry_circle"]\ncontrollers = ["paper"]\n[[s.expect]]\n'
BAD_SUITES = [
    (
        'scenario = "dry_circle"\ncontroller = "paper"\nmetric = "diverged"\nwhy = "w"\n',
        "s.expect[0]: expected exactly one of max, rate_max, diff_max, win_rate_min, got none",
    ),
    (
        'scenario = "dry_circle"\ncontroller = "paper"\nmetric = "diverged"\nwhy = "w"\n'
        'max = "0.1"\n',
        "s.expect[0].max: expected a number, got '0.1'",
    ),
    (
        'scenario = "dry_circle"\ncontroller = "paper"\nmetric = "nope"\nwhy = "w"\nmax = 0.1\n',
        "s.expect[0].metric: expected one of: ",
    ),
]


@pytest.mark.parametrize(("body", "fragment"), BAD_SUITES)
def test_bad_suite_files(body, fragment, tmp_path, capsys):
    f = tmp_path / "suites.toml"
    f.write_text(SUITE_HEAD + body)
    assert main(["compare", "--suite", "s", "--suites-file", str(f)]) == 2
    err = capsys.readouterr().err
    assert fragment in err, err


def test_suite_scenarios_must_be_a_list(tmp_path, capsys):
    f = tmp_path / "suites.toml"
    f.write_text('[s]\nscenarios = "dry_circle"\n')
    assert main(["compare", "--suite", "s", "--suites-file", str(f)]) == 2
    assert "s.scenarios: expected a list" in capsys.readouterr().err


@pytest.mark.parametrize(
    "data",
    [bytes(range(256)), b"\x89PNG\r\n\x1a\n\x00\x00\x00\rIHDR", b"[s]\nscenarios = [\xff]\n"],
    ids=["all-bytes", "png", "bad-utf8-in-toml"],
)
def test_a_binary_suites_file_is_bad_input(data, tmp_path, capsys):
    f = tmp_path / "suites.toml"
    f.write_bytes(data)
    assert main(["compare", "--suite", "s", "--suites-file", str(f)]) == 2
    err = capsys.readouterr().err
    assert err.startswith(f"wmr-mj: error: {f}: cannot read: expected UTF-8 text"), err
    assert len(err.strip().splitlines()) == 1 and "Traceback" not in err


def test_a_suites_file_that_is_a_folder_is_bad_input(tmp_path, capsys):
    (tmp_path / "suites.toml").mkdir()
    assert main(["compare", "--suite", "s", "--suites-file", str(tmp_path / "suites.toml")]) == 2
    err = capsys.readouterr().err
    assert "suites.toml" in err and len(err.strip().splitlines()) == 1, err


# ---------------------------------------------------------------- library names, CLI flags


@pytest.mark.parametrize(
    ("call", "library", "flag"),
    [
        ("workers", "workers: expected an integer >= 1, got 0", "--workers: expected an integer"),
        ("chunk", "chunk: expected an integer >= 1, got 0", "--chunk: expected an integer >= 1"),
        ("members", "members: expected an integer in 1..", "--members: expected an integer"),
        ("grid", "grid 'terrain.mu': expected KEY=V1,V2,...", "--grid 'terrain.mu': expected KEY"),
        ("scheduler", "scheduler 'nope': expected tcp://HOST:PORT", "--scheduler 'nope': expected"),
    ],
)
def test_library_errors_name_the_parameter_the_command_its_flag(call, library, flag, capsys):
    import wmr_mj
    from wmr_mj.errors import ArgumentError
    from wmr_mj.experiments import dask_engine, engine, grid, pool

    calls = {
        "workers": lambda: pool.LocalEngine(0),
        "chunk": lambda: engine.chunks(4, 0),
        "members": lambda: wmr_mj.ensemble(wmr_mj.load_scenario("dry_circle"), 0),
        "grid": lambda: grid.parse_axis("terrain.mu"),
        "scheduler": lambda: dask_engine.DaskEngine("nope"),
    }
    with pytest.raises(ArgumentError) as info:
        calls[call]()
    assert str(info.value).startswith(library), info.value
    assert "--" not in str(info.value)
    argv = {
        "workers": ["compare", "dry_circle", "--workers", "0"],
        "chunk": ["compare", "dry_circle", "--chunk", "0"],
        "members": ["compare", "dry_circle", "--members", "0"],
        "grid": ["sweep", "dry_circle", "--grid", "terrain.mu", "--controllers", "paper"],
        "scheduler": ["sweep", "dry_circle", "--grid", "terrain.mu=0.5", "--scheduler", "nope"],
    }[call]
    assert main(argv) == 2
    err = capsys.readouterr().err
    assert err.startswith(f"wmr-mj: error: {flag}"), err


@pytest.mark.parametrize("command", ["compare", "sweep", "tune"])
def test_every_command_that_runs_work_says_where_it_runs(command, capsys, monkeypatch):
    from wmr_mj.cli.main import make_parser

    sub = make_parser()._subparsers._group_actions[0].choices[command]  # type: ignore[union-attr]
    flags = {f for a in sub._actions for f in a.option_strings}
    assert {"--workers", "--scheduler"} <= flags
    monkeypatch.delenv("WMR_MJ_SCHEDULER", raising=False)
    argv = {
        "compare": ["compare", "dry_circle", "--controllers", "paper"],
        "sweep": ["sweep", "dry_circle", "--grid", "terrain.mu=0.5", "--controllers", "paper"],
        "tune": ["tune", "dry_circle", "--controller", "paper_tc", "--trials", "1"],
    }[command]
    assert main([*argv, "--scheduler", "nope"]) == 2
    assert capsys.readouterr().err.startswith("wmr-mj: error: --scheduler 'nope': expected")
    # Both at once: the cluster has its own workers (refused before it is reached).
    assert main([*argv, "--scheduler", "tcp://127.0.0.1:1", "--workers", "2"]) == 2
    assert "--workers: goes with the local engine" in capsys.readouterr().err


def test_a_scenario_given_twice_is_refused(capsys):
    assert main(["compare", "wet_patch", "wet_patch", "--controllers", "paper"]) == 2
    assert "wet_patch: given twice; expected each SCENARIO once" in capsys.readouterr().err
