"""A control period of a batch of MuJoCo robots: the physics steps, friction and tyre forces.

Under Coulomb contact a member takes its whole period in one ``mj_step(m, d, n)`` call where
no Python is needed between steps: on ground without patches always, on patchy ground while
no hub can reach a patch edge (checked afterwards from MuJoCo's own hub positions in the
sensor histories; a period that did reach one is rolled back and redone a step at a time,
friction sampled below the hubs before each step). Under a tyre model every physics step
applies the forces of :class:`~wmr_mj.plants.mujoco.contact.TireContact`, for the batch at
once. Normal loads and tyre forces are averaged over the period, summed in time order as
single steps would add them.
"""

from __future__ import annotations

import math

import mujoco
import numpy as np

from .contact import TireContact
from .friction import FrictionSampler
from .model import HISTORY
from .state import SIDES
from .worlds import Worlds


class PeriodStepper:
    """Steps the members of a batch (see the module's docstring).

    Args:
        worlds: the members' models and data.
        friction: the friction below their wheels.
        contact: the tyre model, or None for MuJoCo's Coulomb contact.
        physics_dt: physics step, s.
        r: wheel radii, (B,) m.

    Attributes:
        normal: period means of the wheels' normal loads, (B, 2) N.
        hit: whether a wheel touched the floor during the period, (B, 2).
        forces: period means of each wheel's tyre force ``(F_x, F_y)``, (B, 2, 2) N.
        caution: a period is tried whole when a hub's headroom exceeds this many times its
            last period's travel (plus 0.1 mm); 0 tries every period whole (tests force
            rollbacks).
        counts: periods taken whole, whole but rolled back, and step by step (diagnostics).
        patchy: whether any member's ground has patches.
        moved: each member's largest hub displacement a physics step in its last period, (B,)
            m (inf before the first): what the next period's headroom is weighed against.
    """

    def __init__(
        self,
        worlds: Worlds,
        friction: FrictionSampler,
        contact: TireContact | None,
        physics_dt: float,
        r: np.ndarray,
    ) -> None:
        self.worlds, self.friction, self.contact = worlds, friction, contact
        self.physics_dt = physics_dt
        self._r = r
        n = self._size = len(worlds.models)
        self.patchy = not bool(friction.uniform.all())
        self.normal = np.zeros((n, 2))
        self.hit = np.zeros((n, 2), dtype=bool)
        self.forces = np.zeros((n, 2, 2))
        self._fz = np.zeros((n, 2))
        self.counts = {"whole": 0, "rolled_back": 0, "single": 0}
        self.caution = 3.0
        self.moved = np.full(n, math.inf)

    def hubs_now(self) -> tuple[np.ndarray, np.ndarray]:
        """Floor points below the hubs from the last gathered ``qpos``, (B, 2) each, m."""
        return self.worlds.body().hubs(SIDES)

    def resample(self, members: np.ndarray) -> None:
        """Sample every wheel of ``members`` where its hub is now and write it into the model."""
        ids = np.flatnonzero(members).tolist()
        self.worlds.gather(ids)
        hx, hy = self.hubs_now()
        self.friction.forget(ids)
        self.friction.sample(hx, hy, ids)
        for i in ids:
            for side in (0, 1):
                self.worlds.set_mu(i, side, float(self.friction.mu[i, side]))

    def run(self, n: int, members: np.ndarray) -> None:
        """Take ``n`` physics steps for ``members`` (gathered); period means of loads, forces."""
        w = self.worlds
        ids = np.flatnonzero(members).tolist()
        full = len(ids) == self._size
        sums = np.zeros((self._size, 2))
        hit = np.zeros((self._size, 2), dtype=bool)
        fsum = np.zeros((self._size, 2, 2))
        patchy = self.patchy and bool((members & ~self.friction.uniform).any())
        if patchy:
            start_x, start_y = self.hubs_now()
        done = 0
        while done < n:
            k = min(HISTORY, n - done)
            if done:
                w.gather(ids)
            if self.contact is None:
                self._chunk_coulomb(k, members, ids, sums, hit, patchy)
            else:
                self._chunk_tire(k, members, ids, sums, hit, fsum)
            done += k
        w.gather(ids)
        if full:
            self.normal, self.hit, self.forces = sums / n, hit, fsum / n
        else:
            self.normal[ids] = sums[ids] / n
            self.hit[ids] = hit[ids]
            self.forces[ids] = fsum[ids] / n
        if patchy:
            end_x, end_y = self.hubs_now()
            moved = np.hypot(end_x - start_x, end_y - start_y).max(axis=1) / n
            self.moved[ids] = moved[ids]

    def _chunk_coulomb(
        self,
        k: int,
        members: np.ndarray,
        ids: list[int],
        sums: np.ndarray,
        hit: np.ndarray,
        patchy: bool,
    ) -> None:
        fr, w = self.friction, self.worlds
        fast, fast_ids, slow_ids = members, ids, []
        if patchy:
            # Whole periods where no hub can reach a patch edge: ground without patches, or
            # headroom well beyond the last period's travel (checked afterwards from the hub
            # histories, rolled back and redone step by step if a hub did get that far).
            hx, hy = self.hubs_now()
            room = fr.headroom(hx, hy).min(axis=1) > self.caution * (k * self.moved + 1e-4)
            fast = members & (fr.uniform | room)
            fast_ids = np.flatnonzero(fast).tolist()
            slow_ids = np.flatnonzero(members & ~fast).tolist()
        step, models, datas = mujoco.mj_step, w.models, w.datas
        uniform = fr.uniform
        for i in fast_ids:
            if not uniform[i]:
                w.save(i)
            step(models[i], datas[i], k)
        w.gather_history(fast_ids)
        order = w.last_steps(k)
        if patchy:
            rolled = 0
            check = [i for i in fast_ids if not uniform[i]]
            if check:
                px, py = w.hub_history(check, order[check])
                for i, ok in zip(check, fr.stayed(px, py, check).tolist(), strict=True):
                    if not ok:
                        w.restore(i)
                        fast[i] = False
                        slow_ids.append(i)
                        rolled += 1
            self.counts["rolled_back"] += rolled
            self.counts["whole"] += len(fast_ids) - rolled
            self.counts["single"] += len(slow_ids)
        touch = w.touch_history(order)
        every = len(fast_ids) == self._size and not slow_ids
        for j in range(k):  # in time order, as the sums of single steps would add up
            f = touch[:, :, j] if every else np.where(fast[:, None], touch[:, :, j], 0.0)
            sums += f
            hit |= f > 0.0
        if slow_ids:
            slow = np.zeros(self._size, dtype=bool)
            slow[slow_ids] = True
            self._one_by_one(k, slow, sorted(slow_ids), sums, hit)

    def _one_by_one(
        self, k: int, members: np.ndarray, ids: list[int], sums: np.ndarray, hit: np.ndarray
    ) -> None:
        """``k`` single physics steps, friction sampled and written before each."""
        w = self.worlds
        step, models, datas = mujoco.mj_step, w.models, w.datas
        w.gather(ids)  # after a rollback
        on = members[:, None]
        for _ in range(k):
            hx, hy = self.hubs_now()
            changed = self.friction.sample(hx, hy, ids)
            for i in ids:
                for side in np.flatnonzero(changed[i]).tolist():
                    w.set_mu(i, side, float(self.friction.mu[i, side]))
                step(models[i], datas[i])
            w.gather(ids)
            f = np.where(on, w.S[:, w.touch], 0.0)
            sums += f
            hit |= f > 0.0

    def _chunk_tire(
        self,
        k: int,
        members: np.ndarray,
        ids: list[int],
        sums: np.ndarray,
        hit: np.ndarray,
        fsum: np.ndarray,
    ) -> None:
        """``k`` physics steps with the tyre model's forces, computed for the batch each step."""
        assert self.contact is not None
        w = self.worlds
        step, models, datas = mujoco.mj_step, w.models, w.datas
        on = members[:, None]
        fz = np.where(on, w.S[:, w.touch], self._fz)
        for _ in range(k):
            if self.patchy:
                hx, hy = self.hubs_now()
                self.friction.sample(hx, hy, ids)
            F_x, F_y, wrench = self.contact.step(
                self.worlds.body(), w.V[:, w.wheel_v], self._r, fz, self.friction.mu,
                self.physics_dt, members,
            )  # fmt: skip
            for i in ids:
                w.set_wrench(i, wrench[i])
                step(models[i], datas[i])
            w.gather(ids)
            fz = np.where(on, w.S[:, w.touch], fz)
            sums += fz
            hit |= fz > 0.0
            fsum[:, :, 0] += F_x
            fsum[:, :, 1] += F_y
        self._fz = fz
