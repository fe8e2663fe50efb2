"""The validation layer: every check made at load, named by dotted key, one line, exit 2.

The constraints the plant or a controller declares, and checks again when built, are tested
against the built object on both sides of their boundary: load and constructor call the one
declaration. Errors cross worker processes intact.
"""

from __future__ import annotations

import dataclasses
import pickle
import re
import typing
from concurrent.futures import ProcessPoolExecutor

import pytest

import wmr_mj
from wmr_mj.cli import main
from wmr_mj.config import checks, scale
from wmr_mj.config.ensemble import MAX_MEMBERS
from wmr_mj.control import registry
from wmr_mj.errors import InputError, OutputError, ParamError, WmrError
from wmr_mj.plants.mujoco import MujocoParams, MujocoPlant
from wmr_mj.plants.mujoco.model import spin_mass, wheel_geometry, wheels_yaw
from wmr_mj.plants.mujoco.params import MAX_SOLVER_ITERATIONS
from wmr_mj.plants.terrain import Terrain
from wmr_mj.scenario import from_dict
from wmr_mj.sensors import MAX_ENCODER_COUNTS
from wmr_mj.types import Pose, RobotParams

PATCH = '{shape = "circle", mu = 0.1, center = [%s, 0.0], radius = 1.0}'

# (--set value, fragment). The examples first, then one case per check of the table.
LATE_OR_MISSING = [
    ("robot.I=0.05", "robot.I: expected a yaw inertia > 0.08508 kg m^2"),
    (
        "controller.paper.l1=500",
        "controller.paper.l1: expected l * control_dt < 0.7322 (the smallest reachable "
        "estimate), so l1 < 366.1 at control_dt 0.002 s",
    ),
    ("controller.uncompensated.l2=1000", "controller.uncompensated.l2: expected l * control_dt"),
    ("plant.mujoco.contact_timeconst=0.0015", "contact_timeconst: expected at least two physics"),
    ("plant.mujoco.friction_timeconst=0.001", "friction_timeconst: expected at least two physics"),
    ("initial.x=nan", "initial.x: expected a finite number, got nan"),
    ("initial.theta=inf", "initial.theta: expected a finite number, got inf"),
    ("robot.m=inf", "robot.m: expected a finite number, got inf"),
    ("robot.torque_limit=inf", "robot.torque_limit: expected a finite number"),
    ("sensors.rate=1e-320", "sensors.rate: expected 0 (every control period) or a rate >= 1e-06"),
    ("sensors.latency=nan", "sensors.latency: expected a finite number"),
    ("plant.physics_dt=1e-300", "plant.physics_dt: expected a step giving at most 1e+09 physics"),
    ("plant.physics_dt=0.002", "plant.physics_dt: expected a step in (0, 0.001] s for the MuJoCo"),
    (f"terrain.patches=[{PATCH % 'nan'}]", "terrain.patches[0].center[0]: expected a finite"),
    ("controller.paper_tc.blend_rate=inf", "controller.paper_tc.blend_rate: expected a finite"),
    ("robot.b=0.04", "robot.b: expected a half track > 0.05 m (the wheel width)"),
    ("duration=1e9", "duration: expected at most"),
    ("duration=inf", "duration: expected a finite number, got inf"),
    ("eval_window=[nan, 1.0]", "eval_window[0]: expected a finite number"),
    ("divergence_error=inf", "divergence_error: expected a finite number"),
    ("reference.v=1e400", "reference.v: expected a finite number"),
    ("seed=-1", "seed: expected an integer in 0..2**128 - 1"),
    ("robot.r=1e-320", "robot: expected a robot MuJoCo can build (MuJoCo: mass and inertia of"),
    ("robot.r=1.3e154", "robot.r: expected a number of magnitude <= 1e+12, got 1.3e+154"),
    ("plant.mujoco.iterations=10000000000000", "iterations: expected a number of magnitude"),
    ("robot.m=1" + "0" * 400, "robot.m: expected a number of magnitude <= 1e+12"),
    ("controller.open_loop.torque_L=nan", "controller.open_loop.torque_L: expected a finite"),
    ("plant.control_dt=0.0025", "plant.control_dt: expected a whole multiple (>= 1) of physics"),
    ("duration=0.001; eval_window=[0.0, 1.0]", "duration: expected at least one control period"),
]
NAMES = [
    'name="../../x"',
    'name="/abs/x"',
    'name="a/b"',
    'name="a\\\\b"',
    'name="a\\u0000b"',
    'name="tab\\there"',
    'name=".hidden"',
    'name=".."',
    'name=""',
    'name=" padded "',
    f'name="{"n" * 201}"',
]
TIRE = ["--set", 'plant.mujoco.tire="fiala"']


