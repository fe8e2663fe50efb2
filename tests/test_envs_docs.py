"""docs/gym.md's example runs, and the env renders camera frames."""

from __future__ import annotations

import re
from pathlib import Path

import numpy as np
import pytest

pytest.importorskip("gymnasium")

from wmr_mj.gl import default_gl

default_gl()  # before mujoco is imported (a headless machine has no GLFW)

import gymnasium as gym  # noqa: E402

import wmr_mj.envs  # noqa: E402

DOC = (Path(__file__).resolve().parents[1] / "docs" / "gym.md").read_text(encoding="utf-8")


def test_the_documented_example_runs(capsys) -> None:
    block = re.findall(r"```python\n(.*?)```", DOC, flags=re.S)[0]
    exec(compile(block, "docs/gym.md", "exec"), {})
    assert re.match(r"slip -?\d\.\d{3}, mu \d\.\d\d\n", capsys.readouterr().out)


@pytest.mark.gui
@pytest.mark.parametrize("camera", ["chase", "top"])
def test_rgb_array_frames(camera: str) -> None:
    env = gym.make(
        wmr_mj.envs.ENV_ID,
        scenario="wet_patch",
        overrides={"duration": 0.1, "eval_window": [0.0, 0.1]},
        render_mode="rgb_array",
        camera=camera,
        width=64,
        height=48,
    )
    env.reset(seed=0)
    first = env.render()
    for _ in range(20):
        env.step(np.array([1.0, 1.0]))
    later = env.render()
    assert first.shape == later.shape == (48, 64, 3) and first.dtype == np.uint8
    assert first.std() > 0  # a scene, not a blank frame
    if camera == "top":
        assert not np.array_equal(first, later)  # the robot moved under a fixed camera
    env.close()
    env.close()  # twice is fine
