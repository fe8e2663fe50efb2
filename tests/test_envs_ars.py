"""examples/ars_train.py: a few ARS iterations on a short scenario improve the return."""

from __future__ import annotations

import importlib.util
import sys
from pathlib import Path

import pytest

pytest.importorskip("gymnasium")

from wmr_mj.control.policy import LinearPolicy

EXAMPLE = Path(__file__).resolve().parents[1] / "examples" / "ars_train.py"
SHORT = {"duration": 0.6, "eval_window": [0.0, 0.6]}


def _ars():
    spec = importlib.util.spec_from_file_location("ars_train", EXAMPLE)
    assert spec is not None and spec.loader is not None
    module = importlib.util.module_from_spec(spec)
    sys.modules["ars_train"] = module  # dataclasses look their module up
    spec.loader.exec_module(module)
    return module


@pytest.mark.slow
def test_ars_improves_the_return_on_members_it_never_met(tmp_path) -> None:
    ars = _ars()
    policy, history = ars.train(
        "dry_circle", SHORT, None, iterations=5, directions=4, top=2,
        members=(1000, 2000), seed=0, log=lambda _: None,
    )  # fmt: skip
    assert [h["iteration"] for h in history] == [-1, 0, 1, 2, 3, 4]
    held_out = [0, 1, 2, 3]  # below the training range
    before = ars.evaluate(LinearPolicy.zeros(), "dry_circle", SHORT, held_out)
    after = ars.evaluate(policy, "dry_circle", SHORT, held_out)
    # The zero policy applies no torque: the reference drives away from a robot at rest.
    assert before.mean() < 0  # returns are minus squared errors and effort
    assert after.mean() > 0.9 * before.mean()  # at least 10 % closer to zero
    path = tmp_path / "p.npz"
    policy.save(path)
    again = LinearPolicy.load(path)
    assert (ars.evaluate(again, "dry_circle", SHORT, held_out) == after).all()