def _run(argv, capsys):
    code = main(["run", "dry_circle", "--no-rrd", "--metrics", "/nonexistent/never.json", *argv])
    return code, capsys.readouterr().err


@pytest.mark.parametrize(("item", "fragment"), LATE_OR_MISSING, ids=[i for i, _ in LATE_OR_MISSING])
def test_checked_at_load_one_line_exit_2(item, fragment, capsys):
    argv = [a for part in item.split("; ") for a in ("--set", part)]
    code, err = _run(argv, capsys)
    assert code == 2, err
    assert fragment in err, err
    assert err.startswith("wmr-mj: error: bundled:dry_circle: ")
    assert len(err.strip().splitlines()) == 1 and "Traceback" not in err


@pytest.mark.parametrize("item", NAMES)
def test_a_name_must_be_a_file_stem(item, capsys):
    code, err = _run(["--set", item], capsys)
    assert code == 2, err
    assert "name: expected a file stem: 1 to 200 bytes" in err
    assert len(err.strip().splitlines()) == 1


def test_a_long_but_legal_name_runs(tmp_path, capsys):
    name = "n" * checks.MAX_NAME_BYTES
    argv = ["run", "dry_circle", "--set", f'name="{name}"', "--set", "duration=0.1"]
    argv += ["--set", "eval_window=[0.0, 0.1]", "--out", str(tmp_path)]
    assert main(argv) == 0, capsys.readouterr().err
    assert (tmp_path / f"{name}_paper.metrics.json").is_file()
    assert (tmp_path / f"{name}_paper.rrd").is_file()


def test_tire_relaxation_too_short_for_the_step(capsys):
    code, err = _run([*TIRE, "--set", "plant.mujoco.tire_relaxation_x=0.0001"], capsys)
    assert code == 2
    assert "plant.mujoco.tire_relaxation_x: expected a relaxation length >= " in err


# ---------------------------------------------------------------- integer keys' bounds

# Every integer key of a scenario and its range. MuJoCo keeps the solver's iterations as C
# ints: an unbounded value got past the load into MuJoCo and failed there (exit 3).
INTEGER_BOUNDS = {
    "seed": (0, checks.MAX_SEED),
    "sensors.encoder_counts": (0, MAX_ENCODER_COUNTS),
    "ensemble.members": (1, MAX_MEMBERS),
    "plant.mujoco.iterations": (1, MAX_SOLVER_ITERATIONS),
    "plant.mujoco.ls_iterations": (1, MAX_SOLVER_ITERATIONS),
    "plant.mujoco.noslip_iterations": (0, MAX_SOLVER_ITERATIONS),
}
HUGE = 99_999_999_999  # past a C int, under the 1e12 magnitude every number is held to
TOO_LARGE = [
    (key, value)
    for key, (_, top) in INTEGER_BOUNDS.items()
    for value in [top + 1, *([HUGE] if top + 1 < HUGE else [])]
]


def _integer_keys(obj, where: str = ""):
    """The dotted keys of every ``int`` field in a loaded scenario's tables."""
    if type(obj).__name__ == "ControllerConfig":
        for name, params in obj.params.items():
            yield from _integer_keys(params, f"controller.{name}")
        return
    hints = typing.get_type_hints(type(obj))
    for f in dataclasses.fields(obj):
        key = f"{where}.{f.name}" if where else f.name
        value = getattr(obj, f.name)
        if hints[f.name] is int and key != "member":  # member: set by the ensemble, no key
            yield key
        elif dataclasses.is_dataclass(value):
            yield from _integer_keys(value, key)
        elif isinstance(value, tuple) and value and dataclasses.is_dataclass(value[0]):
            yield from _integer_keys(value[0], f"{key}[0]")


