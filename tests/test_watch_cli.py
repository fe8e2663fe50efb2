"""The viewing flags of ``run`` and ``compare``: live streaming, camera frames, bad input."""

from __future__ import annotations

import re
import shlex
import urllib.request
from pathlib import Path

import pytest
from rerun.chunk import RrdReader

from wmr_mj.cli import main

pytestmark = pytest.mark.filterwarnings("ignore:RRD file has no footer")
SHORT = ["--set", "duration=0.5", "--set", "eval_window=[0, 0.5]"]


def entities(path) -> set[str]:
    return {c.entity_path for c in RrdReader(path).stream()}


@pytest.mark.gui
def test_run_streams_live_and_records_camera_frames(tmp_path, capsys, grpc_server, wait_stable):
    save, rrd = tmp_path / "got.rrd", tmp_path / "run.rrd"
    with grpc_server(save) as url:
        argv = ["run", "icy_patch", *SHORT, "--rrd", str(rrd), "--out", str(tmp_path)]
        argv += ["--connect", url, "--camera", "top", "--camera-size", "64x48"]
        assert main(argv) == 0
        wait_stable(save)
    out = capsys.readouterr().out
    assert "live: " in out and "% of the run" in out
    assert "camera top: 6 frames 64x48" in out
    got, kept = entities(save), entities(rrd)
    for ents in (got, kept):
        assert {"/paper/camera", "/paper/trace/v", "/paper/robot"} <= ents
    assert "/paper/trace/Fx_L" in kept  # the file has every channel


def test_compare_streams_every_controller_under_its_prefix(
    tmp_path, capsys, grpc_server, wait_stable
):
    save = tmp_path / "got.rrd"
    with grpc_server(save) as url:
        argv = ["compare", "dry_circle", "--controllers", "paper,uncompensated", *SHORT]
        assert main([*argv, "--workers", "1", "--connect", url]) == 0
        wait_stable(save)
    got = entities(save)
    assert {"/paper/trace/v", "/uncompensated/trace/v"} <= got


@pytest.mark.parametrize(
    ("extra", "message"),
    [
        (["--connect", "localhost:9876"], "--connect localhost:9876: expected a Rerun URL"),
        (["--camera", "nope"], "--camera nope: unknown camera; expected one of chase, top"),
        (["--camera", "top", "--camera-size", "65x48"], "--camera-size 65x48: expected even"),
        (["--camera", "top", "--camera-size", "big"], "--camera-size big: expected WIDTHxHEIGHT"),
        (["--camera", "top", "--camera-fps", "0"], "--camera-fps 0.0: expected a positive"),
    ],
)
def test_bad_viewing_flags_are_one_line_and_exit_2(tmp_path, capsys, extra, message):
    rrd = tmp_path / "x.rrd"
    assert main(["run", "dry_circle", *SHORT, "--rrd", str(rrd), *extra]) == 2
    err = capsys.readouterr().err
    assert message in err and err.count("\n") == 1
    assert not rrd.exists()


def test_live_targets_are_checked_before_the_run(tmp_path, capsys, monkeypatch, free_port):
    rrd = tmp_path / "x.rrd"
    url = f"rerun+http://127.0.0.1:{free_port()}/proxy"  # nothing listens there
    assert main(["run", "dry_circle", *SHORT, "--rrd", str(rrd), "--connect", url]) == 2
    err = capsys.readouterr().err
    assert f"--connect {url}: nothing accepts connections" in err and err.count("\n") == 1
    monkeypatch.delenv("DISPLAY", raising=False)
    monkeypatch.delenv("WAYLAND_DISPLAY", raising=False)
    assert main(["run", "dry_circle", *SHORT, "--rrd", str(rrd), "--spawn"]) == 2
    assert "--spawn: no display to open a Rerun viewer on" in capsys.readouterr().err
    assert not rrd.exists()


def test_a_camera_needs_a_mujoco_plant(tmp_path, capsys):
    argv = ["run", "paper_ideal", "--set", "duration=0.2", "--set", "eval_window=[0, 0.2]"]
    assert main([*argv, "--no-rrd", "--out", str(tmp_path), "--camera", "chase"]) == 2
    assert "--camera: needs a MuJoCo plant; bundled:paper_ideal has plant.kind 'ideal'" in (
        capsys.readouterr().err
    )


def test_save_is_rrd_as_rerun_examples_spell_it(tmp_path):
    argv = ["run", "dry_circle", *SHORT, "--out", str(tmp_path), "--save", str(tmp_path / "s.rrd")]
    assert main(argv) == 0
    assert (tmp_path / "s.rrd").stat().st_size > 0


def test_each_viewing_flag_is_in_help(capsys):
    for command, flags in (
        ("run", ("--spawn", "--connect", "--serve-web", "--camera", "--camera-fps", "--save")),
        ("compare", ("--spawn", "--connect", "--serve-web", "--camera", "--save")),
        ("view", ("--controller", "--set", "--speed", "--rrd", "--metrics")),
    ):
        assert main([command, "--help"]) == 0
        text = capsys.readouterr().out
        for flag in flags:
            assert flag in text, (command, flag)


# ------------------------------------------------------- the commands of docs/watching.md

WATCHING = (Path(__file__).resolve().parents[1] / "docs" / "watching.md").read_text("utf-8")


