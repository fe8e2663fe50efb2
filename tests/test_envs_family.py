"""The Gymnasium environment on a family: resets take training draws, a member its draw."""

from __future__ import annotations

import numpy as np
import pytest

gym = pytest.importorskip("gymnasium")

import wmr_mj.envs  # noqa: E402, F401  (registers the env)
from wmr_mj.errors import InputError  # noqa: E402
from wmr_mj.experiments.family import load_family  # noqa: E402
from wmr_mj.experiments.training import TUNING_OFFSET  # noqa: E402

SHORT = {"duration": 0.1, "eval_window": [0.0, 0.1]}


def test_resets_take_the_next_training_draws_and_a_member_its_draw():
    env = gym.make("wmr_mj/Track-v0", family="wet_eights", overrides=SHORT)
    family = load_family("wet_eights", SHORT)
    seen = [env.reset(seed=s)[1]["member"] for s in (0, 0, 5)]
    assert seen == [TUNING_OFFSET, TUNING_OFFSET + 1, TUNING_OFFSET + 2]
    _, info = env.reset(options={"member": 3})
    assert info["member"] == 3
    assert info["mu_L"] == pytest.approx(family.draw(3).scenario.terrain.mu)
    env.close()


def test_the_vector_env_draws_like_single_envs_in_slot_order():
    vec = gym.make_vec(
        "wmr_mj/Track-v0", num_envs=3, vectorization_mode="vector_entry_point",
        family="wet_eights", overrides=SHORT,
    )  # fmt: skip
    _, info = vec.reset(seed=0)
    assert info["member"].tolist() == [TUNING_OFFSET + j for j in range(3)]
    single = gym.make("wmr_mj/Track-v0", family="wet_eights", overrides=SHORT)
    obs1, _ = single.reset(options={"member": TUNING_OFFSET + 1})
    obs, _ = vec.reset(options={"member": [0, TUNING_OFFSET + 1, 2]})
    np.testing.assert_array_equal(obs[1], obs1)
    vec.close()
    single.close()


def test_a_family_with_a_scenario_or_members_is_refused():
    with pytest.raises(InputError, match="scenario and family"):
        gym.make("wmr_mj/Track-v0", scenario="wet_patch", family="wet_eights")
    with pytest.raises(InputError, match="members"):
        gym.make("wmr_mj/Track-v0", family="wet_eights", members=(0, 4))
