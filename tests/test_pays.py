"""Where it pays: bins, binned paired differences and the 2-D map against hand-worked values."""

from __future__ import annotations

import math

import numpy as np
import pytest

from wmr_mj.experiments import statistics
from wmr_mj.experiments.pays import along, bin_members, effects, grid, varied_keys


def _members(rms, draws):
    return [
        {"rms_position_error_m": r, "diverged": False, "draw": d}
        for r, d in zip(rms, draws, strict=True)
    ]


DRAWS = [
    {"mu": 0.1, "v": 1.0, "tire": "fiala", "fixed": 3},
    {"mu": 0.2, "v": 2.0, "tire": "mf", "fixed": 3},
    {"mu": 0.3, "v": 1.0, "tire": "fiala", "fixed": 3},
    {"mu": 0.4, "v": 2.0, "tire": "mf", "fixed": 3},
    {"mu": 0.5, "v": 1.0, "tire": "fiala", "fixed": 3},
    {"mu": 0.6, "v": 2.0, "tire": "mf", "fixed": 3},
    {"mu": 0.7, "v": 1.0, "tire": "fiala", "fixed": 3},
    {"mu": 0.8, "v": 2.0, "tire": "mf", "fixed": 3},
]
A = [1.0, 1.2, 0.9, 1.0, 0.5, 0.45, 0.3, 0.31]
B = [0.5, 0.6, 0.5, 0.6, 0.5, 0.5, 0.5, 0.5]  # A - B = .5 .6 .4 .4 0 -.05 -.2 -.19


def test_bins_of_equal_count_in_order_ties_together_and_one_a_value():
    assert bin_members([0.4, 0.1, 0.3, 0.2], 2) == [("0.1..0.2", [1, 3]), ("0.3..0.4", [2, 0])]
    # the tie at 0.3 across the first cut stays in the first bin
    assert [idx for _, idx in bin_members([0.1, 0.3, 0.3, 0.9], 2)] == [[0, 1, 2], [3]]
    assert bin_members([2, 1, 2, 1, 1], 4) == [("1", [1, 3, 4]), ("2", [0, 2])]
    assert bin_members(["mf", "fiala", "mf"], 4) == [("mf", [0, 2]), ("fiala", [1])]


def test_varied_keys_leave_out_the_constant_ones():
    assert varied_keys(_members(A, DRAWS)) == ["mu", "v", "tire"]


def test_along_a_key_against_hand_worked_differences():
    bins = along(_members(A, DRAWS), _members(B, DRAWS), "mu", "rms_position_error_m", bins=2)
    assert [b["bin"] for b in bins] == ["0.1..0.4", "0.5..0.8"]
    assert bins[0]["mean_diff"] == pytest.approx((0.5 + 0.6 + 0.4 + 0.4) / 4)
    assert bins[1]["mean_diff"] == pytest.approx((0.0 - 0.05 - 0.2 - 0.19) / 4)
    assert [b["n"] for b in bins] == [4, 4]
    assert bins[0]["holds_zero"] is False  # every difference > 0
    lo, hi = statistics.mean_interval(np.array(A[4:]) - np.array(B[4:]))
    assert bins[1]["ci95"] == [lo, hi]
    assert bins[1]["holds_zero"] == (lo <= 0.0 <= hi)


def test_the_map_cells_against_hand_worked_differences():
    g = grid(_members(A, DRAWS), _members(B, DRAWS), ("mu", "v"), "rms_position_error_m", 2)
    assert g["rows"] == ["0.1..0.4", "0.5..0.8"] and g["cols"] == ["1", "2"]
    # low mu and v 1: draws 0, 2 (.5, .4); low mu, v 2: 1, 3 (.6, .4); high mu, v 1: 4, 6
    expected = [[0.45, 0.5], [(0.0 - 0.2) / 2, (-0.05 - 0.19) / 2]]
    for row, want in zip(g["cells"], expected, strict=True):
        assert [c["mean_diff"] for c in row] == pytest.approx(want)
        assert [c["n"] for c in row] == [2, 2]


def test_an_empty_cell_has_no_draws_and_no_value():
    draws = [{"a": float(i), "b": float(i)} for i in range(6)]  # a and b rise together
    g = grid(
        _members([1.0] * 6, draws),
        _members([0.5] * 6, draws),
        ("a", "b"),
        "rms_position_error_m",
        3,
    )
    corner = g["cells"][0][2]
    assert corner["n"] == 0 and math.isnan(corner["mean_diff"]) and corner["holds_zero"]


def test_effects_pair_every_controller_with_the_baseline():
    entry = {
        "paper": {"members": _members(A, DRAWS)},
        "uncompensated": {"members": _members(B, DRAWS)},
    }
    data = effects(entry, "uncompensated", "rms_position_error_m", ("mu", "tire"))
    assert list(data["along"]) == ["paper"] and set(data["along"]["paper"]) == {"mu", "v", "tire"}
    assert data["map"]["paper"]["cols"] == ["fiala", "mf"]
