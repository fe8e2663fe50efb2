"""``wmr-mj sweep``: its files, bad input before any run, one answer for any worker count,
and ``--resume`` from the cache beside the JSON."""

from __future__ import annotations

import json
import re
import shlex
import time
from pathlib import Path

import pytest

from wmr_mj.cli import main

QUICK = ["--set", "duration=1.0", "--set", "eval_window=[0.0, 1.0]"]
GRID = ["--grid", "terrain.patches[0].mu=0.05,0.6"]


def _sweep(tmp_path, *extra, name="s"):
    argv = ["sweep", "wet_patch", *GRID, "--controllers", "paper_tc,uncompensated", *QUICK]
    argv += ["--members", "3", "--chunk", "2"]  # 12 members, in chunks of 2
    return main([*argv, "--json", str(tmp_path / f"{name}.json"), *extra])


def test_a_tiny_sweep_writes_its_files_and_resumes_from_the_cache(tmp_path, capsys):
    # The fast tier's sweep: 2 points x 1 controller x 1 member of 0.2 s, one process.
    argv = ["sweep", "wet_patch", *GRID, "--controllers", "uncompensated", "--members", "1"]
    argv += ["--set", "duration=0.2", "--set", "eval_window=[0.0, 0.2]", "--workers", "1"]
    argv += ["--json", str(tmp_path / "s.json"), "--report", str(tmp_path / "s.md")]
    assert main(argv) == 0
    first = (tmp_path / "s.json").read_bytes()
    data = json.loads(first)
    assert [p["overrides"] for p in data["points"]] == [
        {"terrain.patches[0].mu": 0.05},
        {"terrain.patches[0].mu": 0.6},
    ]
    assert (tmp_path / "s.md").read_text().startswith("# Sweep: wet_patch")
    # one chunk: both points' members share a model structure, so one batch holds them
    assert len(list((tmp_path / "s.cache").glob("*.json"))) == 1
    (tmp_path / "s.json").unlink()
    assert main([*argv, "--resume"]) == 0
    assert (tmp_path / "s.json").read_bytes() == first
    assert "| 0.6 | uncompensated |" in capsys.readouterr().out


@pytest.mark.slow
def test_sweep_writes_the_json_the_table_and_a_png_per_metric(tmp_path, capsys):
    pytest.importorskip("matplotlib", reason="the plots extra is not installed")
    code = _sweep(tmp_path, "--report", str(tmp_path / "s.md"), "--plots", str(tmp_path / "img"))
    assert code == 0
    data = json.loads((tmp_path / "s.json").read_text())
    assert data["axes"] == {"terrain.patches[0].mu": [0.05, 0.6]}
    assert len(data["points"]) == 2
    out = capsys.readouterr().out
    assert "| 0.05 | paper_tc |" in out and "| 0.6 | uncompensated |" in out
    assert (tmp_path / "s.md").read_text().startswith("# Sweep: wet_patch")
    assert len(list((tmp_path / "img").glob("wet_patch_*.png"))) == 6
    # 2 points x 2 controllers x 3 members in chunks of 2, across points and controllers:
    assert len(list((tmp_path / "s.cache").glob("*.json"))) == 6
    entry = data["points"][1]["results"]["wet_patch"]["paper_tc"]
    assert len(entry["members"]) == 3 and set(entry["summary"]["rms_position_error_m"]) >= {
        "mean",
        "ci95",
    }
    assert "uncompensated" in entry["paired"]


@pytest.mark.slow
def test_one_and_two_workers_write_identical_files(tmp_path):
    assert _sweep(tmp_path, "--workers", "1", name="one") == 0
    assert _sweep(tmp_path, "--workers", "2", name="two") == 0
    assert (tmp_path / "one.json").read_bytes() == (tmp_path / "two.json").read_bytes()


