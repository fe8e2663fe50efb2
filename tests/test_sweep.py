"""Sweeps: the grid and its validation, the local engine's faults, the resume cache, and one
set of numbers whatever the worker count."""

from __future__ import annotations

import dataclasses
import json
import multiprocessing
import os
import signal
import subprocess
import sys
from pathlib import Path

import pytest

from wmr_mj import load_scenario
from wmr_mj.errors import InputError
from wmr_mj.experiments import grid, sweep
from wmr_mj.experiments.cache import Cache, cache_key
from wmr_mj.experiments.pool import LocalEngine

SHORT = {"duration": 3.0, "eval_window": [0.0, 3.0]}  # long enough to reach the patch


# ------------------------------------------------------------------------------------ grid


def test_axis_values_are_toml_values_split_at_top_level_commas():
    axis = grid.parse_axis('terrain.patches=[],[{shape="rect", mu=0.1, x=[0, 1], y=[0, 1]}]')
    assert axis.values == ([], [{"shape": "rect", "mu": 0.1, "x": [0, 1], "y": [0, 1]}])
    assert grid.parse_axis("reference.v=1.5, 2,3e0").values == (1.5, 2, 3.0)
    assert grid.parse_axis('reference.kind=line,"circle"').values == ("line", "circle")


def test_points_are_the_product_with_the_first_axis_slowest():
    axes = grid.parse_grid(["a=1,2", "b.c=x,y,z"])
    pts = grid.points(axes)
    assert len(pts) == 6
    assert pts[0] == {"a": 1, "b.c": "x"} and pts[1] == {"a": 1, "b.c": "y"}
    assert pts[3] == {"a": 2, "b.c": "x"}


def test_an_indexed_key_changes_one_field_of_one_patch():
    (scenario,) = grid.validate("wet_patch", SHORT, [{"terrain.patches[0].mu": 0.05}])
    nominal = load_scenario("wet_patch")
    assert scenario.terrain.patches == (dataclasses.replace(nominal.terrain.patches[0], mu=0.05),)
    assert scenario.duration == 3.0


def test_a_point_applies_after_the_set_overrides_it_follows():
    circle = {"shape": "circle", "mu": 0.2, "center": [2, 0], "radius": 1}
    base = {"terrain.patches[0].mu": 0.3, **SHORT, "terrain.patches": [circle]}
    (s,) = grid.validate("wet_patch", base, [{}])
    assert s.terrain.patches[0].mu == 0.2  # the later whole list replaces the earlier item
    (s,) = grid.validate("wet_patch", base, [{"terrain.patches[0].mu": 0.4}])
    assert s.terrain.patches[0].shape == "circle" and s.terrain.patches[0].mu == 0.4


@pytest.mark.parametrize(
    ("texts", "message"),
    [
        ([], "^grid: expected at least one KEY=V1,V2"),
        (["terrain.mu"], "expected KEY=V1,V2"),
        (["terrain.mu=0.1,,0.2"], "value 2 is empty"),
        (["terrain.mu=0.1,a b"], "value 2: expected a TOML value"),
        (["terrain.mu=0.1,0.1"], "0.1 is repeated"),
        (["terrain.mu=0.1", "terrain.mu=0.2"], "given twice"),
        (["terrain..mu=0.1"], "expected KEY=V1,V2"),
    ],
)
def test_malformed_grids_are_one_line_errors(texts, message):
    with pytest.raises(InputError, match=message) as err:
        grid.parse_grid(texts)
    assert "\n" not in str(err.value)


@pytest.mark.parametrize(
    ("axis", "message"),
    [
        (
            "terrain.patches[0].mu=0.3,-1",
            r"point terrain.patches\[0\].mu=-1: .*expected a number >= 0",
        ),
        ("terrain.patches[2].mu=0.1", r"has 1 element\(s\); expected an index below 1"),
        ("robot.wings=1", r"point robot.wings=1: .*unknown key"),
        ("terrain[0].mu=1", "terrain is not a list"),
    ],
)
def test_every_point_is_validated_and_a_bad_one_named(axis, message):
    with pytest.raises(InputError, match=message) as err:
        sweep.plan("wet_patch", grid.parse_grid([axis]), ["paper"], overrides=SHORT)
    assert "\n" not in str(err.value)


def test_plan_checks_controllers_and_chunk_size():
    axes = grid.parse_grid(["terrain.mu=0.5"])
    with pytest.raises(InputError, match="nonesuch"):
        sweep.plan("dry_circle", axes, ["paper", "nonesuch"], overrides=SHORT)
    with pytest.raises(InputError, match="given twice"):
        sweep.plan("dry_circle", axes, ["paper", "paper"], overrides=SHORT)
    with pytest.raises(InputError, match=r"^chunk: expected an integer >= 1"):
        sweep.plan("dry_circle", axes, ["paper"], overrides=SHORT, chunk=0)


# ---------------------------------------------------------------------------- local engine


def _die_once(item):
    """Kill this worker process the first time ``item`` (value, marker path) runs."""
    value, marker = item
    if marker is not None and not Path(marker).exists():
        Path(marker).touch()
        os.kill(os.getpid(), signal.SIGKILL)
    return value * value


def test_local_engine_resubmits_the_batches_of_a_dead_worker(tmp_path):
    items = [(i, str(tmp_path / "m") if i == 3 else None) for i in range(8)]
    seen = []
    out = LocalEngine(2).map(_die_once, items, on_done=lambda i, r: seen.append(i))
    assert out == [i * i for i in range(8)]
    assert sorted(seen) == list(range(8))  # each reported once, lost ones after their rerun
    assert (tmp_path / "m").exists()


def _always_die(item):
    os.kill(os.getpid(), signal.SIGKILL)


