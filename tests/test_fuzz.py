"""Fuzzing the command in-process: scenario overrides, scenario files and output paths.

Whatever the input, ``wmr-mj run`` exits 0, 1 or 2; no traceback reaches stderr; exit 2 is
one line; bad input leaves every existing file as it was; no temporary file is left and
nothing is written outside the working folder.

Profiles (``WMR_MJ_FUZZ``): ``ci`` (default: a fixed set of examples, well under a minute)
and ``long`` (random, thousands of examples; run it on demand).
"""

from __future__ import annotations

import contextlib
import dataclasses
import io
import json
import math
import os
import tempfile
from pathlib import Path
from typing import Any

import pytest
from hypothesis import HealthCheck, assume, event, given, settings
from hypothesis import strategies as st

import wmr_mj
from wmr_mj.cli import main
from wmr_mj.cli.overrides import set_overrides
from wmr_mj.config import scale
from wmr_mj.errors import WmrError
from wmr_mj.scenario import bundled_dir

settings.register_profile(
    "ci",
    max_examples=100,
    derandomize=True,
    database=None,
    deadline=None,
    suppress_health_check=[HealthCheck.too_slow, HealthCheck.filter_too_much],
)
settings.register_profile(
    "long",
    max_examples=int(os.environ.get("WMR_MJ_FUZZ_EXAMPLES", "3000")),
    deadline=None,
    suppress_health_check=[HealthCheck.too_slow, HealthCheck.filter_too_much],
)
PROFILE = os.environ.get("WMR_MJ_FUZZ", "ci")

SCENARIOS = ["dry_circle", "paper_ideal", "noisy_circle", "split_mu", "icy_patch_fiala"]
CONTROLLERS = list(wmr_mj.controllers())
MAX_STEPS = 60_000
"""Examples that would take more physics steps are skipped (the budget of a quick run)."""


def _leaf_keys() -> dict[str, Any]:
    """Every dotted key of a scenario with its default value."""
    out: dict[str, Any] = {}

    def walk(obj: Any, key: str) -> None:
        if dataclasses.is_dataclass(obj):
            for f in dataclasses.fields(obj):
                if f.name not in ("source", "true_robot", "member"):
                    walk(getattr(obj, f.name), f"{key}.{f.name}".lstrip("."))
        elif key == "controller.params":
            for name, params in obj.items():
                walk(params, f"controller.{name}")
        else:
            out[key] = obj

    for name in ("dry_circle", "paper_ideal"):
        walk(wmr_mj.load_scenario(name), "")
    return {k: v for k, v in out.items() if k != "controller.params"}


KEYS = _leaf_keys()
BOGUS = ["bogus", "terrain.bogus", "robot.r.x", "controller.nope.k1", "plant.mujoco", "robot"]
FACTORS = [0.0, -1.0, 1e-9, 0.01, 0.5, 0.99, 1.01, 2.0, 10.0, 1e3, 1e300]
# Durations and time steps only from values that keep an accepted run short.
SHORT = {
    "duration": [-1.0, 0.0, 1e-9, 0.001, 0.004, 0.05, math.nan, math.inf, 1e12],
    "plant.physics_dt": [1e-300, 1e-5, 5e-4, 1e-3, 2e-3, -1e-3, 0.0, math.nan],
    "plant.mujoco.settle_time": [0.0, 0.01, 0.2, -1.0, math.inf, 1e9],
}

finite = st.floats(-1e6, 1e6, allow_nan=False)
anything = st.one_of(
    st.floats(allow_nan=True, allow_infinity=True),
    st.integers(-(10**20), 10**20),
    st.booleans(),
    st.text(max_size=12),
    st.lists(finite, max_size=3),
    st.just(1e-320),
    st.just(-0.0),
)
patch = st.fixed_dictionaries(
    {"shape": st.sampled_from(["rect", "circle", "strip", "hexagon"]), "mu": anything},
    optional={
        "x": st.lists(st.one_of(finite, st.just(math.nan)), max_size=3),
        "y": st.lists(finite, max_size=3),
        "center": st.lists(st.one_of(finite, st.just(math.nan), st.just(math.inf)), max_size=3),
        "radius": anything,
        "label": st.text(max_size=8),
    },
)
names = st.one_of(
    st.text(max_size=12),
    st.sampled_from(["../../x", "/abs", "a/b", "..", ".", "", "x" * 201, "y" * 200, "a\0b"]),
)


@st.composite
def overrides(draw: Any) -> tuple[str, Any]:
    key = draw(st.sampled_from([*KEYS, *BOGUS, "terrain.patches", "name"]))
    if key in SHORT:
        return key, draw(st.sampled_from(SHORT[key]))
    if key == "terrain.patches":
        return key, draw(st.lists(patch, max_size=3))
    if key == "name":
        return key, draw(names)
    default = KEYS.get(key)
    if isinstance(default, float | int) and not isinstance(default, bool):
        scaled = st.sampled_from(FACTORS).map(lambda f: f * (default or 1.0))
        return key, draw(st.one_of(scaled, anything))
    if isinstance(default, bool):
        return key, draw(st.one_of(st.booleans(), anything))
    if isinstance(default, str):
        choices = ["coulomb", "fiala", "magic_formula", "ideal", "mujoco", "line", "circle"]
        return key, draw(st.one_of(st.sampled_from(choices), anything))
    return key, draw(anything)


