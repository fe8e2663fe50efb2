"""Actions of the Gymnasium environments: NaN and inf refused by name, [-1, 1] clipped."""

from __future__ import annotations

import math

import numpy as np
import pytest

gym = pytest.importorskip("gymnasium")

import wmr_mj.envs  # noqa: E402, F401
from wmr_mj.envs import ENV_ID  # noqa: E402
from wmr_mj.errors import InputError  # noqa: E402

SHORT = {"duration": 0.01, "eval_window": [0.0, 0.01]}  # 5 steps of 2 ms


def _single():
    env = gym.make(ENV_ID, scenario="dry_circle", overrides=SHORT)
    env.reset(seed=3)
    return env


@pytest.mark.parametrize("bad", [math.nan, math.inf, -math.inf])
def test_a_non_finite_action_is_refused_and_changes_nothing(bad):
    env, fresh = _single(), _single()
    with pytest.raises(InputError) as info:
        env.step(np.array([0.2, bad]))
    text = str(info.value)
    assert text.startswith("Track-v0: step: action: expected finite numbers"), text
    assert f"[0.2, {bad}]" in text and "\n" not in text
    # Refused before anything ran: the next step is the first step of a fresh episode.
    a = np.array([0.3, -0.1])
    for got, want in zip(env.step(a)[:2], fresh.step(a)[:2], strict=True):
        assert np.array_equal(got, want)


def test_an_action_outside_its_box_is_clipped():
    env, clipped = _single(), _single()
    obs, reward, *_ = env.step(np.array([7.0, -3.0]))
    obs_c, reward_c, *_ = clipped.step(np.array([1.0, -1.0]))
    assert np.array_equal(obs, obs_c) and reward == reward_c
    assert obs[-2:].tolist() == [1.0, -1.0]  # the previous action, as applied


def test_a_malformed_action_is_one_line():
    env = _single()
    with pytest.raises(InputError, match=r"^Track-v0: step: action: expected \(2,\) numbers"):
        env.step(np.zeros(3))


def test_the_vector_env_names_the_sub_environments_with_non_finite_actions():
    vec = gym.make_vec(
        ENV_ID, num_envs=4, vectorization_mode="vector_entry_point", scenario="dry_circle",
        overrides=SHORT,
    )  # fmt: skip
    vec.reset(seed=0)
    actions = np.zeros((4, 2))
    actions[1, 0], actions[3, 1] = math.nan, math.inf
    with pytest.raises(InputError) as info:
        vec.step(actions)
    text = str(info.value)
    assert text.startswith("Track-v0: step: actions of sub-environments [1, 3]: expected finite"), (
        text
    )
    assert "[[nan, 0.0], [0.0, inf]]" in text
    # A sub-environment the step resets ignores its action, NaN included (Gymnasium's autoreset).
    done = np.zeros(4, dtype=bool)
    while not done.all():
        _, _, term, trunc, _ = vec.step(np.zeros((4, 2)))
        done |= term | trunc
    assert (term | trunc).all()
    obs, reward, *_ = vec.step(np.full((4, 2), math.nan))
    assert np.isfinite(obs).all() and (reward == 0).all()
    vec.close()
