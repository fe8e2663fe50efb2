r"""Train a linear policy with Augmented Random Search on the native vector environment.

ARS V2-t (Mania, Guy and Recht 2018, "Simple random search of static linear policies is
competitive for reinforcement learning", Algorithm 2 with state normalization and the top-b
directions), numpy only. Each iteration draws ``N`` directions ``delta_k`` (2 x 14 standard
normals), evaluates the ``2N`` policies ``(M +- nu delta_k)`` as one batch of ``2N``
sub-environments (the pair ``+-`` of a direction on the same ensemble member), keeps the ``b``
directions with the best ``max(r+, r-)`` and steps ``M += alpha / (b sigma_R) sum (r+ - r-)
delta_k`` (``sigma_R`` the standard deviation of those ``2b`` returns). The policy acts on the
observation normalized by the running mean and standard deviation of every state seen.

Training draws members from ``--members LO:HI`` (default ``1000:100000``); ``wmr-mj compare
--members N`` judges members ``0 .. N-1``, so the policy is judged on members it never met::

    python examples/ars_train.py --scenario wet_patch --residual paper --out policy.npz
    wmr-mj compare wet_patch --controllers policy,paper,uncompensated --members 32 \\
        --set 'controller.policy.path="policy.npz"' --json compare.json

With ``--residual paper`` the zero policy is the paper's controller, so training starts from
a working law and learns a correction (the default); ``--residual none`` learns the torques.
"""

from __future__ import annotations

import argparse
import time
from dataclasses import dataclass, field
from typing import Any

import gymnasium as gym
import numpy as np

import wmr_mj
import wmr_mj.envs
from wmr_mj.control.policy import LinearPolicy, base_params_of
from wmr_mj.control.policy_input import NAMES, SIZE

UNSCALED = [NAMES.index("a_L"), NAMES.index("a_R")]
"""The previous action's terms keep their own scale: normalized by the small spread of the
actions seen, they would feed the action back to itself with a gain above 1."""


@dataclass
class Stats:
    """Running mean and variance of the observations (Chan et al.'s parallel update)."""

    count: float = 0.0
    mean: np.ndarray = field(default_factory=lambda: np.zeros(SIZE))
    m2: np.ndarray = field(default_factory=lambda: np.zeros(SIZE))

    def add(self, x: np.ndarray) -> None:
        """Fold the rows of ``x`` (k, SIZE) in."""
        k = x.shape[0]
        if k == 0:
            return
        mean_x, m2_x = x.mean(axis=0), ((x - x.mean(axis=0)) ** 2).sum(axis=0)
        total = self.count + k
        delta = mean_x - self.mean
        self.mean = self.mean + delta * (k / total)
        self.m2 = self.m2 + m2_x + delta**2 * (self.count * k / total)
        self.count = total

    def centre(self) -> np.ndarray:
        """The mean the policy subtracts (0 for :data:`UNSCALED`)."""
        out = self.mean.copy()
        out[UNSCALED] = 0.0
        return out

    def std(self) -> np.ndarray:
        """The scale it divides by: the standard deviation (1 where constant, or unscaled)."""
        var = self.m2 / max(self.count, 1.0)
        out = np.where(var > 1e-12, np.sqrt(var), 1.0)
        out[UNSCALED] = 1.0
        return out


def rollout(
    envs: Any, Ws: np.ndarray, mean: np.ndarray, std: np.ndarray, members: list[int]
) -> tuple[np.ndarray, np.ndarray]:
    """One episode in each sub-env under its own policy ``Ws[i]`` (n, 2, SIZE).

    Returns:
        Each sub-env's return and every observation seen, (k, SIZE).
    """
    obs, _ = envs.reset(options={"member": members})
    n = len(members)
    ret, alive, seen = np.zeros(n), np.ones(n, dtype=bool), [obs]
    while alive.any():
        a = np.clip(np.einsum("nij,nj->ni", Ws, (obs - mean) / std), -1.0, 1.0)
        obs, reward, term, trunc, _ = envs.step(a)
        ret += np.where(alive, reward, 0.0)
        seen.append(obs[alive])
        alive &= ~(term | trunc)
    return ret, np.concatenate(seen)


