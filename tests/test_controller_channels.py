"""What a controller declares: its trace channels (with units), its checks, its entry point."""

from __future__ import annotations

import os
import re
import subprocess
from pathlib import Path

import numpy as np
import pyarrow.csv as pcsv
import pyarrow.parquet as pq
import pytest
from rerun.chunk import RrdReader

import wmr_mj
from conftest import controllers_page_module
from wmr_mj.control import registry
from wmr_mj.sim import CHANNELS
from wmr_mj.sim.export import write_trace

SHORT = {"duration": 0.4, "eval_window": [0.0, 0.4]}


def test_declared_channels_reach_the_trace_the_table_and_the_recording(my_pd, tmp_path):
    s = wmr_mj.load_scenario("dry_circle", SHORT)
    run = wmr_mj.simulate(s, "pd")
    assert list(run.trace) == [*CHANNELS, "F_cmd", "M_cmd"]
    # ideal sensors: the law's error is the trace's, so F = k_forward e_x each period
    np.testing.assert_allclose(run.trace["F_cmd"], 20.0 * run.trace["e_x"], rtol=1e-12)
    assert np.isfinite(run.trace["M_cmd"]).all()
    path = tmp_path / "pd.parquet"
    write_trace(path, run)
    schema = pq.read_schema(path)
    assert schema.field("F_cmd").metadata == {b"unit": b"N"}
    assert schema.field("M_cmd").metadata == {b"unit": b"N m"}
    np.testing.assert_array_equal(pq.read_table(path)["F_cmd"].to_numpy(), run.trace["F_cmd"])
    assert run.to_frame().attrs["units"]["M_cmd"] == "N m"
    rrd = tmp_path / "pd.rrd"
    wmr_mj.write_recording(str(rrd), [run])
    values = []
    for chunk in RrdReader(rrd).stream():
        if chunk.entity_path.endswith("/trace/F_cmd") and not chunk.is_static:
            values += [
                row[0] for row in chunk.to_record_batch().column("Scalars:scalars").to_pylist()
            ]
    np.testing.assert_array_equal(values, run.trace["F_cmd"])


def test_a_batch_gives_each_member_its_own_controllers_channels(my_pd):
    s = wmr_mj.load_scenario("dry_circle", SHORT)
    pd_alone, paper_alone = wmr_mj.simulate(s, "pd"), wmr_mj.simulate(s, "paper")
    runs = wmr_mj.simulate_batch([s, s, s], ["pd", "paper", "pd"])
    assert list(runs[1].trace) == list(CHANNELS)  # paper's trace as ever
    for run, alone in zip(runs, (pd_alone, paper_alone, pd_alone), strict=True):
        assert list(run.trace) == list(alone.trace)
        for c, v in alone.trace.items():
            np.testing.assert_array_equal(run.trace[c], v, err_msg=c)


def _controller_setting(internals: dict[str, float]):
    pd = registry.get("pd")

    class Chatty(pd.factory):  # type: ignore[misc, name-defined]
        def step(self, meas, ref):
            out = super().step(meas, ref)
            self.internals = dict(internals)
            return out

    return pd.params_cls, Chatty


def test_an_undeclared_internal_stops_the_run_naming_it(my_pd):
    params, chatty = _controller_setting({"F_cmd": 1.0, "sigma_v": 2.0, "v_c": 0.0})
    wmr_mj.register_controller("chatty", "PD and more", params, chatty, channels={"F_cmd": "N"})
    try:
        s = wmr_mj.load_scenario("dry_circle", SHORT)
        with pytest.raises(wmr_mj.InputError, match=r"'chatty'.*\['sigma_v'\].*channels="):
            wmr_mj.simulate(s, "chatty")
        with pytest.raises(wmr_mj.InputError, match="sigma_v"):
            wmr_mj.simulate_batch([s, s], ["paper", "chatty"])
    finally:
        registry.unregister("chatty")


