"""The `policy` controller: the env's observation, the saved policy, the same torques."""

from __future__ import annotations

import json
import subprocess
import sys

import numpy as np
import pytest

gym = pytest.importorskip("gymnasium")

import wmr_mj  # noqa: E402
import wmr_mj.envs  # noqa: E402
from wmr_mj.control.policy import LinearPolicy, base_params_of  # noqa: E402
from wmr_mj.control.policy_input import SIZE  # noqa: E402
from wmr_mj.envs import ENV_ID  # noqa: E402
from wmr_mj.experiments.ensemble import member  # noqa: E402

OVER = {"duration": 0.4, "eval_window": [0.0, 0.4]}
POSE = ("x", "y", "theta", "v", "omega")


def _policy(residual: str, seed: int) -> LinearPolicy:
    rng = np.random.default_rng(seed)
    base = {}
    if residual:
        s = wmr_mj.load_scenario("wet_patch", OVER)
        base = base_params_of(s.controller.params[residual])
    mean = rng.normal(0.0, 0.1, SIZE)
    std = rng.uniform(0.5, 2.0, SIZE)
    return LinearPolicy(rng.normal(0.0, 0.05, (2, SIZE)), mean, std, residual, base)


@pytest.mark.parametrize("residual", ["", "paper"])
def test_policy_controller_is_the_env_rollout(tmp_path, residual: str) -> None:
    # The controller reads what the env observes and answers what the policy answers there:
    # simulate(member K, "policy") and the env driven by policy.act give the same poses.
    pol = _policy(residual, 1)
    path = tmp_path / "p.npz"
    pol.save(path)
    again = LinearPolicy.load(path)
    assert np.array_equal(again.W, pol.W) and again.residual == residual
    k = 4
    over = {**OVER, "controller.policy.path": str(path)}
    s = member(wmr_mj.load_scenario("wet_patch", over), k)
    trace = wmr_mj.simulate(s, controller="policy").trace
    alone_in_batch = wmr_mj.simulate_batch(
        [s, member(wmr_mj.load_scenario("wet_patch", over), 2)], controller="policy"
    )[0].trace
    env = gym.make(ENV_ID, scenario="wet_patch", overrides=OVER, residual=residual or None)
    obs, info = env.reset(options={"member": k})
    got = {c: [info[c]] for c in POSE}
    for _ in range(len(trace["t"]) - 1):
        obs, _, term, _, info = env.step(pol.act(obs[None])[0])
        assert not term
        for c in POSE:
            got[c].append(info[c])
    for c in POSE:
        np.testing.assert_array_equal(np.array(got[c]), trace[c], err_msg=c)
        np.testing.assert_array_equal(alone_in_batch[c], trace[c], err_msg=f"batch {c}")


def test_policy_zero_and_bad_files(tmp_path) -> None:
    s = wmr_mj.load_scenario("wet_patch", {"duration": 0.05, "eval_window": [0.0, 0.05]})
    run = wmr_mj.simulate(s, controller="policy")  # no path: the zero policy
    assert not run.trace["tau_L"].any() and not run.trace["tau_R"].any()
    bad = tmp_path / "bad.npz"
    np.savez(bad, W=np.zeros((2, 3)))
    for path, what in [(bad, "expected arrays"), (tmp_path / "none.npz", "no such file")]:
        s = wmr_mj.load_scenario("wet_patch", {"controller.policy.path": str(path)})
        with pytest.raises(wmr_mj.InputError, match=what):
            wmr_mj.simulate(s, controller="policy")
    cli = [
        sys.executable,
        "-m",
        "wmr_mj.cli.main",
        "run",
        "wet_patch",
        "--controller",
        "policy",
        "--set",
        f"controller.policy.path={str(bad)!r}".replace("'", '"'),
    ]
    done = subprocess.run(cli, capture_output=True, text=True)
    assert done.returncode == 2, done.stderr
    assert "expected arrays" in done.stderr and "Traceback" not in done.stderr


def test_onnx_policy_acts_as_the_npz_one(tmp_path) -> None:
    pytest.importorskip("onnxruntime")
    from wmr_mj.control.policy import OnnxPolicy
    from wmr_mj.control.policy_onnx import save_onnx

    pol = _policy("paper", 2)
    pol.save(tmp_path / "p.npz")
    save_onnx(pol, tmp_path / "p.onnx")
    onnx = OnnxPolicy(str(tmp_path / "p.onnx"))
    assert onnx.residual == "paper"
    assert onnx.base_params == json.loads(json.dumps(pol.base_params))  # tuples as lists
    x = np.random.default_rng(3).normal(0.0, 2.0, (64, SIZE))
    # float32 arithmetic on 14 terms of size ~1: a few 1e-7 apart
    np.testing.assert_allclose(onnx.act(x), pol.act(x), rtol=0, atol=2e-6)
    over = {"duration": 0.1, "eval_window": [0.0, 0.1]}
    runs = {}
    for ext in ("npz", "onnx"):
        s = wmr_mj.load_scenario(
            "wet_patch", {**over, "controller.policy.path": str(tmp_path / f"p.{ext}")}
        )
        runs[ext] = wmr_mj.simulate(s, controller="policy").trace
    for c in ("tau_L", "tau_R"):
        np.testing.assert_allclose(runs["onnx"][c], runs["npz"][c], rtol=0, atol=1e-5)
