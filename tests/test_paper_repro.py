"""Section 5 reproduced on the ideal model: convergence, the observer's benefit, the outputs."""

from __future__ import annotations

import json
import sys
from pathlib import Path

import numpy as np
import pytest

import wmr_mj
from wmr_mj.experiments.paper_repro import reproduce


@pytest.fixture(scope="module")
def repro(tmp_path_factory: pytest.TempPathFactory) -> tuple[dict, Path]:
    out = tmp_path_factory.mktemp("paper")
    return reproduce(out), out


def _traces(out: Path) -> dict[str, dict[str, np.ndarray]]:
    data = np.load(out / "paper_repro_traces.npz")
    runs: dict[str, dict[str, np.ndarray]] = {}
    for key in data.files:
        name, channel = key.split("/", 1)
        runs.setdefault(name, {})[channel] = data[key]
    return runs


def _error(tr: dict[str, np.ndarray]) -> np.ndarray:
    return np.hypot(tr["x_r"] - tr["x"], tr["y_r"] - tr["y"])


@pytest.mark.xdist_group("paper_repro")
@pytest.mark.slow
def test_position_error_falls_under_a_centimetre_within_three_seconds(repro) -> None:
    # The paper's claim on its own setup (1.17 m initial offset, 4 m/s, 3 rad/s): the error
    # stays under 1 cm from 3 s on. The floor left at 10 s (~4 mm) is the lateral skid of our
    # slip profile, which (15) cannot reject (it is unmatched: it enters e_y directly).
    summary, out = repro
    tr = _traces(out)["paper"]
    e = _error(tr)
    assert e[0] > 1.0
    late = tr["t"] >= 3.0
    assert np.max(e[late]) < 0.01, np.max(e[late])
    assert summary["runs"]["paper"]["settling_time_s"] < 3.0
    assert not summary["runs"]["paper"]["diverged"]
    # the unconstrained law: nothing saturates at the stated 100 N m limit
    assert summary["runs"]["paper"]["saturation_fraction"] == 0.0
    assert summary["runs"]["paper"]["peak_torque_Nm"]["tau_R"] < 100.0


@pytest.mark.xdist_group("paper_repro")
@pytest.mark.slow
def test_without_the_observer_the_error_is_clearly_worse_at_three_seconds(repro) -> None:
    # Measured ratio ~7.5; "clearly worse" asserted as at least 3x, and still above 1 cm.
    summary, _ = repro
    runs = summary["runs"]
    with_dob = runs["paper"]["position_error"]["3s"]["position_error_m"]
    without = runs["no_dob"]["position_error"]["3s"]["position_error_m"]
    assert without > 3.0 * with_dob, (with_dob, without)
    assert without > 0.01
    assert runs["no_dob"]["rms_position_error_m"] > 2.0 * runs["paper"]["rms_position_error_m"]


@pytest.mark.xdist_group("paper_repro")
@pytest.mark.slow
def test_slip_estimate_is_exact_on_the_ideal_model(repro) -> None:
    # The robust estimator reads exact pose rates and encoders: rounding only.
    summary, _ = repro
    assert summary["runs"]["paper"]["slip_estimate_rms_error"] < 1e-12


@pytest.mark.xdist_group("paper_repro")
@pytest.mark.slow
def test_observer_tracks_the_lumped_disturbance(repro) -> None:
    # Against the 21 ms average of the true period-mean d (the literal sgn's per-period flip
    # removed, see paper_repro), the observer's RMS error over 3-10 s is a few percent of the
    # disturbance it cancels (|d_v| ~ 3 N, |d_omega| ~ 4 N m).
    summary, _ = repro
    obs = summary["observer_error"]
    assert obs["rms_d_v_smoothed"] < 0.05 * abs(obs["mean_d_v_true"])
    assert obs["rms_d_omega_smoothed"] < 0.05 * abs(obs["mean_d_omega_true"])


