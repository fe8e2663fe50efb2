"""ClosedLoop driven from outside, as the environments drive it: read, state, control, step."""

from __future__ import annotations

import numpy as np
import pytest

import wmr_mj
from wmr_mj.experiments.ensemble import member
from wmr_mj.sim import ClosedLoop


@pytest.mark.parametrize("size", [1, 2])
def test_state_and_step_from_outside_are_the_run(short, size: int) -> None:
    # noisy_circle: the sensors' generators must advance once a period, read or not
    base = short("noisy_circle", 0.1)
    scenarios = [member(base, k) for k in range(size)]
    runs = wmr_mj.simulate_batch(scenarios, controller="paper")
    loop = ClosedLoop(scenarios, ["paper"] * size, final=True, record=False)
    n = len(runs[0].trace["t"])
    for k in range(n):
        meas, ref = loop.read()
        tr, (e_x, _, e_theta) = loop.state(ref)
        for i, run in enumerate(runs):
            got = (np.atleast_1d(tr.x)[i], np.atleast_1d(e_x)[i], np.atleast_1d(e_theta)[i])
            want = (run.trace["x"][k], run.trace["e_x"][k], run.trace["e_theta"][k])
            assert got == want, f"member {i}, period {k}"
        tau_L, tau_R, internals = loop.control(meas, ref)
        assert loop.step(tau_L, tau_R, meas, ref, internals)
    # final: the state after the duration's last period is there, and nobody has ended
    _, ref = loop.read()
    assert ref.t == pytest.approx(n * base.plant.control_dt)
    assert loop.stops.any_active()
    with pytest.raises(ValueError, match="record=False"):
        loop.results()


def test_position_stops_a_member_at_once(short) -> None:
    scenarios = [member(short("dry_circle", 0.1), k) for k in range(2)]
    loop = ClosedLoop(scenarios, None, record=False)
    _, ref = loop.read()
    _, (e_x, e_y, _) = loop.state(ref)
    err = np.sqrt(e_x * e_x + e_y * e_y)
    err[1] = 1e3  # m, beyond any divergence_error
    assert loop.stops.position(0, 0.0, err)
    assert loop.stops.active.tolist() == [True, False]
    assert loop.stops.reasons[1] is not None and loop.stops.reasons[1].startswith("position error")


@pytest.mark.parametrize("name", ["icy_patch", "wet_patch_fiala", "wet_patch_mf"])
@pytest.mark.parametrize("size", [1, 3])
def test_the_traces_truth_a_block_at_a_time_is_the_truth_of_each_period(
    short, name: str, size: int
) -> None:
    # The trace takes the plant's truth a block of periods at a time, from inputs recorded
    # each period; the plant's truth() now gives it at once. Every field, bit for bit.
    scenarios = [member(short(name, 1.2), k) for k in range(size)]
    runs = wmr_mj.simulate_batch(scenarios, controller="paper")
    loop = ClosedLoop(scenarios, ["paper"] * size, record=False)
    n = len(runs[0].trace["t"])
    assert n > 512, "the run should span more than one block of a lone trace"
    for k in range(n):
        meas, ref = loop.read()
        tr, _ = loop.state(ref)
        for field in type(tr)._fields:
            got = np.atleast_1d(np.asarray(getattr(tr, field), dtype=float))
            want = np.array([run.trace[field][k] for run in runs])
            assert np.array_equal(got, want, equal_nan=True), f"{field} at period {k}"
            assert np.array_equal(np.signbit(got), np.signbit(want)), f"{field} at period {k}"
        tau_L, tau_R, internals = loop.control(meas, ref)
        loop.step(tau_L, tau_R, meas, ref, internals)


@pytest.mark.parametrize("name", ["dry_circle", "paper_ideal"])
def test_a_lone_plant_is_a_plant_of_one_on_floats(short, name: str) -> None:
    from wmr_mj.sim.plant import build_group

    s = short(name, 0.1)
    plant, dt = build_group([s]), s.plant.control_dt
    assert plant.size == 1
    plant.apply(1.0, 1.2)
    before = plant.measure()
    plant.advance(dt, False)  # a member left out of the period stays where it was
    assert plant.measure() == before and plant.physics_steps == 0
    plant.advance(dt, True)
    moved = plant.measure()
    assert isinstance(moved.x, float) and moved.psi_L != before.psi_L
    assert plant.physics_steps > 0 and plant.problems() == {}
    plant.apply(float("nan"), 0.0)
    plant.advance(dt, True)
    assert list(plant.problems()) == [0]