def test_every_integer_key_has_an_upper_bound():
    circle = {"shape": "circle", "mu": 0.1, "center": [0.0, 0.0], "radius": 1.0}
    tables = {"plant": {"ideal": {}}, "terrain": {"patches": [circle]}}
    s = from_dict(tables, "every table")
    assert s.plant.ideal is not None and s.terrain.patches  # every table is walked
    assert set(_integer_keys(s)) == set(INTEGER_BOUNDS)


@pytest.mark.parametrize(("key", "value"), TOO_LARGE, ids=[f"{k}={v}" for k, v in TOO_LARGE])
def test_an_integer_past_its_bound_is_one_line_exit_2(key, value, capsys):
    code, err = _run(["--set", f"{key}={value}"], capsys)
    assert code == 2, err
    assert err.startswith(f"wmr-mj: error: bundled:dry_circle: {key}: expected an integer in "), err
    assert f"got {value}" in err
    assert len(err.strip().splitlines()) == 1 and "Traceback" not in err


@pytest.mark.parametrize("key", list(INTEGER_BOUNDS))
def test_an_integer_at_its_bound_loads(key):
    low, top = INTEGER_BOUNDS[key]
    assert _load_accepts({key: low}) and _load_accepts({key: top})


# ---------------------------------------------------------------- the load copy vs the plant


def _plant_accepts(robot: RobotParams, params: MujocoParams, physics_dt: float) -> bool:
    try:
        MujocoPlant(robot, Terrain(), params, physics_dt, Pose())
    except ParamError:
        return False
    return True


def _load_accepts(overrides: dict, key: str | None = None) -> bool:
    """Whether load accepts ``overrides`` as far as ``key`` goes (default: the last key)."""
    key = key or list(overrides)[-1]
    try:
        short = {"duration": 0.1, "eval_window": [0.0, 0.1]}
        wmr_mj.load_scenario("dry_circle", {**short, **overrides})
    except InputError as exc:
        return f": {key}: " not in str(exc)
    return True


@pytest.mark.parametrize("side", [0.999, 1.001])
def test_inertia_bound_is_the_plants(side):
    bound = wheels_yaw(RobotParams())
    robot = RobotParams(I=side * bound)
    assert _load_accepts({"robot.I": robot.I}) == _plant_accepts(robot, MujocoParams(), 1e-3)
    assert _load_accepts({"robot.I": robot.I}) == (side > 1)


@pytest.mark.parametrize("side", [0.999, 1.001])
def test_track_bound_is_the_plants(side):
    b = side * 2 * wheel_geometry()[1]
    robot = RobotParams(b=b, I=40.0)
    ok = _load_accepts({"robot.b": b, "robot.I": 40.0}, "robot.b")
    assert ok == _plant_accepts(robot, MujocoParams(), 1e-3) == (side > 1)


@pytest.mark.parametrize("side", [0.99, 1.01])
def test_time_constant_bound_is_the_plants(side):
    tc = side * 2 * 5e-4
    params = MujocoParams(contact_timeconst=tc)
    over = {"plant.physics_dt": 5e-4, "plant.mujoco.contact_timeconst": tc}
    assert _load_accepts(over) == _plant_accepts(RobotParams(), params, 5e-4) == (side > 1)


@pytest.mark.parametrize("side", [0.99, 1.01])
def test_relaxation_bound_is_the_plants(side):
    # wheel_armature changes the spin inertia the bound uses: test it away from zero.
    base = MujocoParams(tire="fiala", wheel_armature=0.02)
    s = wmr_mj.load_scenario(
        "dry_circle", {"plant.mujoco.tire": "fiala", "plant.mujoco.wheel_armature": 0.02}
    )
    # The spring c_kappa m g / sigma_x against the spin inertia: omega_n dt <= 0.7.
    k, m, dt = base.tire_slip_stiffness, s.robot.m, s.plant.physics_dt
    sigma = side * k * m * 9.81 * (dt / 0.7) ** 2 / spin_mass(s.robot, base)
    params = MujocoParams(tire="fiala", wheel_armature=0.02, tire_relaxation_x=sigma)
    over = {
        "plant.mujoco.tire": base.tire,
        "plant.mujoco.wheel_armature": base.wheel_armature,
        "plant.mujoco.tire_relaxation_x": sigma,
    }
    assert _load_accepts(over) == _plant_accepts(RobotParams(), params, 1e-3) == (side > 1)


