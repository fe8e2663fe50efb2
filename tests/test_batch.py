"""A member gives the same numbers alone and in any batch, at any position; batches stop alone.

The bound is zero: traces and metrics are compared bit for bit (``wall_time_s`` aside). The
laws run on floats for a batch of one and on arrays otherwise, and ``wmr_mj.ops`` uses only
functions whose float and array forms agree bit for bit (``tests/test_ops.py``).
"""

from __future__ import annotations

import dataclasses
import re
import warnings

import numpy as np
import pytest

import wmr_mj
from wmr_mj.scenario import bundled_names
from wmr_mj.sim import CHANNELS, INTERNAL_CHANNELS

CONTROLLERS = list(wmr_mj.controllers())
TRUTH_AND_COMMANDS = [c for c in CHANNELS if c not in INTERNAL_CHANNELS]
# 0.6 s (300-600 control periods) covers the start of every scenario, its transients, the
# sensors' latency and hold, and the slip estimator and traction guard switching on; the full
# runs are compared in the tests below on the scenarios whose later parts differ (patches,
# divergence). Every bundled scenario x every controller, alone and in one mixed batch.
SHORT = {"duration": 0.6, "eval_window": [0.0, 0.6]}


def _with_controller(s: wmr_mj.Scenario, name: str) -> wmr_mj.Scenario:
    return dataclasses.replace(s, controller=dataclasses.replace(s.controller, kind=name))


def assert_same_run(a: wmr_mj.Run, b: wmr_mj.Run, label: str) -> None:
    assert a.diverged_reason == b.diverged_reason, label
    for c in CHANNELS:
        assert a.trace[c].shape == b.trace[c].shape, f"{label}: {c} length"
        assert np.array_equal(a.trace[c], b.trace[c], equal_nan=True), f"{label}: {c}"
    for key, value in a.metrics.items():
        if key != "wall_time_s":
            assert np.array_equal(value, b.metrics[key], equal_nan=True), f"{label}: {key}"


@pytest.fixture(scope="module")
def members() -> list[tuple[str, str, wmr_mj.Scenario]]:
    out = []
    for name in bundled_names():
        s = wmr_mj.load_scenario(name, SHORT)
        out += [(name, c, _with_controller(s, c)) for c in CONTROLLERS]
    return out


@pytest.mark.xdist_group("batch")
@pytest.mark.slow
def test_every_scenario_and_controller_alone_equals_it_in_a_mixed_batch(members) -> None:
    # The mixed batch holds every (scenario, controller) pair: MuJoCo and ideal plants,
    # Coulomb and tyre contact, noisy and ideal sensors; each controller's members run on
    # arrays there and on floats alone.
    batch = wmr_mj.simulate_batch([s for _, _, s in members][::-1])[::-1]  # other positions
    for (name, ctrl, _), a, b in zip(members, alone_runs(members), batch, strict=True):
        assert_same_run(a, b, f"{name}/{ctrl}")


@pytest.mark.xdist_group("batch")
@pytest.mark.slow
def test_every_scenario_and_controller_runs_without_nan(members) -> None:
    for (scenario, controller, s), run in zip(members, alone_runs(members), strict=True):
        label = f"{scenario}/{controller}"
        n = len(run.trace["t"])
        assert all(len(a) == n for a in run.trace.values()), label
        assert set(run.trace) == set(CHANNELS)
        assert set(run.metrics) == set(wmr_mj.metrics.METRIC_NAMES)
        assert not run.metrics["diverged"], f"{label}: {run.diverged_reason}"
        assert n == round(0.6 / s.plant.control_dt), label
        for c in TRUTH_AND_COMMANDS:
            assert np.all(np.isfinite(run.trace[c])), f"{label}: NaN in {c}"
        # A controller that reports an internal reports it at every sample.
        for c in INTERNAL_CHANNELS:
            a = run.trace[c]
            assert np.all(np.isfinite(a)) or np.all(np.isnan(a)), f"{label}: {c} partly NaN"


def test_every_scenario_and_every_controller_starts_in_one_batch() -> None:
    # The fast tier's pass over them all: each bundled scenario with its own controller and
    # each controller on dry_circle, 0.05 s (25-50 periods), in one mixed batch.
    quick = {"duration": 0.05, "eval_window": [0.0, 0.05]}
    scenarios = [wmr_mj.load_scenario(name, quick) for name in bundled_names()]
    dry = wmr_mj.load_scenario("dry_circle", quick)
    scenarios += [_with_controller(dry, c) for c in CONTROLLERS]
    for s, run in zip(scenarios, wmr_mj.simulate_batch(scenarios), strict=True):
        label = f"{s.name}/{run.controller}"
        assert run.controller == s.controller.kind, label
        assert len(run.trace["t"]) == round(0.05 / s.plant.control_dt), label
        assert not run.metrics["diverged"], f"{label}: {run.diverged_reason}"
        for c in TRUTH_AND_COMMANDS:
            assert np.all(np.isfinite(run.trace[c])), f"{label}: NaN in {c}"


