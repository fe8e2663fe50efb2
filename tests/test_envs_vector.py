"""The native vector env: each sub-env the single env, bit for bit, autoresets included."""

from __future__ import annotations

import numpy as np
import pytest

gym = pytest.importorskip("gymnasium")

from gymnasium.vector import AutoresetMode, SyncVectorEnv  # noqa: E402

from wmr_mj.envs import ENV_ID, INFO_KEYS  # noqa: E402

# Short episodes; a divergence bound 12 mm past the start's error ends those driven backwards
# early, at different steps, so sub-envs reset at different times and run in different batches.
OVER = {"duration": 0.1, "eval_window": [0.0, 0.1], "divergence_error": 0.235}
BIAS = np.array([[-1.0, -1.0], [-0.6, -1.0], [0.0, 0.0], [-0.5, -0.2]])


def _pair(n: int, name: str, **kw):
    vec = gym.make_vec(
        ENV_ID, num_envs=n, vectorization_mode="vector_entry_point", scenario=name, **kw
    )
    sync = SyncVectorEnv([lambda: gym.make(ENV_ID, scenario=name, **kw) for _ in range(n)])
    return vec, sync


def _same(a, b, what: str) -> None:
    assert np.array_equal(np.asarray(a), np.asarray(b)), what


@pytest.mark.slow
@pytest.mark.parametrize(("name", "residual"), [("wet_patch", None), ("wet_patch_mf", "paper")])
def test_vector_equals_sync(name: str, residual: str | None) -> None:
    n = 4
    vec, sync = _pair(n, name, overrides=OVER, residual=residual, members=(10, 60))
    assert vec.metadata["autoreset_mode"] == AutoresetMode.NEXT_STEP
    assert sync.metadata["autoreset_mode"] == AutoresetMode.NEXT_STEP
    o1, i1 = vec.reset(seed=11)
    o2, i2 = sync.reset(seed=11)
    _same(o1, o2, "reset obs")
    _same(i1["member"], i2["member"], "members")
    rng = np.random.default_rng(0)
    ends = resets = diverged = 0
    for step in range(170):  # three and a bit episodes of 50 steps, more where they diverge
        a = np.clip(BIAS + rng.uniform(-0.5, 0.5, (n, 2)), -1.0, 1.0)
        r1 = vec.step(a)
        r2 = sync.step(a)
        for j, what in enumerate(("obs", "reward", "terminated", "truncated")):
            _same(r1[j], r2[j], f"{what} at step {step}")
        for key in INFO_KEYS:
            _same(r1[4][key], r2[4][key], f"info {key} at step {step}")
            _same(r1[4][f"_{key}"], r2[4][f"_{key}"], f"info _{key} at step {step}")
        ends += int(np.sum(r1[2] | r1[3]))
        resets += int(np.sum(r1[4]["t"] == 0.0))
        diverged += int(np.sum(r1[2]))
        if r1[2].any():
            assert set(r1[4]["reason"][r1[2]]) == set(r2[4]["reason"][r2[2]])
    assert diverged >= 2 and resets >= 2 * n  # early ends and autoresets happened
    vec.close()
    sync.close()


def test_vector_members_and_mask() -> None:
    n = 3
    vec, sync = _pair(n, "dry_circle", overrides=OVER)
    obs, info = vec.reset(options={"member": [4, 0, 9]})
    _same(info["member"], [4.0, 0.0, 9.0], "members")
    single = gym.make(ENV_ID, scenario="dry_circle", overrides=OVER)
    o, _ = single.reset(options={"member": 9})
    _same(obs[2], o, "sub-env 2 is member 9")
    vec.step(np.zeros((n, 2)))
    mask = np.array([False, True, False])
    obs2, info2 = vec.reset(options={"member": 4, "reset_mask": mask})
    _same(info2["_member"], mask, "only sub-env 1 reset")
    _same(obs2[1], obs[0], "sub-env 1 is now member 4 at its start")
    vec.close()
    sync.close()