def toml(value: Any) -> str:
    """A Python value as a TOML value."""
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, float):
        return (
            "nan"
            if math.isnan(value)
            else ("inf" if value > 0 else "-inf")
            if math.isinf(value)
            else repr(value)
        )
    if isinstance(value, int):
        return str(value)
    if isinstance(value, str):
        return json.dumps(value)
    if isinstance(value, list):
        return "[" + ", ".join(toml(v) for v in value) + "]"
    if isinstance(value, dict):
        return "{" + ", ".join(f"{k} = {toml(v)}" for k, v in value.items()) + "}"
    raise TypeError(value)


@st.composite
def scenario_file(draw: Any) -> str:
    """A bundled scenario's text, mutated line by line."""
    lines = (bundled_dir() / f"{draw(st.sampled_from(SCENARIOS))}.toml").read_text().splitlines()
    for _ in range(draw(st.integers(0, 3))):
        i = draw(st.integers(0, max(0, len(lines) - 1)))
        what = draw(st.sampled_from(["drop", "value", "garbage", "dup", "truncate"]))
        if what == "drop" and lines:
            del lines[i]
        elif what == "value" and lines and "=" in lines[i]:
            key = lines[i].split("=")[0]
            lines[i] = f"{key}= {toml(draw(anything))}"
        elif what == "garbage":
            lines.insert(i, draw(st.text(max_size=20)).replace("\r", ""))
        elif what == "dup" and lines:
            lines.insert(i, lines[i])
        elif what == "truncate":
            lines = lines[:i]
    return "\n".join(lines) + "\n"


def _snapshot(root: Path) -> dict[str, bytes]:
    return {str(p.relative_to(root)): p.read_bytes() for p in root.rglob("*") if p.is_file()}


def _quick(argv_sets: list[str]) -> bool:
    """Whether the run these overrides give, if accepted, stays short."""
    try:
        s = wmr_mj.load_scenario(SCEN_FOR_CHECK[0], set_overrides(argv_sets))
    except (WmrError, TypeError):
        return True  # refused at load: instant
    return scale.physics_steps(s) <= MAX_STEPS and s.duration <= 0.2


SCEN_FOR_CHECK = ["dry_circle"]


def _run_and_check(root: Path, argv: list[str], scenario: Path | None) -> None:
    before = _snapshot(root)
    out, err = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
        code = main(argv)
    text = err.getvalue()
    event(f"exit {code}")
    assert code in (0, 1, 2), (code, argv, text)
    assert "Traceback" not in text, (argv, text)
    after = _snapshot(root)
    temps = [k for k in after if Path(k).name.startswith(".wmr-")]
    assert temps == [], temps
    if code == 2:
        assert len(text.strip().splitlines()) == 1, (argv, text)
        assert after == before, argv
    else:
        changed = {k for k in before if after.get(k) != before[k]}
        assert changed <= {"work/old.json"}, (changed, argv)
    if scenario is not None:
        assert after[str(scenario.relative_to(root))] == before[str(scenario.relative_to(root))]
    outside = sorted(p.name for p in root.iterdir())
    assert outside == ["work"], outside


def _workspace(tmp: str) -> tuple[Path, Path]:
    root = Path(tmp)
    work = root / "work"
    work.mkdir()
    (work / "old.json").write_text("older")
    return root, work


@pytest.mark.slow
@settings.get_profile(PROFILE)
@given(
    scenario=st.sampled_from(SCENARIOS),
    sets=st.lists(overrides(), max_size=4),
    controller=st.one_of(st.none(), st.sampled_from([*CONTROLLERS, "nope"])),
    metrics=st.sampled_from(["new.json", "old.json", "sub/m.json", "sub/", "", None]),
    rrd=st.sampled_from([None, None, None, "r.rrd", "old.json"]),
    out=st.sampled_from(["out", "out", "old.json", "a/b/", "", "."]),
)
def test_fuzz_overrides(scenario, sets, controller, metrics, rrd, out):
    items = ["duration=0.03", "eval_window=[0.0, 0.03]"]
    items += [f"{k}={toml(v)}" for k, v in sets]
    SCEN_FOR_CHECK[0] = scenario
    assume(_quick(items))
    with tempfile.TemporaryDirectory() as tmp:
        root, work = _workspace(tmp)
        argv = ["run", scenario, "--out", str(work / out) if out else ""]
        argv += [a for item in items for a in ("--set", item)]
        if controller is not None:
            argv += ["--controller", controller]
        argv += ["--no-rrd"] if rrd is None else ["--rrd", str(work / rrd)]
        if metrics is not None:
            argv += ["--metrics", str(work / metrics) if metrics else ""]
        _run_and_check(root, argv, None)


@pytest.mark.slow
@settings.get_profile(PROFILE)
@given(
    text=scenario_file(),
    metrics=st.sampled_from(["new.json", "old.json", "scenario.toml", "./scenario.toml"]),
)
def test_fuzz_scenario_files(text, metrics):
    items = ["duration=0.03", "eval_window=[0.0, 0.03]"]
    with tempfile.TemporaryDirectory() as tmp:
        root, work = _workspace(tmp)
        path = work / "scenario.toml"
        path.write_text(text, encoding="utf-8")
        SCEN_FOR_CHECK[0] = str(path)
        assume(_quick(items))
        argv = ["run", str(path), "--no-rrd", "--metrics", str(work / metrics)]
        argv += [a for item in items for a in ("--set", item)]
        _run_and_check(root, argv, path)
