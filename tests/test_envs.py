"""The Gymnasium environment: Gymnasium's own checker, members as `run --member K`."""

from __future__ import annotations

import numpy as np
import pytest

gym = pytest.importorskip("gymnasium")

from gymnasium.utils.env_checker import check_env  # noqa: E402

import wmr_mj  # noqa: E402
import wmr_mj.envs  # noqa: E402
from wmr_mj.control.policy_input import NAMES, SIZE  # noqa: E402
from wmr_mj.envs import ENV_ID, INFO_KEYS  # noqa: E402
from wmr_mj.experiments.ensemble import member  # noqa: E402

SHORT = {"duration": 0.2, "eval_window": [0.0, 0.2]}
POSE = ("x", "y", "theta", "v", "omega", "skid_u", "slip_L", "slip_R")

# Gymnasium's checker warns about every unbounded Box; ours are unbounded on purpose (docs/gym.md).
UNBOUNDED = "ignore:.*Box observation space m.* value is .*infinity"


@pytest.mark.filterwarnings(UNBOUNDED)
@pytest.mark.parametrize(
    "name",
    [
        "dry_circle",  # Coulomb contact
        pytest.param("wet_patch_fiala", marks=pytest.mark.slow),
        pytest.param("wet_patch_mf", marks=pytest.mark.slow),
        "paper_ideal",  # the ideal model
    ],
)
def test_check_env(name: str) -> None:
    env = gym.make(ENV_ID, scenario=name, overrides=SHORT)
    check_env(env.unwrapped, skip_render_check=True)
    env.close()


def test_spaces_and_info() -> None:
    env = gym.make(ENV_ID, scenario="wet_patch", overrides=SHORT)
    assert env.observation_space.shape == (SIZE,) == (len(NAMES),)
    assert env.action_space.shape == (2,)
    obs, info = env.reset(seed=1, options={"member": 2})
    assert info["member"] == 2.0 and set(INFO_KEYS) <= set(info)
    assert obs[NAMES.index("a_L")] == 0.0
    obs, reward, term, trunc, info = env.step(np.array([0.5, -0.25]))
    assert (obs[NAMES.index("a_L")], obs[NAMES.index("a_R")]) == (0.5, -0.25)
    assert info["tau_L"] == 0.5 * 3.0 and info["tau_R"] == -0.25 * 3.0
    e2 = info["e_x"] ** 2 + info["e_y"] ** 2
    expected = -(e2 + 0.1 * info["e_theta"] ** 2 + 0.001 * (0.5**2 + 0.25**2))
    assert reward == pytest.approx(expected, rel=1e-12)
    assert not term and not trunc
    env.close()


def _trace_of(scenario: str, k: int, controller: str, overrides: dict) -> dict:
    s = wmr_mj.load_scenario(scenario, overrides)
    return wmr_mj.simulate(member(s, k), controller=controller).trace


def _rollout(env, k: int, actions) -> dict[str, list[float]]:
    _, info = env.reset(options={"member": k})
    got = {c: [info[c]] for c in POSE}
    for a in actions:
        _, _, term, _, info = env.step(a)
        for c in POSE:
            got[c].append(info[c])
        assert not term
    return got


@pytest.mark.parametrize(
    "name", ["wet_patch", pytest.param("wet_patch_fiala", marks=pytest.mark.slow)]
)
def test_residual_with_zero_action_is_the_run(name: str) -> None:
    # The correction 0 leaves the paper controller's torques as they are: member K's
    # `wmr-mj run S --member K --controller paper` bit for bit.
    k = 3
    over = {"duration": 0.4, "eval_window": [0.0, 0.4]}
    trace = _trace_of(name, k, "paper", over)
    env = gym.make(ENV_ID, scenario=name, overrides=over, residual="paper")
    n = len(trace["t"])
    got = _rollout(env, k, [np.zeros(2)] * (n - 1))
    for c in POSE:
        np.testing.assert_array_equal(np.array(got[c]), trace[c], err_msg=c)


@pytest.mark.slow
def test_torques_as_actions_are_the_run() -> None:
    # A torque limit of 4 N m makes tau -> tau / 4 -> 4 a exact: the recorded torques of
    # member K's run, fed as actions, give its poses bit for bit.
    k = 5
    over = {"duration": 0.4, "eval_window": [0.0, 0.4], "robot.torque_limit": 4.0}
    trace = _trace_of("wet_patch", k, "paper", over)
    actions = np.stack([trace["tau_L"], trace["tau_R"]], axis=1)[:-1] / 4.0
    assert np.array_equal(actions * 4.0, np.stack([trace["tau_L"], trace["tau_R"]], 1)[:-1])
    env = gym.make(ENV_ID, scenario="wet_patch", overrides=over)
    got = _rollout(env, k, actions)
    for c in POSE:
        np.testing.assert_array_equal(np.array(got[c]), trace[c], err_msg=c)


def test_seeded_member_draws() -> None:
    env = gym.make(ENV_ID, scenario="wet_patch", overrides=SHORT, members=(100, 200))
    draws = [env.reset(seed=7)[1]["member"] for _ in range(2)]
    assert draws[0] == draws[1] and 100 <= draws[0] < 200
    seq = [env.reset()[1]["member"] for _ in range(3)]
    env.reset(seed=7)
    assert [env.reset()[1]["member"] for _ in range(3)] == seq
    assert len(set(seq)) > 1


def test_bad_input() -> None:
    with pytest.raises(wmr_mj.InputError, match="unknown controller"):
        gym.make(ENV_ID, scenario="wet_patch", residual="nope")
    with pytest.raises(wmr_mj.InputError, match="render_mode"):
        gym.make(ENV_ID, scenario="paper_ideal", render_mode="rgb_array")
    with pytest.raises(wmr_mj.InputError, match="members"):
        gym.make(ENV_ID, scenario="wet_patch", members=(5, 5))
    # camera errors name the env's own parameters, not wmr-mj's --camera flags
    with pytest.raises(wmr_mj.InputError, match=r"^Track-v0: camera nope: unknown camera"):
        gym.make(ENV_ID, scenario="wet_patch", render_mode="rgb_array", camera="nope")
    with pytest.raises(wmr_mj.InputError, match=r"^Track-v0: width, height 15, 320: expected even"):
        gym.make(ENV_ID, scenario="wet_patch", render_mode="rgb_array", width=15)
    env = gym.make(ENV_ID, scenario="wet_patch", overrides=SHORT)
    with pytest.raises(wmr_mj.InputError, match="member"):
        env.reset(options={"member": -1})


def test_a_scenario_object_takes_overrides_as_a_name_does() -> None:
    s = wmr_mj.load_scenario("wet_patch")
    over = {**SHORT, "terrain.patches[0].mu": 0.05}
    env = gym.make(ENV_ID, scenario=s, overrides=over)
    assert env.unwrapped.scenario == wmr_mj.load_scenario("wet_patch", over)
    with pytest.raises(wmr_mj.InputError, match=r"^bundled:wet_patch: terrain.patches\[3\]"):
        gym.make(ENV_ID, scenario=s, overrides={"terrain.patches[3].mu": 0.1})
