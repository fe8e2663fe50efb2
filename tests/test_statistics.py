"""Ensemble statistics against cases computed by hand."""

from __future__ import annotations

import math

import numpy as np
import pytest

from wmr_mj.experiments import statistics as st
from wmr_mj.experiments.results import compare_results


def test_summary_of_one_to_ten():
    s = st.summary(np.arange(1.0, 11.0))
    assert s["mean"] == 5.5 and s["median"] == 5.5 and s["n"] == 10
    assert s["p90"] == pytest.approx(9.1)  # linear interpolation between 9 and 10
    lo, hi = s["ci95"]
    assert lo < 5.5 < hi


def test_mean_interval_of_a_large_normal_sample_is_the_textbook_one():
    # For n = 400 the bootstrap interval of the mean is mean +- 1.96 sd / sqrt(n) to a few %.
    x = np.random.default_rng(3).normal(2.0, 0.5, 400)
    lo, hi = st.mean_interval(x)
    half = 1.96 * x.std(ddof=1) / math.sqrt(x.size)
    assert (hi - lo) / 2 == pytest.approx(half, rel=0.06)
    assert (lo + hi) / 2 == pytest.approx(x.mean(), abs=0.1 * half)


def test_one_command_one_answer():
    x = np.random.default_rng(1).lognormal(0, 1, 16)
    assert st.mean_interval(x) == st.mean_interval(x.copy())
    assert st.paired(x, x[::-1]) == st.paired(x, x[::-1])


def test_constant_sample_has_a_point_interval_and_one_value_none():
    assert st.mean_interval([0.2, 0.2, 0.2]) == (0.2, 0.2)
    lo, hi = st.mean_interval([0.2])
    assert math.isnan(lo) and math.isnan(hi)


def test_known_paired_difference():
    b = np.random.default_rng(2).uniform(0.1, 0.3, 12)
    p = st.paired(b + 0.01, b)  # every member exactly 1 cm worse
    assert p["mean_diff"] == pytest.approx(0.01)
    assert p["ci95"] == pytest.approx([0.01, 0.01])
    assert p["win_rate"] == 0.0
    # Differences 1..5: mean 3, the interval inside the sample's range and around 3.
    q = st.paired([2.0, 4.0, 6.0, 8.0, 10.0], [1.0, 2.0, 3.0, 4.0, 5.0])
    assert q["mean_diff"] == 3.0
    assert 1.0 <= q["ci95"][0] < 3.0 < q["ci95"][1] <= 5.0


def test_known_win_rate_with_ties_counting_half():
    p = st.paired([1.0, 2.0, 3.0, 4.0], [2.0, 2.0, 2.0, 2.0])
    assert p["win_rate"] == (1 + 0.5) / 4


def test_pairs_with_a_missing_value_are_left_out():
    p = st.paired([1.0, math.nan, 3.0], [2.0, 1.0, 1.0])
    assert p["n"] == 2 and p["mean_diff"] == 0.5 and p["win_rate"] == 0.5


def test_known_rate_intervals_clopper_pearson():
    none = st.rate([False] * 10)
    assert none["rate"] == 0 and none["ci95"][0] == 0
    assert none["ci95"][1] == pytest.approx(1 - 0.025 ** (1 / 10))  # 0.3085
    every = st.rate([True] * 10)
    assert every["ci95"] == pytest.approx([0.025 ** (1 / 10), 1.0])
    half = st.rate([True] * 5 + [False] * 5)
    assert half["rate"] == 0.5
    assert half["ci95"] == pytest.approx([0.1871, 0.8129], abs=1e-4)  # tables of the exact CI


def test_compare_results_follows_the_json_contract(metrics_row):
    _m = metrics_row
    a = [_m(0.10), _m(0.30, True), _m(0.20)]
    b = [_m(0.20), _m(0.20), _m(0.20)]
    out = compare_results({"s": {"A": a, "B": b}})
    entry = out["s"]["A"]
    assert entry["rms_position_error_m"] == 0.10  # the nominal member at the top
    assert [m["rms_position_error_m"] for m in entry["members"]] == [0.10, 0.30, 0.20]
    assert entry["summary"]["rms_position_error_m"]["mean"] == pytest.approx(0.2)
    assert entry["summary"]["diverged"]["rate"] == pytest.approx(1 / 3)
    pair = entry["paired"]["B"]["rms_position_error_m"]
    assert pair["mean_diff"] == pytest.approx(0.0, abs=1e-15)
    assert pair["win_rate"] == pytest.approx((1 + 0 + 0.5) / 3)
    assert out["s"]["B"]["paired"]["A"]["rms_position_error_m"]["win_rate"] == pytest.approx(
        1.5 / 3
    )
    assert set(entry["paired"]) == {"B"}
