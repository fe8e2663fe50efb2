"""Every command in the README runs: the shell blocks, and the Python block."""

from __future__ import annotations

import os
import re
import shlex
import subprocess
import sys
import sysconfig
import venv
from pathlib import Path

import pytest

from wmr_mj.cli import main

ROOT = Path(__file__).resolve().parents[1]
README = (ROOT / "README.md").read_text(encoding="utf-8")


def _blocks(lang: str) -> list[str]:
    return re.findall(rf"```{lang}\n(.*?)```", README, flags=re.S)


def _commands() -> list[str]:
    out = []
    for block in _blocks("bash"):
        for line in block.splitlines():
            line = line.split("  #")[0].strip()
            if line:
                out.append(line)
    return out


COMMANDS = _commands()


def test_readme_has_the_front_door_commands():
    assert "pip install . && wmr-mj run dry_circle --rrd dry_circle.rrd" in COMMANDS
    assert 'pip install ".[test]" && pytest' in COMMANDS
    ci = (ROOT / ".ci" / "run").read_text()
    assert 'pip install ".[test]" && pytest' in ci, "CI must run the README's test command"


@pytest.mark.parametrize("command", [c for c in COMMANDS if c.startswith("wmr-mj ")])
def test_readme_wmr_mj_command_runs(command, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    argv = shlex.split(command)[1:]
    if argv[0] == "compare" and "--suite" in argv:
        pytest.skip("the ci suite is run by .ci/run itself, after the tests")
    if argv[0] == "sweep":
        pytest.skip("a full sweep takes minutes: tests/test_sweep_cli.py runs it shortened")
    code = main(argv)
    assert code == 0, command
    for flag in ("--rrd", "--report", "--json"):
        if flag in argv:
            target = Path(argv[argv.index(flag) + 1])
            assert target.is_file() or any(tmp_path.glob(f"{target.stem}_*")), (flag, command)


def test_readme_rerun_command_opens_a_valid_recording(tmp_path, monkeypatch):
    # The viewer needs a screen; what we can check headless is that the command exists and
    # that the file it is given is a valid recording.
    assert "rerun dry_circle.rrd" in COMMANDS
    monkeypatch.chdir(tmp_path)
    assert (
        main(
            [
                "run",
                "dry_circle",
                "--rrd",
                "dry_circle.rrd",
                "--set",
                "duration=1.0",
                "--set",
                "eval_window=[0.0, 1.0]",
            ]
        )
        == 0
    )
    rerun = Path(sys.executable).with_name("rerun")
    result = subprocess.run(
        [str(rerun), "rrd", "verify", "dry_circle.rrd"], capture_output=True, text=True, timeout=120
    )
    assert result.returncode == 0, result.stderr


def test_readme_python_block_runs(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    (code,) = _blocks("python")
    exec(compile(code, "README.md", "exec"), {})
    assert (tmp_path / "wet.rrd").is_file()


def test_readme_install_and_main_job_from_another_directory(tmp_path):
    """``pip install .`` (not editable) then the main job, run from a folder outside the repo.

    The new venv sees this environment's packages through a ``.pth`` file (for the heavy
    dependencies; only the build backend comes from the package index); what it checks is that the
    built wheel carries the MJCF robot and the bundled scenarios and that the console script
    works from anywhere.
    """
    env_dir = tmp_path / "venv"
    venv.EnvBuilder(with_pip=True).create(env_dir)
    py = env_dir / "bin" / "python"
    own = subprocess.run(
        [str(py), "-c", "import sysconfig; print(sysconfig.get_paths()['purelib'])"],
        capture_output=True,
        text=True,
        check=True,
    ).stdout.strip()
    (Path(own) / "zz_parent_env.pth").write_text(sysconfig.get_paths()["purelib"] + "\n")
    install = subprocess.run(
        [str(py), "-m", "pip", "install", "--quiet", "--no-deps", str(ROOT)],
        capture_output=True,
        text=True,
        timeout=600,
    )
    assert install.returncode == 0, install.stderr
    work = tmp_path / "elsewhere"
    work.mkdir()
    env = {k: v for k, v in os.environ.items() if k != "PYTHONPATH"}
    run = subprocess.run(
        [str(env_dir / "bin" / "wmr-mj"), "run", "dry_circle", "--rrd", "dry_circle.rrd"],
        cwd=work,
        capture_output=True,
        text=True,
        timeout=600,
        env=env,
    )
    assert run.returncode == 0, run.stderr
    assert (work / "dry_circle.rrd").stat().st_size > 0
    assert (work / "out" / "dry_circle_paper.metrics.json").is_file()
    where = subprocess.run(
        [str(py), "-c", "import wmr_mj; print(wmr_mj.__file__)"],
        cwd=work,
        capture_output=True,
        text=True,
        env=env,
    )
    assert str(env_dir) in where.stdout, "the venv's own copy must be the one imported"


def test_readme_lists_every_bundled_scenario_and_controller_with_its_description():
    from wmr_mj import controllers
    from wmr_mj.scenario import describe_all

    for name, description in describe_all():
        assert f"| `{name}` | {description} |" in README, f"README scenario row for {name}"
    for name, spec in controllers().items():
        assert f"| `{name}` | {spec.description} |" in README, f"README controller row for {name}"
