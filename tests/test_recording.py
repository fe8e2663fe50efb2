"""Recordings read back from the file: values, entity layout, blueprint, atomicity, verify."""

from __future__ import annotations

import math
import subprocess
import sys
from collections import defaultdict
from pathlib import Path

import numpy as np
import pyarrow as pa
import pytest
from rerun.chunk import RrdReader

from wmr_mj import viz
from wmr_mj.scenario import from_dict
from wmr_mj.sim import CHANNELS, Run
from wmr_mj.types import INTERNAL_CHANNELS
from wmr_mj.viz import record, write_recording

N = 500
DT = 0.002
ICE = {"shape": "rect", "mu": 0.1, "label": "ice", "x": [1, 2], "y": [-1, 1]}
WET = {"shape": "circle", "mu": 0.3, "label": "wet", "center": [-1, 1], "radius": 0.5}


def scenario(name: str = "t"):
    raw = {
        "name": name,
        "duration": N * DT,
        "robot": {"torque_limit": 3.0},
        "terrain": {"mu": 0.8, "patches": [ICE, WET]},
    }
    return from_dict(raw)


def trace(seed: int, internals: bool = True) -> dict[str, np.ndarray]:
    """Every channel of sim.CHANNELS with distinct known values; a circle for the pose."""
    rng = np.random.default_rng(seed)
    t = np.arange(N) * DT
    tr = {c: rng.normal(size=N) for c in CHANNELS}
    tr["t"] = t
    tr["x"], tr["y"] = np.cos(t), np.sin(t) + 0.01 * seed
    tr["theta"] = t + math.pi / 2
    tr["x_r"], tr["y_r"] = np.cos(t) + 0.1, np.sin(t)
    tr["psi_L"] = np.full(N, 2.0)
    tr["psi_R"] = np.full(N, -1.0)
    if internals:
        tr["slip_L_hat"][:10] = np.nan  # an estimator that starts late: gaps, not NaNs
    else:
        for c in INTERNAL_CHANNELS:
            tr[c] = np.full(N, np.nan)
    return tr


def make_run(controller: str, seed: int, name: str = "t", internals: bool = True) -> Run:
    return Run(scenario(name), controller, trace(seed, internals))


def chunks_by_entity(path: Path) -> dict[str, list]:
    out = defaultdict(list)
    for chunk in RrdReader(path).stream():
        out[chunk.entity_path].append(chunk)
    return out


def temporal(chunks: list, component: str) -> tuple[np.ndarray, np.ndarray]:
    """``(sim_time in s, values)`` of a component over an entity's temporal chunks."""
    times, values = [], []
    for chunk in chunks:
        if chunk.is_static:
            continue
        rb = chunk.to_record_batch()
        if component not in rb.schema.names:
            continue
        times.append(rb.column("sim_time").cast(pa.int64()).to_numpy() * 1e-9)
        rows = rb.column(component).to_pylist()
        assert all(len(row) == 1 for row in rows), "one instance per row"
        values.append(np.asarray([row[0] for row in rows], dtype=np.float64))
    t, v = np.concatenate(times), np.concatenate(values)
    order = np.argsort(t, kind="stable")
    return t[order], v[order]


def static_value(chunks: list, component: str) -> list:
    for chunk in chunks:
        rb = chunk.to_record_batch()
        if chunk.is_static and component in rb.schema.names:
            return rb.column(component).to_pylist()[0]
    raise AssertionError(f"no static {component}")


@pytest.fixture(scope="module")
def two_runs(tmp_path_factory) -> tuple[Path, list[Run]]:
    runs = [make_run("paper", 1), make_run("open_loop", 2, internals=False)]
    path = tmp_path_factory.mktemp("rec") / "two.rrd"
    write_recording(path, runs)
    return path, runs