def test_local_engine_gives_up_on_a_batch_that_always_kills_its_worker():
    with pytest.raises(RuntimeError, match="died 4 times"):
        LocalEngine(2).map(_always_die, [1, 2])


def _raise(item):
    raise InputError(f"item {item}: bad")


@pytest.mark.parametrize("workers", [1, 2])
def test_an_error_in_a_batch_reaches_the_caller_intact(workers):
    with pytest.raises(InputError, match=r"^item [01]: bad$"):
        LocalEngine(workers).map(_raise, [0, 1])


def test_an_unpicklable_function_is_an_error_not_a_hang():
    # In a subprocess with a timeout: Python 3.11's pool can hang on a pickling error.
    code = (
        "from wmr_mj.experiments.pool import LocalEngine\n"
        "try:\n    LocalEngine(2).map(lambda x: x, [1, 2, 3])\n"
        "except Exception as e:\n    print(type(e).__name__)\n"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=60)
    assert out.stdout.strip() == "PicklingError", out.stderr


# ---------------------------------------------------------------------------------- sweeps


@pytest.fixture(scope="module")
def small_plan():
    axes = grid.parse_grid(["terrain.patches[0].mu=0.05,0.15,0.6"])
    return sweep.plan("wet_patch", axes, ["paper_tc", "uncompensated"], overrides=SHORT, chunk=1)


@pytest.fixture(scope="module")
def serial(small_plan):
    return json.dumps(sweep.run(small_plan, LocalEngine(1)))


@pytest.mark.xdist_group("sweep")
@pytest.mark.slow
def test_the_sweep_json_has_the_contracts_shape(small_plan, serial):
    data = json.loads(serial)
    assert data["axes"] == {"terrain.patches[0].mu": [0.05, 0.15, 0.6]}
    assert [p["overrides"] for p in data["points"]] == [
        {"terrain.patches[0].mu": v} for v in (0.05, 0.15, 0.6)
    ]
    results = data["points"][0]["results"]["wet_patch"]
    assert set(results) == {"paper_tc", "uncompensated"}
    assert results["paper_tc"]["wall_time_s"] is None  # timings differ run to run
    assert all(m["wall_time_s"] is None for m in results["paper_tc"]["members"])
    # The patch's friction changes the runs (the grid reaches the plant).
    rms = [
        p["results"]["wet_patch"]["uncompensated"]["rms_position_error_m"] for p in data["points"]
    ]
    assert len(set(rms)) == 3


@pytest.mark.xdist_group("sweep")
@pytest.mark.slow
def test_two_workers_give_the_same_numbers_as_one(small_plan, serial):
    assert json.dumps(sweep.run(small_plan, LocalEngine(2))) == serial


@pytest.mark.xdist_group("sweep")
@pytest.mark.slow
def test_a_worker_killed_mid_sweep_costs_only_its_batches(small_plan, serial):
    killed = []

    def progress(done, total):
        children = multiprocessing.active_children()
        if done >= 2 and not killed and children:
            os.kill(children[0].pid, signal.SIGKILL)
            killed.append(children[0].pid)

    out = sweep.run(small_plan, LocalEngine(2), progress=progress)
    assert killed
    assert json.dumps(out) == serial


class _Counting:
    """An engine that counts what it is asked to run."""

    def __init__(self):
        self.ran = 0

    def map(self, fn, items, on_done=None):
        self.ran += len(items)
        return LocalEngine(1).map(fn, items, on_done)


@pytest.mark.xdist_group("sweep")
@pytest.mark.slow
def test_resume_takes_finished_batches_from_the_cache(small_plan, serial, tmp_path):
    cache = Cache(tmp_path / "cache")
    first = _Counting()
    assert json.dumps(sweep.run(small_plan, first, cache=cache)) == serial
    assert first.ran == len(small_plan.batches) == len(cache) == 6  # 3 points x 2
    again = _Counting()
    assert json.dumps(sweep.run(small_plan, again, cache=cache, resume=True)) == serial
    assert again.ran == 0
    # An interrupted sweep: two batches missing, only they run again.
    for key in [b.key() for b in small_plan.batches][1:3]:
        (tmp_path / "cache" / f"{key}.json").unlink()
    partial = _Counting()
    assert json.dumps(sweep.run(small_plan, partial, cache=cache, resume=True)) == serial
    assert partial.ran == 2
    # Without --resume everything runs again.
    fresh = _Counting()
    sweep.run(small_plan, fresh, cache=cache)
    assert fresh.ran == 6


def test_a_changed_specification_misses_the_cache(small_plan):
    axes = grid.parse_grid(["terrain.patches[0].mu=0.05,0.15,0.6"])
    other = sweep.plan(
        "wet_patch",
        axes,
        ["paper_tc", "uncompensated"],
        overrides={**SHORT, "seed": 1},
        chunk=1,
    )
    same = sweep.plan("wet_patch", axes, ["paper_tc", "uncompensated"], overrides=SHORT, chunk=1)
    old = {b.key() for b in small_plan.batches}
    assert old == {b.key() for b in same.batches}
    assert not old & {b.key() for b in other.batches}
    assert "0x" not in repr(small_plan.batches[0].scenarios)  # the key's repr is content only


def test_cache_round_trips_non_finite_numbers_exactly(tmp_path):
    cache = Cache(tmp_path / "c")
    value = [{"a": float("nan"), "b": float("inf"), "c": 0.1 + 0.2, "d": True}]
    key = cache_key("x")
    cache.put(key, value)
    back = cache.get(key)
    assert back[0]["b"] == float("inf") and back[0]["c"] == 0.1 + 0.2 and back[0]["d"] is True
    assert back[0]["a"] != back[0]["a"]
    assert cache.get(cache_key("y")) is None
    assert not list((tmp_path / "c").glob(".*"))  # no temporary file left
