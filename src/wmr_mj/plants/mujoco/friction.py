"""Friction below each wheel of a batch: resampled only when a hub passes the nearest patch edge.

Sampling :meth:`Terrain.mu_at <wmr_mj.plants.terrain.Terrain.mu_at>` below every hub before
every physics step would cost a patch scan per wheel and step. Instead each wheel remembers
where it was last sampled and how far that point was from the nearest patch boundary: while
the hub stays closer than that to the sample point, no patch can have been entered or left,
so ``mu`` is the one sampled (exactly ``mu_at`` below the hub, not an approximation).
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from ..terrain import Terrain, TerrainIndex


class FrictionSampler:
    """Friction under both wheels of B members, each member on its own terrain.

    Attributes:
        mu: friction below each wheel at its last sample, (B, 2).
        uniform: members whose terrain has no patches (B,) bool: their ``mu`` never changes.
    """

    def __init__(self, terrains: Sequence[Terrain]) -> None:
        self._index = [TerrainIndex(t) for t in terrains]
        n = len(terrains)
        self.mu = np.full((n, 2), np.nan)
        self.uniform = np.array([not t.patches for t in terrains])
        # Per wheel: the last sample point (m) and its squared clearance (m^2); 0 forces a
        # sample at the first call.
        self._sx = np.zeros((n, 2))
        self._sy = np.zeros((n, 2))
        self._c2 = np.zeros((n, 2))

    def sample(
        self, hx: np.ndarray, hy: np.ndarray, members: Sequence[int] | np.ndarray
    ) -> np.ndarray:
        """Update ``mu`` of the ``members`` (indices) for hubs at ``(hx, hy)`` (B, 2) m.

        Returns:
            (B, 2) bool: where ``mu`` changed (the caller writes it into the model).
        """
        if len(members) == len(self.mu):  # every member: no fancy indexing (the tyre steps)
            need = (hx - self._sx) ** 2 + (hy - self._sy) ** 2 >= self._c2
        else:
            need = np.zeros(self.mu.shape, dtype=bool)
            sub = (hx[members] - self._sx[members]) ** 2 + (hy[members] - self._sy[members]) ** 2
            need[members] = sub >= self._c2[members]
        changed = np.zeros_like(need)
        for i, j in zip(*np.nonzero(need), strict=True):
            old = self.mu[i, j]
            changed[i, j] = self._take(i, j, float(hx[i, j]), float(hy[i, j])) != old
        return changed

    def _take(self, i: int, j: int, px: float, py: float) -> float:
        """Sample member ``i``'s wheel ``j`` at ``(px, py)`` (m) and remember where; its mu."""
        mu, clear = self._index[i].mu_and_clearance(px, py)
        self._sx[i, j], self._sy[i, j], self._c2[i, j] = px, py, clear * clear
        self.mu[i, j] = mu
        return mu

    def sample_wheel(self, i: int, j: int, px: float, py: float) -> float:
        """:meth:`sample` of member ``i``'s wheel ``j`` at ``(px, py)`` (m), on floats: its ``mu``.

        The same test and update as :meth:`sample`, for a lone run's tyre steps.
        """
        dx, dy = px - float(self._sx[i, j]), py - float(self._sy[i, j])
        if dx * dx + dy * dy >= float(self._c2[i, j]):  # x * x: numpy's square of an array
            return self._take(i, j, px, py)
        return float(self.mu[i, j])

    def recenter(self, hx: np.ndarray, hy: np.ndarray, members: Sequence[int]) -> np.ndarray:
        """Sample the ``members``' wheels anew at their hubs ``(hx, hy)`` (B, 2) m.

        The clearance is measured from there, so a hub that has used up the room its old
        sample point left gets whatever room it has now. ``mu`` is ``mu_at`` below the hub
        either way.

        Returns:
            (B, 2) bool: where ``mu`` changed (the caller writes it into the model).
        """
        self._c2[list(members)] = 0.0
        return self.sample(hx, hy, members)

    def forget(self, members: Sequence[int] | np.ndarray) -> None:
        """Make the next :meth:`sample` of the ``members`` (indices) sample unconditionally."""
        self._c2[members] = 0.0
        self.mu[members] = np.nan

    def stayed(self, hx: np.ndarray, hy: np.ndarray, members: list[int]) -> np.ndarray:
        """Whether each member's hub points ``(hx, hy)`` (n, k, 2) all lay within its clearance.

        The points come from MuJoCo's own hub positions, which may differ from the plant's
        in the last bit: a relative margin of 1e-9 keeps the answer on the safe side.

        Returns:
            (n,) bool, one a member of ``members``.
        """
        sx, sy, c2 = self._sx[members], self._sy[members], self._c2[members]
        d2 = (hx - sx[:, None, :]) ** 2 + (hy - sy[:, None, :]) ** 2
        return np.all(d2 < c2[:, None, :] * (1.0 - 1e-9), axis=(1, 2))

    def headroom(self, hx: np.ndarray, hy: np.ndarray) -> np.ndarray:
        """Distance each hub can still move before a resample, (B, 2) m (negative: past it)."""
        return np.sqrt(self._c2) - np.hypot(hx - self._sx, hy - self._sy)

    def mu_below(self, hx: np.ndarray, hy: np.ndarray) -> np.ndarray:
        """Friction at the floor points ``(hx, hy)`` (B, 2), without moving the sample points."""
        out = self.mu.copy()
        far = (hx - self._sx) ** 2 + (hy - self._sy) ** 2 >= self._c2
        for i, j in zip(*np.nonzero(far), strict=True):
            out[i, j] = self._index[i].mu_at(float(hx[i, j]), float(hy[i, j]))
        return out