def test_scalar_series_round_trip(two_runs):
    path, runs = two_runs
    ents = chunks_by_entity(path)
    for run, prefix in zip(runs, ("/paper", "/open_loop"), strict=True):
        for channel in ("x", "e_theta", "v", "tau_R", "mu_L", "contact_R"):
            t, v = temporal(ents[f"{prefix}/trace/{channel}"], "Scalars:scalars")
            # sim_time is stored in integer nanoseconds.
            np.testing.assert_allclose(t, run.trace["t"], atol=1e-9, err_msg=f"{prefix} {channel}")
            np.testing.assert_array_equal(v, run.trace[channel], err_msg=f"{prefix} {channel}")
    _, err = temporal(ents["/paper/trace/position_error"], "Scalars:scalars")
    tr = runs[0].trace
    np.testing.assert_allclose(err, np.hypot(tr["x_r"] - tr["x"], tr["y_r"] - tr["y"]))


def test_nan_channels_are_skipped(two_runs):
    path, runs = two_runs
    ents = chunks_by_entity(path)
    for channel in INTERNAL_CHANNELS:
        assert f"/open_loop/trace/{channel}" not in ents, channel
        assert f"/paper/trace/{channel}" in ents, channel
    t, v = temporal(ents["/paper/trace/slip_L_hat"], "Scalars:scalars")
    np.testing.assert_allclose(t, runs[0].trace["t"][10:], atol=1e-9)
    np.testing.assert_array_equal(v, runs[0].trace["slip_L_hat"][10:])


def test_pose_and_wheels_are_transform_columns(two_runs):
    path, runs = two_runs
    ents = chunks_by_entity(path)
    tr = runs[0].trace
    r = runs[0].scenario.robot.r
    _, trans = temporal(ents["/paper/robot"], "Transform3D:translation")
    np.testing.assert_allclose(trans, np.column_stack([tr["x"], tr["y"], np.full(N, r)]), atol=1e-6)
    _, quat = temporal(ents["/paper/robot"], "Transform3D:quaternion")  # (x, y, z, w), float32
    np.testing.assert_allclose(quat[:, 2], np.sin(tr["theta"] / 2), atol=1e-6)
    np.testing.assert_allclose(quat[:, 3], np.cos(tr["theta"] / 2), atol=1e-6)
    # Constant encoder rate 2 rad/s: the left wheel has turned 2 t about body y.
    _, wq = temporal(ents["/paper/robot/wheel_L"], "Transform3D:quaternion")
    np.testing.assert_allclose(wq[:, 1], np.sin(tr["t"]), atol=1e-5)
    _, wt = temporal(ents["/paper/robot/wheel_L"], "Transform3D:translation")
    np.testing.assert_allclose(wt[0], [0.0, runs[0].scenario.robot.b, 0.0], atol=1e-6)
    assert all(c.is_static for c in ents["/paper/robot/chassis"])


def test_static_scene_logged_once(two_runs):
    path, _ = two_runs
    ents = chunks_by_entity(path)
    assert len(ents["/terrain/patches"]) == 1 and ents["/terrain/patches"][0].is_static
    assert static_value(ents["/terrain/patches"], "Boxes3D:labels") == ["ice mu=0.1"]
    assert static_value(ents["/terrain/circles"], "Cylinders3D:labels") == ["wet mu=0.3"]
    assert static_value(ents["/paper/trace/v"], "SeriesLines:names") == ["paper v"]
    _, tau_max = temporal(ents["/robot_params/tau_max"], "Scalars:scalars")
    np.testing.assert_array_equal(tau_max, [3.0, 3.0])
    assert "/reference/path" in ents and "/paper/path" in ents and "/open_loop/path" in ents


def blueprint_names(path: Path) -> dict[str, str | None]:
    """Display name -> space origin (None for a container) of every view and container."""
    reader = RrdReader(path)
    (bp,) = reader.blueprints()
    names: dict[str, str | None] = {}
    for chunk in reader.stream(store=bp):
        rb = chunk.to_record_batch()
        cols = rb.schema.names
        if "ViewBlueprint:display_name" in cols:
            for name, origin in zip(
                rb.column("ViewBlueprint:display_name").to_pylist(),
                rb.column("ViewBlueprint:space_origin").to_pylist(),
                strict=True,
            ):
                names[name[0]] = origin[0]
        if "ContainerBlueprint:display_name" in cols:
            for name in rb.column("ContainerBlueprint:display_name").to_pylist():
                names[name[0]] = None
    return names


