"""One cell format for every report: digits, flags, integers and missing values."""

from __future__ import annotations

import math

from wmr_mj.experiments.cells import VALUE_DIGITS, cell, estimate, interval


def test_a_cell_says_what_a_value_is():
    assert cell(0.123456) == "0.123" and cell(0.123456, VALUE_DIGITS) == "0.1235"
    assert cell(1234) == "1234"  # an integer whole, never 1.23e+03
    assert (cell(True), cell(False)) == ("yes", "no")
    assert cell(None) == cell(math.nan) == cell(math.inf) == "-"
    assert cell("3/8") == "3/8"


def test_an_estimate_shows_its_interval_only_when_it_has_one():
    assert estimate(0.5, (0.25, 0.75)) == "0.5 [0.25, 0.75]" == f"0.5 {interval((0.25, 0.75))}"
    assert estimate(0.5, (None, None)) == estimate(0.5, (math.nan, 0.7)) == "0.5"
    assert estimate("0/3", [0.0, 0.708]) == "0/3 [0, 0.708]"
