"""The test tiers of tests/conftest.py, on made-up tests: what plain pytest and --full select."""

from __future__ import annotations

from pathlib import Path

import pytest

CONFTEST = (Path(__file__).with_name("conftest.py")).read_text(encoding="utf-8")

TESTS = """
import pytest

def test_fast(): pass

@pytest.mark.slow
def test_slow(): pass

@pytest.mark.gui
def test_gui(): pass

@pytest.mark.cluster
def test_cluster(): pass

@pytest.mark.parametrize("n", [1, pytest.param(2, marks=pytest.mark.slow)])
def test_variants(n): pass
"""


@pytest.fixture
def suite(pytester: pytest.Pytester) -> pytest.Pytester:
    pytester.makeconftest(CONFTEST.replace('pytest_plugins = ("pytester",)', ""))
    pytester.makeini(
        "[pytest]\ntestpaths = tests\nmarkers =\n    slow: s\n    gui: g\n    cluster: c\n"
    )
    (pytester.path / "tests").mkdir()
    (pytester.path / "tests" / "test_made_up.py").write_text(TESTS)
    return pytester


def _ran(result: pytest.RunResult) -> list[str]:
    return sorted(
        line.split("::")[1].split(" ")[0] for line in result.outlines if " PASSED" in line
    )


def test_plain_pytest_runs_the_fast_tier_only(suite):
    result = suite.runpytest("-v", "-p", "no:xdist")
    assert _ran(result) == ["test_fast", "test_variants[1]"]
    result.assert_outcomes(passed=2, deselected=4)
    assert any(line.startswith("tier: fast") for line in result.outlines)


@pytest.mark.parametrize(
    "args",
    [
        ["--full"],
        pytest.param(["tests/test_made_up.py"], marks=pytest.mark.slow),
        pytest.param(["-m", "slow or not slow"], marks=pytest.mark.slow),
    ],
    ids=["--full", "a file named", "-m"],
)
def test_full_a_named_file_or_a_marker_expression_lift_the_tiers(suite, args):
    result = suite.runpytest("-v", "-p", "no:xdist", *args)
    result.assert_outcomes(passed=6)


@pytest.mark.slow
def test_a_marker_expression_selects_by_itself(suite):
    result = suite.runpytest("-v", "-p", "no:xdist", "-m", "slow")
    assert _ran(result) == ["test_slow", "test_variants[2]"]
