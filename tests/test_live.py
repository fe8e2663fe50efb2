"""Live streaming to a real Rerun gRPC server on 127.0.0.1, and what arrived read back."""

from __future__ import annotations

from collections import defaultdict
from pathlib import Path

import numpy as np
import pyarrow as pa
import pytest
from rerun.chunk import RrdReader

from wmr_mj.loop_observers import Schedule
from wmr_mj.sim import CHANNELS, simulate
from wmr_mj.viz import LiveObserver, LiveOptions, LiveSession, write_recording

pytestmark = pytest.mark.filterwarnings("ignore:RRD file has no footer")


def arrived(path: Path) -> dict[str, dict[str, tuple[np.ndarray, list]]]:
    """entity -> component -> (sim_time s, rows), over the temporal chunks, time-sorted."""
    parts: dict[str, dict[str, list]] = defaultdict(lambda: defaultdict(list))
    for chunk in RrdReader(path).stream():
        if chunk.is_static:
            continue
        rb = chunk.to_record_batch()
        if "sim_time" not in rb.schema.names:
            continue
        t = rb.column("sim_time").cast(pa.int64()).to_numpy() * 1e-9
        for name in rb.schema.names:
            if ":" in name:
                parts[chunk.entity_path][name].append((t, rb.column(name).to_pylist()))
    out: dict[str, dict[str, tuple[np.ndarray, list]]] = {}
    for entity, comps in parts.items():
        out[entity] = {}
        for comp, pieces in comps.items():
            t = np.concatenate([p[0] for p in pieces])
            rows = [r for p in pieces for r in p[1]]
            order = np.argsort(t, kind="stable")
            out[entity][comp] = (t[order], [rows[i] for i in order])
    return out


def scalars(got, entity: str) -> tuple[np.ndarray, np.ndarray]:
    t, rows = got[entity]["Scalars:scalars"]
    return t, np.array([r[0] for r in rows])


@pytest.fixture(scope="module")
def streamed(tmp_path_factory, short, grpc_server, wait_stable):
    """One short MuJoCo run streamed in blocks while it goes."""
    save = tmp_path_factory.mktemp("live") / "got.rrd"
    scenario = short("wet_patch", 1.0)
    with grpc_server(save) as url:
        session = LiveSession(LiveOptions(connect=url))
        live = LiveObserver(session, scenario, "paper", block_s=0.1, min_wall_s=0.0)
        calls: list[int] = []

        class Count:
            every = live.every

            def __call__(self, k, plant, trace):
                calls.append(k)
                assert all(len(v) == k for v in trace.values())
                return False

        run = simulate(scenario, "paper", observers=[live, Count()])
        live.finish(run)
        session.close()
        wait_stable(save)
    live.saved_to = save
    return arrived(save), run, calls, live


@pytest.mark.xdist_group("live")
def test_blocks_are_called_every_block_and_see_the_trace_so_far(streamed):
    _, run, calls, live = streamed
    n = len(run.trace["t"])
    assert live.every == 50  # 0.1 s at control_dt 2 ms
    assert calls == list(range(0, n + 1, live.every))  # before the first period, after the last


@pytest.mark.xdist_group("live")
def test_every_sample_arrived_once_with_its_time(streamed):
    got, run, _, _ = streamed
    for channel in ("e_theta", "v", "tau_L", "slip_R", "m_hat"):
        t, v = scalars(got, f"/paper/trace/{channel}")
        np.testing.assert_allclose(t, run.trace["t"], atol=1e-9, err_msg=channel)
        np.testing.assert_array_equal(v, run.trace[channel], err_msg=channel)
    t, err = scalars(got, "/paper/trace/position_error")
    tr = run.trace
    np.testing.assert_allclose(err, np.hypot(tr["x_r"] - tr["x"], tr["y_r"] - tr["y"]))
    assert "/paper/trace/Fx_L" not in got  # live sends what the panels show; the file has all
    t, rows = got["/paper/robot"]["Transform3D:translation"]
    assert len(t) == len(tr["t"])
    np.testing.assert_allclose(
        [r[0][:2] for r in rows], np.column_stack([tr["x"], tr["y"]]), atol=1e-6
    )