def test_declared_channels_must_be_new(my_pd):
    pd = registry.get("pd")
    with pytest.raises(ValueError, match="common"):
        wmr_mj.register_controller("bad", "x", pd.params_cls, pd.factory, channels={"v_c": "m/s"})
    with pytest.raises(TypeError, match="unit"):
        wmr_mj.register_controller("bad", "x", pd.params_cls, pd.factory, channels={"s": ""})
    with pytest.raises(TypeError, match="identifier"):
        wmr_mj.register_controller("bad", "x", pd.params_cls, pd.factory, channels={"a b": "1"})
    assert "bad" not in registry.controllers()
    wmr_mj.register_controller("bad", "x", pd.params_cls, pd.factory, channels={"theta": "rad"})
    try:
        s = wmr_mj.load_scenario("dry_circle", SHORT)
        with pytest.raises(ValueError, match=r"'bad'.*\['theta'\]"):
            wmr_mj.simulate(s, "bad")
    finally:
        registry.unregister("bad")


def test_a_parameter_class_check_runs_at_load(my_pd):
    # k_forward dt^2 < 4 m: 5 kg at 2 ms allows 5e6 N/m; the paper's own check still answers
    ok = wmr_mj.load_scenario("dry_circle", {"controller.pd.k_forward": 4.9e6})
    assert ok.controller.params["pd"].k_forward == 4.9e6
    with pytest.raises(wmr_mj.InputError, match=r"controller\.pd\.k_forward: expected a gain < 5e"):
        wmr_mj.load_scenario("dry_circle", {"controller.pd.k_forward": 5.1e6})
    with pytest.raises(wmr_mj.InputError, match=r"controller\.paper\.l1: expected l \* control_dt"):
        wmr_mj.load_scenario("dry_circle", {"controller.paper.l1": 1e5})


def _plugin(root: Path, module: str, code: str) -> dict[str, str]:
    """A fake installed distribution under ``root`` whose entry point names ``module``."""
    dist = root / "fake_wmr_plugin-0.1.dist-info"
    dist.mkdir()
    (dist / "METADATA").write_text("Metadata-Version: 2.1\nName: fake-wmr-plugin\nVersion: 0.1\n")
    (dist / "entry_points.txt").write_text(f"[wmr_mj.controllers]\npd = {module}\n")
    if code:
        (root / f"{module}.py").write_text(code, encoding="utf-8")
    src = str(Path(wmr_mj.__file__).resolve().parents[1])
    return dict(os.environ, PYTHONPATH=os.pathsep.join([str(root), src]))


@pytest.mark.slow
def test_an_entry_point_controller_runs_from_the_command_line(tmp_path, wmr_mj_exe):
    env = _plugin(tmp_path, "my_pd", controllers_page_module())
    listed = subprocess.run([wmr_mj_exe, "list"], capture_output=True, text=True, env=env)
    assert listed.returncode == 0, listed.stderr
    assert re.search(r"^  pd +force and moment proportional", listed.stdout, flags=re.M)
    out = tmp_path / "pd.csv"
    argv = [
        wmr_mj_exe,
        "run",
        "dry_circle",
        "--controller",
        "pd",
        "--set",
        "duration=0.2",
        "--set",
        "eval_window=[0.0, 0.2]",
        "--trace",
        str(out),
        "--out",
        str(tmp_path),
    ]
    done = subprocess.run(argv, capture_output=True, text=True, env=env, cwd=tmp_path)
    assert done.returncode == 0, done.stderr
    table = pcsv.read_csv(out)
    assert table.column_names[-2:] == ["F_cmd", "M_cmd"]


def test_a_broken_entry_point_is_one_line_and_exit_2(tmp_path, wmr_mj_exe):
    env = _plugin(tmp_path, "no_such_module_here", "")
    done = subprocess.run([wmr_mj_exe, "list"], capture_output=True, text=True, env=env)
    assert done.returncode == 2, done.stderr
    lines = done.stderr.strip().splitlines()
    assert len(lines) == 1, done.stderr
    assert "entry point pd = 'no_such_module_here'" in lines[0]
    assert "fake-wmr-plugin" in lines[0] and "ModuleNotFoundError" in lines[0]