@pytest.mark.parametrize("controller", ["paper", "uncompensated", "paper_tc"])
@pytest.mark.parametrize("gain", ["l1", "l2"])
@pytest.mark.parametrize("side", [0.99, 1.01])
def test_observer_bound_is_the_controllers(controller, gain, side):
    s = wmr_mj.load_scenario("dry_circle")
    params = s.controller.params[controller]
    dt = s.plant.control_dt
    lo, hi = params.m_bounds_rel if gain == "l1" else params.I_bounds_rel
    nominal = s.robot.m if gain == "l1" else s.robot.I
    from wmr_mj.control.adaptive import outer_bounds

    value = side * outer_bounds(lo * nominal, hi * nominal)[0] / dt
    try:
        import dataclasses

        registry.build(controller, [dataclasses.replace(params, **{gain: value})], [s.robot], dt)
        built = True
    except ParamError:
        built = False
    assert _load_accepts({f"controller.{controller}.{gain}": value}) == built == (side < 1)


def test_physics_dt_limit_is_the_plants():
    from wmr_mj.plants.mujoco import MAX_PHYSICS_DT

    over = {"plant.physics_dt": 2 * MAX_PHYSICS_DT, "plant.control_dt": 2 * MAX_PHYSICS_DT}
    assert not _load_accepts(over, "plant.physics_dt")
    assert not _plant_accepts(RobotParams(), MujocoParams(), 2 * MAX_PHYSICS_DT)


# ---------------------------------------------------------------- scale guards


def test_trace_channels_bound_covers_the_loops_channels():
    from wmr_mj.sim import CHANNELS

    assert len(CHANNELS) <= scale.TRACE_CHANNELS


def test_trace_over_the_memory_budget_is_refused(monkeypatch, capsys):
    monkeypatch.setattr(scale, "trace_budget", lambda: 10 * 2**20)  # 10 MiB
    # 60 s at 500 Hz: 30,000 periods x 64 channels x 8 bytes = 14.6 MiB.
    code, err = _run(["--set", "duration=60"], capsys)
    assert code == 2
    assert "duration: expected at most 40.96 s at control_dt = 0.002 s, for the trace" in err
    assert "(this duration's: 0.0143 GiB) to fit the budget of 0.00977 GiB (half the memory" in err


def test_physics_steps_budget_counts_the_settling(monkeypatch):
    s = wmr_mj.load_scenario("dry_circle")
    assert scale.physics_steps(s) == pytest.approx((s.duration + 0.2) / s.plant.physics_dt)
    monkeypatch.setattr(scale, "MAX_PHYSICS_STEPS", 20_000)
    with pytest.raises(InputError, match=r"plant\.physics_dt: expected a step giving at most"):
        wmr_mj.load_scenario("dry_circle")


# ---------------------------------------------------------------- errors and the API


def _raise(kind: str) -> None:
    if kind == "param":
        raise ParamError("k1", "a number > 0", -1.0)
    if kind == "output":
        raise OutputError("x.json: cannot write (No space left on device)")
    wmr_mj.load_scenario("dry_circle", {"robot.I": 0.05})


def test_every_error_raised_on_purpose_is_a_wmr_error():
    assert issubclass(ParamError, WmrError) and issubclass(InputError, WmrError)
    assert issubclass(OutputError, WmrError)


def test_param_error_pickles_with_its_fields():
    e = pickle.loads(pickle.dumps(ParamError("k1", "a number > 0", -1.0)))
    assert (type(e), e.key, e.expected, e.got, str(e)) == (
        ParamError,
        "k1",
        "a number > 0",
        -1.0,
        "k1: expected a number > 0, got -1.0",
    )


@pytest.mark.parametrize("kind", ["param", "output", "input"])
def test_errors_cross_worker_processes_intact(kind):
    with ProcessPoolExecutor(max_workers=1) as pool, pytest.raises(WmrError) as info:
        pool.submit(_raise, kind).result()
    expected = {"param": ParamError, "output": OutputError, "input": InputError}[kind]
    assert type(info.value) is expected
    if kind == "param":
        assert (info.value.key, info.value.got) == ("k1", -1.0)
    if kind == "input":
        assert "robot.I: expected a yaw inertia" in str(info.value)