def test_blueprint_embedded(two_runs):
    path, _ = two_runs
    names = blueprint_names(path)
    assert names["Map (top-down)"] == "/"
    assert names["Robot (paper)"] == "/paper/robot"  # a chase camera in the robot's frame
    for panel in viz.PANELS:
        assert panel.title in names, panel.title


def test_blueprint_leaves_out_empty_panels(tmp_path):
    path = tmp_path / "ol.rrd"
    write_recording(path, [make_run("open_loop", 3, internals=False)])
    names = blueprint_names(path)
    assert "Observer d_hat_v [N], d_hat_omega [N m]" not in names
    assert "Position error [m]" in names


def test_rrd_verify(two_runs):
    path, _ = two_runs
    rerun = Path(sys.executable).with_name("rerun")
    done = subprocess.run(
        [str(rerun), "rrd", "verify", str(path)], capture_output=True, text=True, timeout=60
    )
    assert done.returncode == 0, done.stdout + done.stderr
    RrdReader(path).store()  # needs the footer written on disconnect


def test_several_scenarios_get_their_own_roots(tmp_path):
    path = tmp_path / "many.rrd"
    runs = [
        make_run("paper", 1, "wet"),
        make_run("paper", 2, "ice"),
        make_run("open_loop", 3, "ice"),
    ]
    write_recording(path, runs)
    ents = chunks_by_entity(path)
    for prefix in ("/wet/paper", "/ice/paper", "/ice/open_loop"):
        assert f"{prefix}/trace/v" in ents, prefix
        assert f"{prefix}/robot" in ents, prefix
    assert "/wet/terrain/patches" in ents and "/ice/terrain/patches" in ents
    assert "/terrain/patches" not in ents
    _, v = temporal(ents["/ice/open_loop/trace/v"], "Scalars:scalars")
    np.testing.assert_array_equal(v, runs[2].trace["v"])
    names = blueprint_names(path)
    assert "wet" in names and "ice" in names


def test_plan_prefixes():
    groups = viz.plan([make_run("paper", 1), make_run("paper", 2), make_run("pid", 3)])
    assert [s.prefix for s in groups[0].slots] == ["/paper", "/paper_2", "/pid"]
    (g,) = viz.plan([make_run("paper", 1, "dry circle")])
    assert g.root == "" and g.slots[0].prefix == "/paper"
    # Names are sanitised for entity paths; two that sanitise alike still get their own roots.
    a, b = viz.plan([make_run("paper", 1, "dry circle"), make_run("paper", 2, "dry_circle")])
    assert (a.root, b.root) == ("/dry_circle", "/dry_circle_2")
    assert (a.slots[0].prefix, b.slots[0].prefix) == ("/dry_circle/paper", "/dry_circle_2/paper")
    with pytest.raises(ValueError, match="at least one run"):
        viz.plan([])
    empty = Run(scenario(), "paper", {c: np.zeros(0) for c in CHANNELS})
    with pytest.raises(ValueError, match="'paper' of 't': empty trace"):
        viz.plan([empty])


def test_failed_write_keeps_older_file(tmp_path, monkeypatch):
    path = tmp_path / "old.rrd"
    path.write_bytes(b"older recording")

    def boom(*args, **kwargs):
        raise RuntimeError("disk full")

    monkeypatch.setattr(record, "send_series", boom)
    with pytest.raises(RuntimeError, match="disk full"):
        write_recording(path, [make_run("paper", 1)])
    assert path.read_bytes() == b"older recording"
    assert [p.name for p in tmp_path.iterdir()] == ["old.rrd"]


def test_a_simulated_run_records(tmp_path):
    from wmr_mj import load_scenario, simulate

    run = simulate(load_scenario("paper_ideal", {"duration": 0.2, "eval_window": [0.0, 0.2]}))
    path = tmp_path / "sim.rrd"
    write_recording(path, [run])
    ents = chunks_by_entity(path)
    prefix = f"/{run.controller}"
    t, v = temporal(ents[f"{prefix}/trace/v"], "Scalars:scalars")
    np.testing.assert_allclose(t, run.trace["t"], atol=1e-9)
    np.testing.assert_array_equal(v, run.trace["v"])
    assert f"{prefix}/robot" in ents