def watching_commands() -> list[str]:
    section = WATCHING.split("## Live", 1)[1].split("\n## ", 1)[0]
    (block,) = re.findall(r"```sh\n(.*?)```", section, flags=re.S)
    return [line.split("  #")[0].strip() for line in block.splitlines() if line.strip()]


def test_the_watching_page_has_a_command_for_each_flag():
    text = " ".join(watching_commands())
    for flag in ("--spawn", "--connect", "--serve-web", "--camera", "--rrd", "compare", "view"):
        assert flag in text, flag


def _tiered(command: str) -> object:
    """A README command as a test parameter: camera frames need GL, compare is slow."""
    if "--camera" in command:
        return pytest.param(command, marks=pytest.mark.gui)
    if command.startswith("wmr-mj compare"):
        return pytest.param(command, marks=pytest.mark.slow)
    return command


@pytest.mark.parametrize("command", [_tiered(c) for c in watching_commands()])
def test_readme_watching_command_runs(
    command, tmp_path, monkeypatch, capsys, grpc_server, wait_stable, free_port
):
    """Each command as written, shortened to 0.5 s (and small frames) so the suite stays fast.

    ``--spawn`` starts a headless ``rerun --serve-grpc`` where the viewer would listen;
    ``--serve-web`` is fetched over HTTP while it serves; ``view`` runs under Xvfb.
    """
    from wmr_mj.viz import live

    monkeypatch.chdir(tmp_path)
    argv = shlex.split(command)[1:] + SHORT
    if "--camera" in argv:
        argv += ["--camera-size", "96x64"]
    if argv[0] == "view":
        pytest.skip("run under Xvfb by tests/test_viewer.py")
    save = tmp_path / "got.rrd"
    with grpc_server(save) as url:
        port = int(url.rsplit(":", 1)[1].split("/")[0])
        argv = [a.replace("127.0.0.1:9876", f"127.0.0.1:{port}") for a in argv]
        spawned: list[int] = []
        monkeypatch.setattr(live, "SPAWN_PORT", port)
        monkeypatch.setattr(live.rr, "spawn", lambda port, **kw: spawned.append(port))
        monkeypatch.setenv("DISPLAY", ":0")  # the stand-in viewer needs none
        web, grpc = free_port(), free_port()
        monkeypatch.setattr(live, "WEB_PORT", web)
        monkeypatch.setattr(live, "GRPC_PORT", grpc)
        served: list[str] = []

        def fetch(session) -> None:  # instead of serving until Ctrl-C
            if session.web_url is None:
                return
            with urllib.request.urlopen(f"http://127.0.0.1:{web}/", timeout=30) as page:
                served.append(page.read(200).decode("utf-8", "replace"))

        monkeypatch.setattr(live.LiveSession, "wait", fetch)
        assert main(argv) == 0, command
        if "--spawn" in argv or "--connect" in argv:
            wait_stable(save)
            assert "/paper/trace/v" in entities(save)
    if "--spawn" in argv:
        assert spawned == [port]
    if "--serve-web" in argv:
        assert served and "<" in served[0]  # the web viewer's page
    if "--rrd" in argv:
        rrd = Path(argv[argv.index("--rrd") + 1])
        assert rrd.is_file()
        if "--camera" in argv:
            assert "/paper/camera" in entities(rrd)


@pytest.mark.gui
def test_compare_films_every_controller_into_its_recording(tmp_path, capsys):
    rrd = tmp_path / "cmp.rrd"
    argv = ["compare", "icy_patch", "--controllers", "paper,uncompensated", *SHORT]
    argv += ["--workers", "1", "--rrd", str(rrd), "--camera", "top", "--camera-size", "64x48"]
    assert main(argv) == 0
    ents = entities(rrd)
    assert {"/paper/camera", "/uncompensated/camera"} <= ents
    from test_recording import blueprint_names

    names = blueprint_names(rrd)
    assert names["Camera top (paper)"] == "/paper/camera"
    assert names["Camera top (uncompensated)"] == "/uncompensated/camera"


def test_frames_need_somewhere_to_go(tmp_path, capsys):
    argv = ["run", "dry_circle", *SHORT, "--no-rrd", "--out", str(tmp_path), "--camera", "top"]
    assert main(argv) == 2
    assert "--camera: the frames go into a recording" in capsys.readouterr().err
    assert main(["compare", "dry_circle", *SHORT, "--camera", "top"]) == 2
    assert "--camera: the frames go into a recording" in capsys.readouterr().err


@pytest.mark.gui
def test_frames_render_headless_without_mujoco_gl_set(tmp_path, wmr_mj_exe):
    """No display, no MUJOCO_GL: the command picks EGL (or OSMesa) before importing mujoco."""
    import os
    import subprocess

    env = {k: v for k, v in os.environ.items() if k not in ("MUJOCO_GL", "DISPLAY")}
    argv = [wmr_mj_exe, "run", "dry_circle", *SHORT, "--rrd", str(tmp_path / "c.rrd")]
    argv += ["--out", str(tmp_path), "--camera", "top", "--camera-size", "64x48"]
    done = subprocess.run(argv, capture_output=True, text=True, env=env, timeout=300)
    assert done.returncode == 0, done.stderr
    assert "camera top: 6 frames 64x48" in done.stdout