@pytest.mark.xdist_group("paper_repro")
@pytest.mark.slow
def test_summary_json_and_figures_are_written(repro) -> None:
    summary, out = repro
    on_disk = json.loads((out / "paper_repro.json").read_text())
    assert on_disk["runs"]["paper"]["position_error"]["3s"]["position_error_m"] == pytest.approx(
        summary["runs"]["paper"]["position_error"]["3s"]["position_error_m"]
    )
    for name in ("paper", "no_dob"):
        assert set(on_disk["runs"][name]["position_error"]) == {"1s", "3s", "10s"}
        assert on_disk["runs"][name]["peak_torque_Nm"]["tau_L"] > 0
    assert on_disk["compute_time_s"]["paper_10s_run_wall"] > 0
    from wmr_mj.cli.paper import summary_table

    text = summary_table(summary, out)  # what wmr-mj paper prints
    lines = text.splitlines()
    assert len(lines) == 2 + len(summary["runs"]) + 2
    errors = summary["runs"]["no_dob"]["position_error"]
    row = next(line.split() for line in lines if line.startswith("no_dob "))
    assert row[1:4] == [f"{errors[k]['position_error_m']:.3g}" for k in ("1s", "3s", "10s")]
    assert lines[-1].startswith(f"written in {out}: paper_repro.json, paper_repro_traces.npz")
    pytest.importorskip("matplotlib")
    assert on_disk["figures"] == "written"
    for png in ("fig1_trajectory.png", "fig2_torques_velocities.png", "fig3_errors_slip.png",
                "fig4_observer.png"):  # fmt: skip
        path = out / png
        assert path.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
        assert path.stat().st_size < 300_000


@pytest.mark.slow
def test_without_matplotlib_the_data_is_written_and_the_summary_says_so(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    monkeypatch.setitem(sys.modules, "matplotlib", None)  # import matplotlib -> ImportError
    summary = reproduce(tmp_path)
    assert summary["figures"].startswith("skipped")
    assert (tmp_path / "paper_repro.json").is_file()
    assert (tmp_path / "paper_repro_traces.npz").is_file()
    assert not list(tmp_path.glob("*.png"))


def test_a_shortened_reproduction_writes_every_file(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    # The fast tier's reproduction: the same code on 0.1 s runs (the claims need the full 10 s),
    # without the figures (matplotlib takes seconds; the full run draws them).
    import wmr_mj.scenario

    monkeypatch.setitem(sys.modules, "matplotlib", None)  # import matplotlib -> ImportError

    full = wmr_mj.scenario.load_scenario
    monkeypatch.setattr(
        wmr_mj.scenario,
        "load_scenario",
        lambda name: full(name, {"duration": 0.1, "eval_window": [0.0, 0.1]}),
    )
    summary = reproduce(tmp_path)
    on_disk = json.loads((tmp_path / "paper_repro.json").read_text())
    assert set(on_disk["runs"]) == {"paper", "no_dob", "uncompensated"}
    assert on_disk["runs"]["paper"]["peak_torque_Nm"]["tau_L"] > 0
    assert set(_traces(tmp_path)) == {"paper", "no_dob", "uncompensated"}
    periods = round(0.1 / full("paper_ideal").plant.control_dt)
    assert len(_traces(tmp_path)["paper"]["t"]) == periods
    assert summary["figures"].startswith("skipped")
    written = summary["files"]
    assert (tmp_path / "paper_repro_traces.npz").is_file() and "paper_repro.json" in written
    for name in written:
        assert (tmp_path / name).is_file()


def test_scenario_is_the_papers_setup() -> None:
    s = wmr_mj.load_scenario("paper_ideal")
    p = s.controller.params["paper"]
    assert (p.kx, p.ky, p.k1, p.k2, p.gamma, p.l1, p.l2) == (5, 5, 5, 5, 0.5, 30, 30)
    assert (s.robot.r, s.robot.b, s.robot.m, s.robot.I) == (0.2, 0.45, 5.0, 4.0)
    assert (s.initial.x, s.initial.y, s.initial.theta) == (3.0, 0.4, 0.4)
    ref = s.reference
    assert (ref.x0, ref.y0, ref.theta0 / np.pi, ref.v, ref.omega) == pytest.approx(
        (2.0, 1.0, 0.2, 4.0, 3.0)
    )
    assert s.plant.kind == "ideal" and s.plant.ideal.disturbance == "paper"
    # the comparison runs share the gains; only the observer switch differs
    q = s.controller.params["no_dob"]
    assert (q.kx, q.k1, q.k2, q.switching) == (p.kx, p.k1, p.k2, p.switching)
    assert p.use_observer and not q.use_observer
