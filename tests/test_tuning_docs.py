"""The equal-budget study's files in ``docs/tuning/``: training variants and overlays load."""

from __future__ import annotations

from pathlib import Path

import pytest

import wmr_mj
from wmr_mj.cli.overrides import params_overlay

TUNING = Path(__file__).resolve().parents[1] / "docs" / "tuning"
VARIANTS = sorted((TUNING / "family").glob("*.toml"))
OVERLAYS = sorted(TUNING.glob("*.toml"))


def test_there_are_variants_and_overlays() -> None:
    assert len(VARIANTS) >= 3
    assert {p.stem for p in OVERLAYS} >= {"paper", "paper_tc", "uncompensated", "no_dob"}


@pytest.mark.parametrize("path", VARIANTS, ids=lambda p: p.stem)
def test_training_variant_loads_and_is_in_no_suite(path: Path) -> None:
    scenario = wmr_mj.load_scenario(path)
    assert scenario.name == path.stem
    suites = (Path(wmr_mj.__file__).parent / "suites.toml").read_text()
    assert f'"{path.stem}"' not in suites


@pytest.mark.parametrize("path", OVERLAYS, ids=lambda p: p.stem)
def test_overlay_applies_to_its_controller(path: Path) -> None:
    keys = params_overlay(str(path))
    assert keys and all(k.startswith(f"controller.{path.stem}.") for k in keys)
    scenario = wmr_mj.load_scenario("wet_patch", keys)
    params = scenario.controller.params[path.stem]
    for key, value in keys.items():
        assert getattr(params, key.rsplit(".", 1)[1]) == value
