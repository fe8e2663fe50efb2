"""Every command in the README runs: the shell blocks, and the Python blocks."""

from __future__ import annotations

import os
import re
import shlex
import shutil
import subprocess
import sys
import sysconfig
import venv
from pathlib import Path

import pytest

from wmr_mj.cli import main

ROOT = Path(__file__).resolve().parents[1]
README = (ROOT / "README.md").read_text(encoding="utf-8")
CI = (ROOT / ".ci" / "run").read_text(encoding="utf-8")

FAST = {"list"}
"""Subcommands whose README line takes well under 2 s; the others are ``slow``."""
NEEDS_DISPLAY = {"view"}
"""Subcommands that open a window (``gui``)."""
RUN_BY_CI = {"--suite"}
"""Flags of lines that ``.ci/run`` runs itself, after the tests (minutes of ensembles)."""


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


def _wmr_mj_params() -> list[object]:
    params = []
    for command in COMMANDS:
        if not command.startswith("wmr-mj "):
            continue
        sub = shlex.split(command)[1]
        marks = [] if sub in FAST else [pytest.mark.slow]
        if sub in NEEDS_DISPLAY:
            marks.append(pytest.mark.gui)
        params.append(pytest.param(command, marks=marks, id=command[:60]))
    return params


def test_readme_has_the_front_door_commands():
    assert "pip install . && wmr-mj run dry_circle --rrd dry_circle.rrd" in COMMANDS
    assert 'pip install ".[test]" && pytest' in COMMANDS
    assert 'pip install ".[test]" && pytest' in CI, "CI must run the README's test command"


def test_readme_is_short():
    assert len(README.splitlines()) < 200


def test_readme_full_run_is_what_ci_runs():
    full = [c for c in COMMANDS if c.startswith("pytest ")]
    assert full, "the README states the full run as a `pytest ...` line"
    for command in full:
        assert command in CI, f"{command!r}: .ci/run must run the README's full run"


def test_readme_suite_commands_are_run_by_ci():
    for command in COMMANDS:
        if command.startswith("wmr-mj compare") and "--suite" in command:
            suite = shlex.split(command)[shlex.split(command).index("--suite") + 1]
            assert f"--suite {suite}" in CI, f"{command!r}: .ci/run runs this suite"


@pytest.mark.parametrize("command", _wmr_mj_params())
def test_readme_wmr_mj_command_runs(command, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    argv = shlex.split(command)[1:]
    if RUN_BY_CI & set(argv):
        pytest.skip("the suite is run by .ci/run itself, after the tests")
    if argv[0] in NEEDS_DISPLAY and not os.environ.get("DISPLAY"):
        pytest.skip("needs a display (tests/test_viewer.py runs the viewer under Xvfb)")
    code = main(argv)
    assert code == 0, command
    for flag in ("--rrd", "--report", "--json", "--out", "--bag"):
        if flag in argv:
            target = Path(argv[argv.index(flag) + 1])
            written = target.exists() or any(tmp_path.glob(f"{target.stem}_*"))
            assert written, (flag, command)


@pytest.mark.slow
def test_readme_rerun_command_opens_a_valid_recording(tmp_path, monkeypatch):
    # The viewer needs a screen; what we can check headless is that the command's file name
    # is the one the main job writes, and that such a file is a valid recording.
    assert "`rerun dry_circle.rrd`" in README
    monkeypatch.chdir(tmp_path)
    argv = ["run", "dry_circle", "--rrd", "dry_circle.rrd", "--set", "duration=1.0"]
    assert main([*argv, "--set", "eval_window=[0.0, 1.0]"]) == 0
    rerun = Path(sys.executable).with_name("rerun")
    result = subprocess.run(
        [str(rerun), "rrd", "verify", "dry_circle.rrd"], capture_output=True, text=True, timeout=120
    )
    assert result.returncode == 0, result.stderr


@pytest.mark.slow
@pytest.mark.parametrize("index", range(len(_blocks("python"))))
def test_readme_python_block_runs(index, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    code = _blocks("python")[index]
    exec(compile(code, f"README.md, python block {index}", "exec"), {})
    for name in re.findall(r'"([\w.-]+\.rrd)"', code):
        assert (tmp_path / name).is_file(), name


@pytest.mark.slow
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


def test_readme_links_resolve():
    for target in re.findall(r"\]\(([^)#]+)(?:#[^)]*)?\)", README):
        if not target.startswith(("http://", "https://")):
            assert (ROOT / target).is_file(), f"README links {target}, which does not exist"


@pytest.mark.slow
def test_docs_site_builds_strictly(tmp_path):
    """``mkdocs build --strict`` (the README's docs line): every page, link and table builds."""
    mkdocs = shutil.which("mkdocs") or str(Path(sys.executable).with_name("mkdocs"))
    if not Path(mkdocs).is_file():
        pytest.skip("mkdocs is not installed (extra docs)")
    assert 'pip install ".[docs]" && mkdocs build --strict' in COMMANDS
    env = {**os.environ, "NO_MKDOCS_2_WARNING": "1"}
    result = subprocess.run(
        [mkdocs, "build", "--strict", "--site-dir", str(tmp_path / "site")],
        cwd=ROOT,
        capture_output=True,
        text=True,
        timeout=900,
        env=env,
    )
    assert result.returncode == 0, result.stderr[-3000:]
    assert (tmp_path / "site" / "scenarios" / "index.html").is_file()