@pytest.mark.xdist_group("live")
def test_the_static_scene_arrived(streamed):
    _, _, _, live = streamed
    path = live.saved_to
    static = {c.entity_path for c in RrdReader(path).stream() if c.is_static}
    for entity in ("/terrain/patches", "/reference/path", "/paper/robot/chassis", "/paper/path"):
        assert entity in static, entity


def test_schedule_calls_each_observer_on_its_own_period():
    seen: dict[str, list[int]] = {"a": [], "b": []}

    class Obs:
        def __init__(self, name, every, stop_at=None):
            self.name, self.every, self.stop_at = name, every, stop_at

        def __call__(self, k, plant, trace):
            seen[self.name].append(k)
            return k == self.stop_at

    buf = np.zeros((len(CHANNELS), 100))
    sched = Schedule([Obs("a", 3), Obs("b", 5, stop_at=10)], CHANNELS)
    due, ks = sched.fire(0, None, buf), []
    while due >= 0:
        ks.append(due)
        due = sched.fire(due, None, buf)
    assert seen == {"a": [0, 3, 6, 9], "b": [0, 5, 10]}
    assert ks == [3, 5, 6, 9, 10]
    with pytest.raises(ValueError, match="expected >= 1"):
        Schedule([Obs("c", 0)], CHANNELS)


def test_an_observer_can_end_the_run_cleanly(short):
    scenario = short("dry_circle", 1.0)

    class Close:
        every = 100

        def __call__(self, k, plant, trace):
            return k == 200

    run = simulate(scenario, "paper", observers=[Close()])
    assert len(run.trace["t"]) == 200 and run.diverged_reason is None
    assert not run.metrics["diverged"]
    full = simulate(scenario, "paper")
    np.testing.assert_array_equal(
        run.trace["x"], full.trace["x"][:200]
    )  # observing changes nothing


@pytest.mark.slow
def test_compare_streams_each_controller_under_its_prefix(
    tmp_path, short, grpc_server, wait_stable
):
    scenario = short("dry_circle", 0.4)
    runs = [simulate(scenario, c) for c in ("paper", "uncompensated")]
    save = tmp_path / "got.rrd"
    with grpc_server(save) as url:
        session = LiveSession(LiveOptions(connect=url))
        write_recording(tmp_path / "file.rrd", runs, live=session)
        session.close()
        wait_stable(save)
    got = arrived(save)
    for run in runs:
        _, v = scalars(got, f"/{run.controller}/trace/v")
        np.testing.assert_array_equal(v, run.trace["v"])
    assert (tmp_path / "file.rrd").stat().st_size > 0


def test_compare_streams_the_nominal_members_while_they_run(
    tmp_path, short, grpc_server, wait_stable
):
    """``compare --connect``: the nominal runs arrive block by block as they run, each
    controller under its prefix, while the other members' chunks go to the workers."""
    from wmr_mj.experiments.comparison import run_ensembles
    from wmr_mj.experiments.engine import LocalEngine
    from wmr_mj.viz.live import live_observers

    scenario = short("dry_circle", 0.4)
    controllers = ["paper", "uncompensated"]
    save = tmp_path / "got.rrd"
    seen: dict[str, list[tuple[int, int]]] = defaultdict(list)

    class Count:
        every = 50

        def __init__(self, controller):
            self.controller = controller

        def __call__(self, k, plant, trace):
            seen[self.controller].append((k, len(trace["t"])))
            return False

    with grpc_server(save) as url:
        session = LiveSession(LiveOptions(connect=url))
        lives = live_observers(session, [(scenario, c) for c in controllers], min_wall_s=0.0)
        by = dict(zip(controllers, lives, strict=True))
        runs = run_ensembles(
            [scenario], controllers, members=3, engine=LocalEngine(2), chunk=2,
            keep_nominal=True, watch=lambda s, c: [by[c], Count(c)],
        )  # fmt: skip
        for c in controllers:
            by[c].finish(runs["dry_circle"][c][0].run)
        session.close()
        wait_stable(save)
    got = arrived(save)
    for c in controllers:
        nominal = runs["dry_circle"][c][0].run
        n = len(nominal.trace["t"])
        assert seen[c] == [(k, k) for k in range(0, n + 1, 50)]  # the trace so far, each time
        _, v = scalars(got, f"/{c}/trace/v")
        np.testing.assert_array_equal(v, nominal.trace["v"])
        alone = simulate(scenario, c)
        np.testing.assert_array_equal(nominal.trace["x"], alone.trace["x"])