@pytest.mark.slow
def test_resume_reuses_the_cache_and_gives_the_same_file(tmp_path, monkeypatch):
    assert _sweep(tmp_path) == 0
    first = (tmp_path / "s.json").read_bytes()
    (tmp_path / "s.json").unlink()

    def no_runs(batch):
        raise AssertionError("a cached batch ran again")

    monkeypatch.setattr("wmr_mj.experiments.sweep.run_batch", no_runs)
    assert _sweep(tmp_path, "--resume", "--workers", "1") == 0
    assert (tmp_path / "s.json").read_bytes() == first


@pytest.mark.parametrize(
    ("extra", "message"),
    [
        (["--grid", "robot.m=5.0,-1"], "point terrain.patches[0].mu=0.05, robot.m=-1:"),
        (["--grid", "initial.x=1,2", "--grid", "initial.x=3"], "given twice"),
        (["--controllers", "paper,nope"], "nope"),
        (["--chunk", "0"], "--chunk"),
        (["--workers", "0"], "--workers"),
        (["--baseline", "paper"], "--baseline paper"),
        (["--scheduler", "localhost"], "expected tcp://HOST:PORT"),
        (["--scheduler", "tcp://127.0.0.1:1", "--workers", "2"], "--workers: goes with"),
    ],
)
def test_bad_input_is_exit_2_one_line_before_any_run(tmp_path, capsys, monkeypatch, extra, message):
    def no_runs(batch):
        raise AssertionError("ran before checking")

    monkeypatch.setattr("wmr_mj.experiments.sweep.run_batch", no_runs)
    assert _sweep(tmp_path, *extra) == 2
    err = capsys.readouterr().err
    assert message in err and len(err.strip().splitlines()) == 1, err
    assert not (tmp_path / "s.json").exists() and not (tmp_path / "s.cache").exists()


@pytest.mark.cluster
def test_an_unreachable_scheduler_from_the_environment_is_exit_2_quickly(
    tmp_path, capsys, monkeypatch, free_port
):
    port = free_port()  # nothing listens there
    monkeypatch.setenv("WMR_MJ_SCHEDULER", f"tcp://127.0.0.1:{port}")
    pytest.importorskip("distributed", reason='dask.distributed is not installed (".[cluster]")')
    t0 = time.monotonic()
    assert _sweep(tmp_path) == 2
    assert time.monotonic() - t0 < 20
    err = capsys.readouterr().err
    assert f"--scheduler tcp://127.0.0.1:{port}: cannot reach the Dask scheduler" in err
    assert len(err.strip().splitlines()) == 1
    assert not (tmp_path / "s.json").exists()


def _readme_sweeps():
    root = Path(__file__).resolve().parents[1]
    text = "".join((root / f).read_text(encoding="utf-8") for f in ("README.md", "docs/sweeps.md"))
    lines = []
    for block in re.findall(r"```bash\n(.*?)```", text, flags=re.S):
        lines += [line.split("  #")[0].strip() for line in block.splitlines()]
    return [line for line in lines if line.startswith("wmr-mj sweep ")]


@pytest.mark.slow
@pytest.mark.parametrize("command", _readme_sweeps())
def test_the_readme_sweep_runs_shortened(command, tmp_path, monkeypatch):
    # The README's and docs/sweeps.md's commands, with 1 member and 1 s runs.
    pytest.importorskip("matplotlib", reason="the plots extra is not installed")
    monkeypatch.chdir(tmp_path)
    argv = shlex.split(command)[1:]
    assert main([*argv, "--members", "1", *QUICK]) == 0
    for flag in ("--json", "--report"):
        if flag in argv:
            assert Path(argv[argv.index(flag) + 1]).is_file()
    if "--plots" in argv:
        assert len(list(Path(argv[argv.index("--plots") + 1]).glob("*.png"))) == 6


def test_the_readme_shows_a_sweep():
    assert len(_readme_sweeps()) >= 2, "the README or docs/sweeps.md lost its sweep command"
