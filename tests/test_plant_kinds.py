"""The plant registry (plants/kinds.py): each kind's table, batching, builders and settling."""

from __future__ import annotations

import pytest

import wmr_mj
from wmr_mj.errors import InputError, WmrError
from wmr_mj.plants import (
    PLANTS,
    build_batch,
    build_plant,
    plant_kind,
    register_plant,
    structure_key,
)
from wmr_mj.plants.ideal import BatchIdealPlant, IdealPlant, IdealPlantParams
from wmr_mj.plants.mujoco import BatchMujocoPlant, MujocoParams, MujocoPlant


def test_the_kinds_and_their_tables() -> None:
    assert list(PLANTS) == ["mujoco", "ideal"]
    assert plant_kind("mujoco").params_cls() is MujocoParams
    assert plant_kind("ideal").params_cls() is IdealPlantParams
    with pytest.raises(
        WmrError, match="unknown plant kind 'gazebo'; expected one of: mujoco, ideal"
    ):
        plant_kind("gazebo")
    with pytest.raises(ValueError, match="registered twice"):
        register_plant(PLANTS["ideal"])


def test_a_scenario_loads_its_kinds_table_and_no_other_kind() -> None:
    s = wmr_mj.load_scenario("paper_ideal")
    assert isinstance(s.plant.ideal, IdealPlantParams) and s.plant.mujoco is None
    with pytest.raises(InputError, match=r"plant\.kind: expected one of: mujoco, ideal, got 'x'"):
        wmr_mj.load_scenario("paper_ideal", {"plant.kind": "x"})


def test_each_kind_builds_its_plants_and_keys_its_batches() -> None:
    ideal = wmr_mj.load_scenario("paper_ideal", {"duration": 0.1, "eval_window": [0.0, 0.1]})
    mj = wmr_mj.load_scenario(
        "dry_circle", {"duration": 0.1, "eval_window": [0.0, 0.1], "plant.mujoco.tire": "fiala"}
    )
    assert structure_key(ideal)[0] == "ideal" and structure_key(ideal)[-1] is None
    assert structure_key(mj)[0] == "mujoco" and structure_key(mj)[-1] == "fiala"
    assert plant_kind("ideal").settle_time(ideal) == 0.0
    assert plant_kind("mujoco").settle_time(mj) == mj.plant.mujoco.settle_time > 0.0
    assert type(build_plant(ideal)) is IdealPlant
    assert type(build_batch([ideal, ideal])) is BatchIdealPlant
    assert type(build_plant(mj)) is MujocoPlant
    assert type(build_batch([mj])) is BatchMujocoPlant
    with pytest.raises(WmrError, match="different structures"):
        build_batch([ideal, mj])