_ALONE: dict[int, list[wmr_mj.Run]] = {}


def alone_runs(members) -> list[wmr_mj.Run]:
    """Each member run on its own (once for the module: two tests read them)."""
    key = id(members)
    if key not in _ALONE:
        _ALONE[key] = [wmr_mj.simulate(s) for _, _, s in members]
    return _ALONE[key]


@pytest.mark.parametrize(
    "size", [3, pytest.param(8, marks=pytest.mark.slow), pytest.param(64, marks=pytest.mark.slow)]
)
def test_same_member_at_every_batch_size_and_position(size: int) -> None:
    # noisy_circle: every sensor effect (noise, 100 Hz hold, 10 ms latency, encoders) and
    # paper_tc; 0.4 s (200 periods) covers them all and keeps 64 members quick.
    base = wmr_mj.load_scenario("noisy_circle", {"duration": 0.4, "eval_window": [0.0, 0.4]})
    target = _with_controller(base, "paper_tc")
    alone = wmr_mj.simulate(target)
    others = [
        dataclasses.replace(base, seed=100 + k, initial=dataclasses.replace(base.initial, y=-0.1))
        for k in range(size - 1)
    ]
    for pos in sorted({0, size // 2, size - 1}):
        batch = [*others[:pos], target, *others[pos:]]
        runs = wmr_mj.simulate_batch(batch)
        assert_same_run(alone, runs[pos], f"size {size}, position {pos}")


@pytest.mark.slow
def test_full_length_runs_with_patches_and_a_divergence_match_alone() -> None:
    # wet_patch to 6 s: the patch crossing, saturation and kanayama_pi's loss of the path,
    # which a 0.5 m bound turns into a divergence at 4.7 s that must stop that member only
    # (the paper's controllers stay within 0.39 m).
    s = wmr_mj.load_scenario(
        "wet_patch", {"duration": 6.0, "eval_window": [0.0, 6.0], "divergence_error": 0.5}
    )
    batch = [_with_controller(s, c) for c in ("kanayama_pi", "paper_tc", "paper", "kanayama_pi")]
    runs = wmr_mj.simulate_batch(batch)
    assert runs[0].metrics["diverged"] and runs[3].metrics["diverged"]
    assert not runs[1].metrics["diverged"]
    assert len(runs[0].trace["t"]) < len(runs[1].trace["t"]) == round(6.0 / s.plant.control_dt)
    for member, run in zip(batch, runs, strict=True):
        assert_same_run(wmr_mj.simulate(member), run, member.controller.kind)


@pytest.mark.slow
@pytest.mark.parametrize("name", ["wet_patch_fiala", "wet_patch_mf"])
def test_a_lone_tire_run_across_a_patch_matches_it_in_a_batch(name: str) -> None:
    # 6 s: onto the wet patch (from 2.1 s), the wheels spinning and the patches sliding past
    # the law's peak (the hold), and off it again; alone the tyre laws run on floats.
    s = wmr_mj.load_scenario(name, {"duration": 6.0, "eval_window": [0.0, 6.0]})
    batch = [_with_controller(s, c) for c in ("uncompensated", "paper_tc")]
    runs = wmr_mj.simulate_batch(batch)
    for member, run in zip(batch, runs, strict=True):
        alone = wmr_mj.simulate(member)
        assert_same_run(alone, run, f"{name}/{member.controller.kind}")
        mu = alone.trace["mu_L"]
        assert mu.min() < mu[0] and mu[-1] == mu[0]  # crossed the patch
        assert np.abs(alone.trace["slip_L"]).max() > 0.5  # spun: the patch slid


def test_batch_keeps_order_and_groups_by_structure() -> None:
    dry = wmr_mj.load_scenario("dry_circle", SHORT)
    ideal = wmr_mj.load_scenario("paper_ideal", SHORT)
    fast = dataclasses.replace(dry, plant=dataclasses.replace(dry.plant, control_dt=0.001))
    runs = wmr_mj.simulate_batch([dry, ideal, fast, dry])
    assert [r.scenario for r in runs] == [dry, ideal, fast, dry]
    assert len(runs[2].trace["t"]) == 600 and len(runs[0].trace["t"]) == 300
    assert_same_run(runs[0], runs[3], "dry twice")


@pytest.mark.parametrize(
    ("call", "argument"),
    [
        (lambda: wmr_mj.simulate("dry_circle"), "scenario"),  # type: ignore[arg-type]
        (lambda: wmr_mj.simulate_batch("dry_circle"), "scenarios"),  # type: ignore[arg-type]
        (lambda: wmr_mj.simulate_batch([1]), "scenarios[0]"),  # type: ignore[list-item]
        (
            lambda: wmr_mj.simulate(wmr_mj.load_scenario("dry_circle"), 3),  # type: ignore[arg-type]
            "controller",
        ),
    ],
)
def test_wrong_argument_types_name_the_argument(call, argument: str) -> None:
    with pytest.raises(TypeError, match=re.escape(f" {argument} must be")):
        call()


def test_empty_batch_gives_no_runs() -> None:
    assert wmr_mj.simulate_batch([]) == []


def test_one_controller_a_scenario_in_one_batch() -> None:
    s = wmr_mj.load_scenario("wet_patch", SHORT)
    names = ["paper", "uncompensated", "paper", "kanayama_pi"]
    batch = wmr_mj.simulate_batch([s] * len(names), names)
    assert [r.controller for r in batch] == names
    for name, run in zip(names, batch, strict=True):
        assert_same_run(wmr_mj.simulate(s, name), run, name)
    with pytest.raises(TypeError, match="one a scenario"):
        wmr_mj.simulate_batch([s, s], ["paper"])


def test_the_paper_family_runs_as_one_batched_controller(monkeypatch) -> None:
    # paper, paper_tc, uncompensated and no_dob share a factory, so one batch's members of
    # all four are one controller, kanayama_pi's member (between them) another; each member
    # on its own robot mass. wet_start spins the wheels from the start, so paper_tc's cap
    # engages alone (checked below): the batch's paper_tc members then match their lone
    # runs only where the family applies the cap to them and to no other member.
    from wmr_mj.control.traction import TractionGuard
    from wmr_mj.sim.closed_loop import Controllers

    cut = {"duration": 0.8, "eval_window": [0.0, 0.8]}
    names = ["paper_tc", "kanayama_pi", "paper", "no_dob", "paper_tc", "uncompensated"]
    masses = [4.5, 5.0, 5.5, 6.0, 5.2, 4.8]
    scenarios = [wmr_mj.load_scenario("wet_start", {**cut, "robot.m": m}) for m in masses]
    family = [i for i, name in enumerate(names) if name != "kanayama_pi"]
    controllers = Controllers(
        [scenarios[i] for i in family], [names[i] for i in family], scenarios[0].plant.control_dt
    )
    assert [idx for _, idx in controllers.subs] == [None]  # one controller for the five
    mixed = Controllers(scenarios, names, scenarios[0].plant.control_dt)
    assert [idx for _, idx in mixed.subs] == [slice(0, 1), slice(1, 2), slice(2, 6)]

    batch = wmr_mj.simulate_batch(scenarios, names)
    assert [r.controller for r in batch] == names
    capped = []
    limit = TractionGuard.limit

    def recording(self, wheel, tau):
        out = limit(self, wheel, tau)
        capped.append(bool(np.any(out != tau)))
        return out

    monkeypatch.setattr(TractionGuard, "limit", recording)
    for name, s, run in zip(names, scenarios, batch, strict=True):
        capped.clear()
        assert_same_run(wmr_mj.simulate(s, name), run, name)
        assert any(capped) == (name == "paper_tc"), name
    assert np.all(np.isnan(batch[3].trace["d_hat_v"]))
    assert np.all(np.isfinite(batch[2].trace["d_hat_v"]))


def test_an_observer_off_member_beside_observer_members_ignores_its_gains() -> None:
    # no_dob's observer gains are never checked (it does not run alone); beside paper's
    # members the family's observer runs for all, with gain 0 for no_dob: no overflow.
    s = wmr_mj.load_scenario(
        "wet_start",
        {"duration": 0.3, "eval_window": [0.0, 0.3], "controller.no_dob.l1": 1e7,
         "controller.no_dob.l2": 1e7},
    )  # fmt: skip
    with warnings.catch_warnings():
        warnings.simplefilter("error", RuntimeWarning)
        batch = wmr_mj.simulate_batch([s, s], ["paper", "no_dob"])
    for name, run in zip(["paper", "no_dob"], batch, strict=True):
        assert_same_run(wmr_mj.simulate(s, name), run, name)