@pytest.mark.parametrize(
    ("args", "kwargs", "fragment"),
    [
        (("dry_circle",), {"overrides": "terrain.mu=0.3"}, "load_scenario: overrides: expected a"),
        (("dry_circle", ["terrain.mu=0.3"]), {}, "load_scenario: overrides: expected a mapping"),
        ((5,), {}, "load_scenario: path_or_name: expected a str or a path, got int 5"),
        ((None,), {}, "load_scenario: path_or_name: expected a str or a path"),
    ],
)
def test_load_scenario_rejects_wrong_argument_types(args, kwargs, fragment):
    with pytest.raises(TypeError, match="^" + re.escape(fragment)):
        wmr_mj.load_scenario(*args, **kwargs)


# ---------------------------------------------------------------- keys the settings ignore

SHORT = {"duration": 0.1, "eval_window": [0.0, 0.1]}


@pytest.mark.parametrize(
    ("overrides", "line"),
    [
        (
            {"plant.mujoco.tire_slip_stiffness": 12.0},
            "ignored key: plant.mujoco.tire_slip_stiffness (unused with plant.mujoco.tire = "
            "'coulomb')",
        ),
        (
            {"plant.mujoco.tire": "fiala", "plant.mujoco.mf_C_x": 1.5},
            "ignored key: plant.mujoco.mf_C_x (unused with plant.mujoco.tire = 'fiala')",
        ),
        (
            {"plant.ideal.mu": 0.5},
            "ignored key: plant.ideal.mu (unused with plant.kind = 'mujoco')",
        ),
        (
            {"reference.eight_size": 3.0, "reference.segments": [[0.0, 1.0, 0.0]]},
            "ignored keys: reference.eight_size, reference.segments (unused with reference.kind "
            "= 'circle')",
        ),
    ],
)
def test_a_key_the_settings_ignore_is_one_warning_naming_it(overrides, line):
    with pytest.warns(wmr_mj.WmrWarning) as record:
        wmr_mj.load_scenario("dry_circle", {**SHORT, **overrides})
    assert [str(w.message) for w in record] == [f"bundled:dry_circle: {line}"]


def test_keys_the_settings_use_warn_nothing():
    import warnings

    with warnings.catch_warnings():
        warnings.simplefilter("error", wmr_mj.WmrWarning)
        for name in wmr_mj.scenario.bundled_names():
            wmr_mj.load_scenario(name)
        wmr_mj.load_scenario(
            "dry_circle", {"plant.mujoco.tire": "magic_formula", "plant.mujoco.mf_C_x": 1.5}
        )
        wmr_mj.load_scenario("paper_ideal", {"plant.ideal.mu": 0.5})


def test_the_command_prints_the_warning_as_one_line(tmp_path, capsys):
    argv = ["run", "dry_circle", "--set", "duration=0.1", "--set", "eval_window=[0.0, 0.1]"]
    argv += ["--set", "plant.mujoco.tire_slip_stiffness=12", "--set", "plant.ideal.mu=0.5"]
    assert main([*argv, "--no-rrd", "--metrics", str(tmp_path / "m.json")]) == 0
    assert capsys.readouterr().err == (
        "wmr-mj: warning: bundled:dry_circle: ignored keys: plant.ideal.mu (unused with "
        "plant.kind = 'mujoco'); plant.mujoco.tire_slip_stiffness (unused with "
        "plant.mujoco.tire = 'coulomb')\n"
    )


@pytest.mark.slow
def test_a_sweep_warns_once_for_all_its_points(tmp_path, capsys):
    argv = ["sweep", "dry_circle", "--grid", "terrain.mu=0.5,0.9", "--controllers", "paper"]
    argv += ["--members", "1", "--json", str(tmp_path / "s.json"), "--set", "duration=0.1"]
    argv += ["--set", "eval_window=[0.0, 0.1]", "--set", "plant.mujoco.mf_C_x=1.5"]
    assert main(argv) == 0
    err = capsys.readouterr().err
    warned = [line for line in err.splitlines() if line.startswith("wmr-mj: warning: ")]
    assert warned == [
        "wmr-mj: warning: bundled:dry_circle: ignored key: plant.mujoco.mf_C_x (unused with "
        "plant.mujoco.tire = 'coulomb')"
    ], err