def train(
    scenario: str = "wet_patch",
    overrides: dict[str, Any] | None = None,
    residual: str | None = "paper",
    iterations: int = 30,
    directions: int = 8,
    top: int = 4,
    step_size: float = 0.02,
    noise: float = 0.03,
    members: tuple[int, int] = (1000, 100_000),
    seed: int = 0,
    log: Any = print,
) -> tuple[LinearPolicy, list[dict[str, float]]]:
    """Train with ARS V2-t.

    Returns:
        The policy and one record an iteration (the first, iteration -1, the zero policy's
        episodes that start the state statistics).
    """
    rng = np.random.default_rng(seed)
    envs = gym.make_vec(
        wmr_mj.envs.ENV_ID,
        num_envs=2 * directions,
        vectorization_mode="vector_entry_point",
        scenario=scenario,
        overrides=overrides,
        residual=residual,
        members=members,
    )
    M = np.zeros((2, SIZE))
    stats = Stats()
    # The states' statistics start from the zero policy's episodes (the base controller's
    # alone with a residual): raw states would scale the first perturbations by 1/std.
    start = rng.integers(*members, size=2 * directions).tolist()
    zero = np.zeros((2 * directions, 2, SIZE))
    ret, seen = rollout(envs, zero, stats.centre(), stats.std(), start)
    stats.add(seen)
    log(f"zero policy: mean return {ret.mean():.4f} over {2 * directions} rollouts")
    history = [{"iteration": -1, "mean_return": float(ret.mean()), "wall_s": 0.0}]
    for it in range(iterations):
        t0 = time.perf_counter()
        delta = rng.standard_normal((directions, 2, SIZE))
        Ws = np.repeat(M[None], 2 * directions, axis=0)
        Ws[0::2] += noise * delta
        Ws[1::2] -= noise * delta
        pairs = rng.integers(*members, size=directions).tolist()
        mean, std = stats.centre(), stats.std()
        ret, seen = rollout(envs, Ws, mean, std, [k for k in pairs for _ in (0, 1)])
        stats.add(seen)
        r_plus, r_minus = ret[0::2], ret[1::2]
        best = np.argsort(-np.maximum(r_plus, r_minus))[:top]
        sigma = np.concatenate([r_plus[best], r_minus[best]]).std()
        if sigma > 0:
            step = np.einsum("k,kij->ij", r_plus[best] - r_minus[best], delta[best])
            M = M + step_size / (top * sigma) * step
        rec = {"iteration": it, "mean_return": float(ret.mean()), "wall_s": 0.0}
        rec["wall_s"] = time.perf_counter() - t0
        history.append(rec)
        log(
            f"iteration {it:3d}: mean return {rec['mean_return']:.4f} over {2 * directions} "
            f"rollouts ({rec['wall_s']:.1f} s)"
        )
    envs.close()
    s = wmr_mj.load_scenario(scenario, overrides)
    base = base_params_of(s.controller.params[residual]) if residual else None
    return LinearPolicy(M, stats.centre(), stats.std(), residual or "", base), history


def evaluate(
    policy: LinearPolicy,
    scenario: str,
    overrides: dict[str, Any] | None,
    members: list[int],
) -> np.ndarray:
    """The return of ``policy`` on each of ``members`` (one batch)."""
    envs = gym.make_vec(
        wmr_mj.envs.ENV_ID,
        num_envs=len(members),
        vectorization_mode="vector_entry_point",
        scenario=scenario,
        overrides=overrides,
        residual=policy.residual or None,
    )
    Ws = np.repeat(policy.W[None], len(members), axis=0)
    ret, _ = rollout(envs, Ws, policy.mean, policy.std, members)
    envs.close()
    return ret


def main() -> None:
    """The command line: train, save, and print the ``compare`` that judges the policy."""
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--scenario", default="wet_patch")
    ap.add_argument("--residual", default="paper", help="a controller, or none")
    ap.add_argument("--duration", type=float, default=None, help="training episodes, s")
    ap.add_argument("--iterations", type=int, default=30)
    ap.add_argument("--directions", type=int, default=8)
    ap.add_argument("--top", type=int, default=4)
    ap.add_argument("--step-size", type=float, default=0.02)
    ap.add_argument("--noise", type=float, default=0.03)
    ap.add_argument("--members", default="1000:100000", help="training members LO:HI")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--out", default="policy.npz")
    args = ap.parse_args()
    over = None
    if args.duration is not None:
        over = {"duration": args.duration, "eval_window": [0.0, args.duration]}
    lo, hi = (int(v) for v in args.members.split(":"))
    residual = None if args.residual == "none" else args.residual
    policy, _ = train(
        args.scenario,
        over,
        residual,
        args.iterations,
        args.directions,
        args.top,
        args.step_size,
        args.noise,
        (lo, hi),
        args.seed,
    )
    policy.save(args.out)
    print(f"wrote {args.out}; judge it on members it never met:")
    names = ",".join(dict.fromkeys(["policy", residual or "paper", "paper", "uncompensated"]))
    print(
        f"  wmr-mj compare {args.scenario} --controllers {names} --members 32 "
        f"--set 'controller.policy.path=\"{args.out}\"'"
    )


if __name__ == "__main__":
    main()
