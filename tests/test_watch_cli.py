"""The viewing flags of ``run`` and ``compare``: live streaming, camera frames, bad input."""

from __future__ import annotations

import pytest
from rerun.chunk import RrdReader

from rerun_server import grpc_server, wait_stable
from wmr_mj.cli import main

pytestmark = pytest.mark.filterwarnings("ignore:RRD file has no footer")
SHORT = ["--set", "duration=0.5", "--set", "eval_window=[0, 0.5]"]


def entities(path) -> set[str]:
    return {c.entity_path for c in RrdReader(path).stream()}


def test_run_streams_live_and_records_camera_frames(tmp_path, capsys):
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


def test_compare_streams_every_controller_under_its_prefix(tmp_path, capsys):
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


def test_a_camera_needs_a_mujoco_plant(tmp_path, capsys):
    argv = ["run", "paper_ideal", "--set", "duration=0.2", "--set", "eval_window=[0, 0.2]"]
    assert main([*argv, "--no-rrd", "--out", str(tmp_path), "--camera", "chase"]) == 2
    assert "plant.kind: --camera needs a MuJoCo plant" in capsys.readouterr().err


def test_each_viewing_flag_is_in_help(capsys):
    for command, flags in (
        ("run", ("--spawn", "--connect", "--serve-web", "--camera", "--camera-fps")),
        ("compare", ("--spawn", "--connect", "--serve-web")),
        ("view", ("--controller", "--set", "--speed", "--rrd", "--metrics")),
    ):
        assert main([command, "--help"]) == 0
        text = capsys.readouterr().out
        for flag in flags:
            assert flag in text, (command, flag)
