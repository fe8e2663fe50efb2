"""The native vector environment of ``wmr_mj/Track-v0``: its sub-environments on batched plants.

``gymnasium.make_vec("wmr_mj/Track-v0", num_envs=N, vectorization_mode="vector_entry_point")``
builds a :class:`TrackVectorEnv`. Its sub-environments are the slots of one
:class:`~wmr_mj.envs.fleet.Fleet`: slots reset together share a batched plant, so a reset of
all N steps N robots in one batch. Sub-environment ``i`` follows a single
:class:`~wmr_mj.envs.track.TrackEnv` bit for bit under the same seeds and actions: the same
seeding (``reset(seed=S)`` seeds sub-environment ``i`` with ``S + i``, as
:class:`gymnasium.vector.SyncVectorEnv` does), the same member draws, and Gymnasium's
default autoreset (``NEXT_STEP``: the step after an episode ends resets that sub-environment,
returns its first observation with reward 0 and ignores its action). Infos are batched as
Gymnasium batches them: each key a (N,) array beside a ``_key`` mask.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np
from gymnasium.utils import seeding
from gymnasium.vector import AutoresetMode, VectorEnv
from gymnasium.vector.utils import batch_space

from ..control.policy_input import SIZE
from ..errors import InputError
from ..scenario import Scenario
from .fleet import INFO_KEYS, Fleet, RewardWeights
from .track import actions_of, load_source, member_range, reset_member, spaces_of


class TrackVectorEnv(VectorEnv[np.ndarray, np.ndarray, np.ndarray]):
    """``num_envs`` robots tracking a scenario's reference (see the module's docstring).

    Takes :class:`~wmr_mj.envs.track.TrackEnv`'s arguments (``render_mode`` must be None).
    ``reset(options={"member": K})`` gives every sub-environment member K; a sequence of N
    members gives sub-environment ``i`` the ``i``-th; ``options["reset_mask"]`` (a (N,) bool
    array) resets only those sub-environments.
    """

    metadata: dict[str, Any] = {  # noqa: RUF012  (Gymnasium's convention)
        "autoreset_mode": AutoresetMode.NEXT_STEP,
        "render_modes": [],
    }

    def __init__(
        self,
        num_envs: int = 1,
        scenario: str | Scenario | None = None,
        overrides: Mapping[str, Any] | None = None,
        residual: str | None = None,
        render_mode: str | None = None,
        members: Any = None,
        family: Any = None,
        position_weight: float = 1.0,
        heading_weight: float = 0.1,
        effort_weight: float = 0.001,
        **unused: Any,
    ) -> None:
        if isinstance(num_envs, bool) or not isinstance(num_envs, int) or num_envs < 1:
            raise InputError(f"Track-v0: num_envs: expected an integer >= 1, got {num_envs!r}")
        if render_mode is not None:
            raise InputError(
                f"Track-v0: render_mode {render_mode!r}: the vector environment does not "
                "render; render a single environment"
            )
        rendering = {"camera", "width", "height"}
        if set(unused) - rendering:
            raise InputError(f"Track-v0: unknown arguments {sorted(set(unused) - rendering)}")
        self.scenario, self.draws = load_source(scenario, overrides, family)
        if family is not None and members is not None:
            raise InputError("Track-v0: members: a family's resets take its training draws")
        self.num_envs = num_envs
        self.render_mode = None
        self.members = member_range(self.scenario, members)
        weights = RewardWeights(float(position_weight), float(heading_weight), float(effort_weight))
        draw = None if self.draws is None else self.draws.scenario
        self.fleet = Fleet(self.scenario, num_envs, residual, weights, draw)
        self.single_observation_space, self.single_action_space = spaces_of()
        self.observation_space = batch_space(self.single_observation_space, num_envs)
        self.action_space = batch_space(self.single_action_space, num_envs)
        self._rngs: list[np.random.Generator | None] = [None] * num_envs
        self._autoreset = np.zeros(num_envs, dtype=bool)
        self._running = np.zeros(num_envs, dtype=bool)
        self._last = np.zeros((num_envs, SIZE))

    def _rng(self, i: int, seed: int | None) -> np.random.Generator:
        rng = self._rngs[i]
        if seed is not None or rng is None:
            rng, _ = seeding.np_random(seed)
            self._rngs[i] = rng
        return rng

    def reset(
        self,
        *,
        seed: int | Sequence[int | None] | None = None,
        options: dict[str, Any] | None = None,
    ) -> tuple[np.ndarray, dict[str, Any]]:
        """Reset every sub-environment (or those of ``options["reset_mask"]``)."""
        n = self.num_envs
        seeds = _seeds(seed, n)
        opts = dict(options or {})
        mask = opts.pop("reset_mask", None)
        which = np.ones(n, dtype=bool) if mask is None else _mask(mask, n)
        chosen = opts.get("member")
        slots, members = [], []
        for i in np.flatnonzero(which).tolist():
            rng = self._rng(i, seeds[i])
            pick = dict(opts)
            if isinstance(chosen, Sequence | np.ndarray):
                if len(chosen) != n:
                    raise InputError(
                        f"Track-v0: options['member']: expected {n} members, got {len(chosen)}"
                    )
                pick["member"] = int(chosen[i])
            slots.append(i)
            members.append(reset_member(pick, rng, *self.members, self.draws))
        obs, info = self.fleet.start(slots, members)
        out = np.zeros((n, obs.shape[1]))
        out[slots] = obs
        self._autoreset[which] = False
        self._running[which] = True
        infos = _batched(info, slots, n)
        if mask is not None:
            out[~which] = self._last[~which]
        self._last = out.copy()
        return out, infos

    def step(
        self, actions: np.ndarray
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, dict[str, Any]]:
        """One control period for every sub-environment (autoresetting those that ended).

        Actions outside [-1, 1] are clipped; a NaN or inf one is refused, except for a
        sub-environment this step resets (its action is ignored).
        """
        n = self.num_envs
        if not (self._running | self._autoreset).all():
            raise InputError("Track-v0: step: call reset() first")
        running = self._running & ~self._autoreset
        acts = actions_of(actions, n, running)
        again = np.flatnonzero(self._autoreset).tolist()
        obs, reward, term, trunc, info, reasons = self.fleet.step(acts)
        live = np.flatnonzero(running)
        infos = _batched({key: v[live] for key, v in info.items()}, live, n)
        if again:
            members = [
                reset_member(None, self._rng(i, None), *self.members, self.draws) for i in again
            ]
            r_obs, r_info = self.fleet.start(again, members)
            obs[again] = r_obs
            for key, v in r_info.items():
                infos[key][again] = v
                infos[f"_{key}"][again] = True
            self._running[again] = True
        if reasons:
            text = np.full(n, None, dtype=object)
            where = np.zeros(n, dtype=bool)
            for i, why in reasons.items():
                text[i], where[i] = why, True
            infos["reason"], infos["_reason"] = text, where
        done = term | trunc
        self._running &= ~done
        self._autoreset = done
        self._last = obs.copy()
        return obs, reward, term, trunc, infos

    def close_extras(self, **kwargs: Any) -> None:
        """Free every plant."""
        self.fleet.close()


def _seeds(seed: int | Sequence[int | None] | None, n: int) -> list[int | None]:
    if seed is None:
        return [None] * n
    if isinstance(seed, bool) or not isinstance(seed, int | np.integer | Sequence):
        raise InputError(f"Track-v0: seed: expected an integer or {n} of them, got {seed!r}")
    if isinstance(seed, int | np.integer):
        return [int(seed) + i for i in range(n)]
    seeds = list(seed)
    if len(seeds) != n:
        raise InputError(f"Track-v0: seed: expected {n} seeds, got {len(seeds)}")
    return seeds


def _mask(mask: Any, n: int) -> np.ndarray:
    if not (isinstance(mask, np.ndarray) and mask.dtype == np.bool_ and mask.shape == (n,)):
        raise InputError(f"Track-v0: options['reset_mask']: expected a ({n},) bool array")
    if not mask.any():
        raise InputError("Track-v0: options['reset_mask']: expected at least one True")
    return mask


def _batched(values: Mapping[str, np.ndarray], rows: Any, n: int) -> dict[str, Any]:
    """Gymnasium's batched infos: each key a (n,) array holding ``values`` at ``rows``, and a mask.

    ``values`` are (len(rows),) arrays, one value a row.
    """
    out: dict[str, Any] = {}
    for key in INFO_KEYS:
        v, m = np.zeros(n), np.zeros(n, dtype=bool)
        got = np.asarray(values[key], dtype=np.float64)
        v[rows] = got
        m[rows] = True
        out[key], out[f"_{key}"] = v, m
    return out
