"""A control period of MuJoCo robots: the physics steps, friction and tyre forces.

Written once over lanes (:mod:`.lanes`): a batch's members on arrays, a lone member on floats.

Under Coulomb contact a member takes its whole period in one call of ``n`` steps where
no Python is needed between steps: on ground without patches always, on patchy ground while
no hub can reach a patch edge (checked afterwards from MuJoCo's own hub positions in the
sensor histories; a period that did reach one is rolled back and redone a step at a time,
friction sampled below the hubs before each step). Under a tyre model every physics step
applies the forces of :class:`~wmr_mj.plants.mujoco.contact.TireContact`, for all members
at once. Normal loads and tyre forces are averaged over the period, summed in time order as
single steps would add them.
"""

from __future__ import annotations

import math
from itertools import repeat
from operator import add, gt, or_, truediv
from typing import Any

import numpy as np

from ... import ops
from .contact import TireContact
from .friction import FrictionSampler
from .lanes import Lane
from .model import HISTORY
from .worlds import Worlds

_ZERO = repeat(0.0)
"""The threshold of a touch: a load above 0 N."""

_NO_FORCES: tuple[Lane, Lane] = ([], [])
"""The tyre forces' sums under Coulomb contact: none (never written)."""


class PeriodStepper:
    """Steps the members of a batch, or a lone member on floats (see the module's docstring).

    Args:
        worlds: the members' models and data.
        lanes: how their per-wheel quantities are held (:mod:`.lanes`).
        friction: the friction below their wheels.
        contact: the tyre model, or None for MuJoCo's Coulomb contact.
        physics_dt: physics step, s.
        r: wheel radii lined up with a lane (``col``), m.

    Attributes:
        normal: period means of the wheels' normal loads, per wheel, N.
        hit: whether a wheel touched the floor during the period, per wheel.
        forces_x, forces_y: period means of each wheel's tyre force along and across its
            heading, per wheel, N.
        mu: under a tyre model, the friction below each hub at the last step.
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
        lanes: Any,
        friction: FrictionSampler,
        contact: TireContact | None,
        physics_dt: float,
        r: Any,
    ) -> None:
        self.worlds, self.lanes, self.friction, self.contact = worlds, lanes, friction, contact
        self.physics_dt = physics_dt
        self._r = r
        n = self._size = len(worlds.models)
        self.patchy = not bool(friction.uniform.all())
        self._uniform = friction.uniform.tolist()
        self.normal, self.hit = lanes.zeros(), lanes.falses()
        self.forces_x, self.forces_y = lanes.zeros(), lanes.zeros()
        self.mu = lanes.live_mu(friction)
        self._fz = lanes.zeros()
        self._zero, self._false = lanes.zeros(), lanes.falses()
        self.counts = {"whole": 0, "rolled_back": 0, "single": 0}
        self.caution = 3.0
        self.moved = np.full(n, math.inf)

    def resample(self, ids: list[int]) -> None:
        """Sample every wheel of the members ``ids`` where its hub is now; write it in."""
        L = self.lanes
        L.gather(ids)
        hx, hy = L.hub_arrays()
        self.friction.forget(ids)
        self.friction.sample(hx, hy, ids)
        for i in ids:
            for side in (0, 1):
                self.worlds.set_mu(i, side, float(self.friction.mu[i, side]))
        self.mu = L.live_mu(self.friction)

    def run(self, n: int, ids: list[int]) -> None:
        """Take ``n`` physics steps of the members ``ids``; period means of loads, forces."""
        L = self.lanes
        on: Any = True if len(ids) == self._size else L.mask(ids)
        # (fresh lists of the templates: their entries are replaced, never changed in place)
        sums, hit, zero = self._zero[:], self._false[:], self._zero
        fsum = (zero[:], zero[:]) if self.contact is not None else _NO_FORCES
        patchy = self.patchy and not all(self._uniform[i] for i in ids)
        if patchy:
            start_x, start_y = L.hub_arrays()
        done = 0
        while done < n:
            k = min(HISTORY, n - done)
            if done:
                L.gather(ids)
            if self.contact is None:
                self._chunk_coulomb(k, ids, sums, hit, patchy)
            else:
                with L.quiet():
                    self._chunk_tire(k, ids, on if on is True else on[:, None], sums, hit, fsum)
            done += k
        L.gather(ids)
        if on is True:
            self.normal, self.hit = list(map(truediv, sums, repeat(n))), hit
            if self.contact is not None:
                self.forces_x = list(map(truediv, fsum[0], repeat(n)))
                self.forces_y = list(map(truediv, fsum[1], repeat(n)))
        else:
            keep = on[:, None]

            def kept(new: Lane, old: Lane) -> Lane:
                return [np.where(keep, a, b) for a, b in zip(new, old, strict=True)]

            self.normal = kept([s / n for s in sums], self.normal)
            self.hit = kept(hit, self.hit)
            if self.contact is not None:
                self.forces_x = kept([f / n for f in fsum[0]], self.forces_x)
                self.forces_y = kept([f / n for f in fsum[1]], self.forces_y)
        if patchy:
            end_x, end_y = L.hub_arrays()
            moved = np.hypot(end_x - start_x, end_y - start_y).max(axis=1) / n
            self.moved[ids] = moved[ids]

    def _chunk_coulomb(self, k: int, ids: list[int], sums: Lane, hit: Lane, patchy: bool) -> None:
        fr, w, uniform = self.friction, self.worlds, self._uniform
        fast, slow = ids, []
        if patchy:
            # Whole periods where no hub can reach a patch edge: ground without patches, or
            # headroom well beyond the last period's travel (checked afterwards from the hub
            # histories, rolled back and redone step by step if a hub did get that far).
            hx, hy = self.lanes.hub_arrays()
            need = self.caution * (k * self.moved + 1e-4)
            room = fr.headroom(hx, hy).min(axis=1) > need
            ok = room.tolist()
            short = [i for i in ids if not (uniform[i] or ok[i])]
            if short:
                # Sampled anew where the hubs are now, a short one may have room enough after
                # all: mu is mu_at below each hub either way, the physics the same.
                self._write_mu(fr.recenter(hx, hy, short))
                ok = (fr.headroom(hx, hy).min(axis=1) > need).tolist()
            fast = [i for i in ids if uniform[i] or ok[i]]
            slow = [i for i in ids if not (uniform[i] or ok[i])]
        check: list[int] = []  # the members whose whole period is checked (patchy ground)
        if patchy:
            check = [i for i in fast if not uniform[i]]
            w.save(check)
        w.step(fast, k)
        if patchy:
            if check:
                w.gather_history(fast)  # the check's, and the loads' below
                px, py = w.hub_history(check, w.last_steps(k)[check])
                stayed = fr.stayed(px, py, check).tolist()
                rolled = [i for i, ok in zip(check, stayed, strict=True) if not ok]
                w.restore(rolled)
                fast = [i for i in fast if i not in rolled]
                slow = sorted(slow + rolled)
                self.counts["rolled_back"] += len(rolled)
            self.counts["whole"] += len(fast)
            self.counts["single"] += len(slow)
        self.lanes.add_period_loads(k, fast, sums, hit, gathered=bool(check))
        if slow:
            self._one_by_one(k, slow, sums, hit)

    def _write_mu(self, changed: np.ndarray) -> None:
        """Write the sampler's ``mu`` into the models where ``changed`` (B, 2) says it moved."""
        mu, set_mu = self.friction.mu, self.worlds.set_mu
        for i, side in zip(*np.nonzero(changed), strict=True):
            set_mu(int(i), int(side), float(mu[i, side]))

    def _one_by_one(self, k: int, ids: list[int], sums: Lane, hit: Lane) -> None:
        """``k`` single physics steps, friction sampled and written before each."""
        L, w, fr = self.lanes, self.worlds, self.friction
        L.gather(ids)  # after a rollback
        on = L.mask(ids)
        keep = on if on is True else on[:, None]
        for _ in range(k):
            hx, hy = L.hub_arrays()
            self._write_mu(fr.sample(hx, hy, ids))
            w.step(ids, 1)
            L.gather(ids)
            f = [ops.where(keep, f, 0.0) for f in L.touch()]
            sums[:] = map(add, sums, f)
            hit[:] = map(or_, hit, map(gt, f, _ZERO))

    def _chunk_tire(
        self, k: int, ids: list[int], on: Any, sums: Lane, hit: Lane, fsum: tuple[Lane, Lane]
    ) -> None:
        """``k`` physics steps with the tyre model's forces, computed for all members each step."""
        L, contact, fr = self.lanes, self.contact, self.friction
        assert contact is not None
        r, dt, patchy = self._r, self.physics_dt, self.patchy
        rows = L.wrench_rows()
        fsum_x, fsum_y = fsum
        mu = self.mu
        fz = [ops.where(on, f, old) for f, old in zip(L.touch(), self._fz, strict=True)]
        for _ in range(k):
            body = L.body()
            if patchy:
                mu = L.sample_mu(fr, body, ids)
            F_x, F_y = contact.step(body, L.wheel_speeds(), r, fz, mu, dt, on, rows)
            L.step_wrenched(ids)
            L.gather(ids)
            fz = [ops.where(on, f, old) for f, old in zip(L.touch(), fz, strict=True)]
            sums[:] = map(add, sums, fz)
            hit[:] = map(or_, hit, map(gt, fz, _ZERO))
            fsum_x[:] = map(add, fsum_x, F_x)
            fsum_y[:] = map(add, fsum_y, F_y)
        self._fz, self.mu = fz, mu
