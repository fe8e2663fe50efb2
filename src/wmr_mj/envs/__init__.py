"""Gymnasium environments: a scenario's closed loop with the controller left to the caller.

``import wmr_mj.envs`` registers ``wmr_mj/Track-v0`` (needs the ``rl`` extra)::

    import gymnasium as gym
    import wmr_mj.envs  # noqa: F401

    env = gym.make("wmr_mj/Track-v0", scenario="wet_patch", overrides={"duration": 4.0})
    obs, info = env.reset(seed=0, options={"member": 3})
    envs = gym.make_vec("wmr_mj/Track-v0", num_envs=64, vectorization_mode="vector_entry_point")

:class:`~wmr_mj.envs.track.TrackEnv` is one robot, :class:`~wmr_mj.envs.vector.TrackVectorEnv`
the native vector environment on batched plants; ``docs/gym.md`` describes the observation,
action, reward and episode.
"""

from __future__ import annotations

try:
    import gymnasium
except ImportError as exc:  # pragma: no cover - exercised only without the extra
    raise ImportError(
        "wmr_mj.envs needs Gymnasium: pip install 'wmr_mj[rl]' (gymnasium>=1.0)"
    ) from exc

from ..gl import default_gl

default_gl()  # before .fleet imports mujoco: rgb_array frames render headless too

from .fleet import INFO_KEYS, RewardWeights  # noqa: E402
from .track import TrackEnv  # noqa: E402
from .vector import TrackVectorEnv  # noqa: E402

ENV_ID = "wmr_mj/Track-v0"
"""The registered environment's id."""

if ENV_ID not in gymnasium.registry:
    gymnasium.register(
        id=ENV_ID,
        entry_point="wmr_mj.envs.track:TrackEnv",
        vector_entry_point="wmr_mj.envs.vector:TrackVectorEnv",
    )

__all__ = ["ENV_ID", "INFO_KEYS", "RewardWeights", "TrackEnv", "TrackVectorEnv"]
