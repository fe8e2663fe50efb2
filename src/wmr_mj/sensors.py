"""Sensor models between the plant and the controller: noise, encoder quantisation, rate, latency.

With the defaults the sensors are ideal and :meth:`Sensors.read` returns the plant's own
measurement object. One :class:`Sensors` serves a batch: each member has its own options and
its own generator, seeded by its scenario, so its draws do not depend on the batch (six
standard normals a control period, drawn a block of periods at a time).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from .errors import require
from .types import BatchMeasurement

MAX_ENCODER_COUNTS = 2**32
"""Most encoder counts a wheel revolution: the finest encoders made (32-bit single-turn
absolute ones). A finer step than ``2 pi / 2**32`` rad would sink below a float's resolution
of the wheel angle a long run reaches, and quantise nothing."""


@dataclass(frozen=True)
class SensorParams:
    """Sensor options (all zero: ideal sensors).

    Attributes:
        pose_noise: standard deviation of white noise on measured x and y, m.
        heading_noise: standard deviation of noise on measured theta, rad.
        velocity_noise: standard deviation of noise on measured xdot and ydot, m/s.
        gyro_noise: standard deviation of noise on the yaw rate, rad/s.
        encoder_counts: encoder counts per wheel revolution; 0 means a perfect encoder.
            With counts, angles are quantised and rates are the quantised angle's change
            over one control period.
        rate: pose/velocity sensor rate, Hz; 0 means every control period. Between
            updates the controller sees the last sample (encoders and gyro are not held).
        latency: delay of every measurement, s; rounded to whole control periods.
    """

    pose_noise: float = 0.0
    heading_noise: float = 0.0
    velocity_noise: float = 0.0
    gyro_noise: float = 0.0
    encoder_counts: int = 0
    rate: float = 0.0
    latency: float = 0.0

    def __post_init__(self) -> None:
        for key in (
            "pose_noise",
            "heading_noise",
            "velocity_noise",
            "gyro_noise",
            "rate",
            "latency",
        ):
            value = getattr(self, key)
            require(math.isfinite(value) and value >= 0, key, "a number >= 0", value)
        require(
            0 <= self.encoder_counts <= MAX_ENCODER_COUNTS,
            "encoder_counts",
            f"an integer in 0..{MAX_ENCODER_COUNTS} (0: a perfect encoder)",
            self.encoder_counts,
        )

    @property
    def ideal(self) -> bool:
        """True when every option is off."""
        return self == SensorParams()


_FIELDS = ("x", "y", "theta", "xdot", "ydot", "yaw_rate", "phi_L", "phi_R", "psi_L", "psi_R")
_DRAW_BLOCK = 256  # control periods of noise drawn at once (the stream is the same)


class Sensors:
    """Turns the plant's ideal measurements of a batch into what the controllers read.

    Args:
        params: the sensor options of each member.
        control_dt: control period, s.
        seeds: seed of each member's noise generator.
    """

    def __init__(
        self, params: Sequence[SensorParams], control_dt: float, seeds: Sequence[int]
    ) -> None:
        self.params = list(params)
        B = len(self.params)
        self._noisy = np.array([not p.ideal for p in self.params])
        self.ideal = not self._noisy.any()
        self._dt = control_dt
        self._rngs = [np.random.default_rng(seed) for seed in seeds]
        self._noise = np.zeros((_DRAW_BLOCK, 6, B))
        self._delay = np.array([round(p.latency / control_dt) for p in self.params])
        self._hold_every = np.array(
            [max(1, round(1.0 / (p.rate * control_dt))) if p.rate else 1 for p in self.params]
        )
        std = [("pose_noise",) * 2 + ("heading_noise",) + ("velocity_noise",) * 2 + ("gyro_noise",)]
        self._std = np.array([[getattr(p, key) for key in std[0]] for p in self.params]).T  # (6, B)
        cpr = np.array([p.encoder_counts for p in self.params], dtype=np.float64)
        self._quantised = cpr > 0
        self._q = np.where(self._quantised, 2.0 * math.pi / np.where(cpr > 0, cpr, 1.0), 1.0)
        self._depth = int(self._delay.max()) + 1
        self._history = np.zeros((self._depth, len(_FIELDS), B))
        self._held = np.zeros((5, B))
        self._prev_phi = np.zeros((2, B))
        self._count = 0

    def read(self, meas: BatchMeasurement) -> BatchMeasurement:
        """The measurement the controllers see now, from the plant's ideal one.

        Called once a control period, in order: the sensors keep state (hold, delay, encoders).
        """
        if self.ideal:
            return meas
        k = self._count
        self._count += 1
        j = k % _DRAW_BLOCK
        if j == 0:
            for i, rng in enumerate(self._rngs):
                if self._noisy[i]:
                    self._noise[:, :, i] = rng.standard_normal((_DRAW_BLOCK, 6))
        noise = self._noise[j] * self._std  # (6, B)
        noisy = self._noisy
        pose = np.array([meas.x, meas.y, meas.theta, meas.xdot, meas.ydot])
        fresh = (k % self._hold_every == 0) | (k == 0)
        update = noisy & fresh
        self._held = np.where(update, pose + noise[:5], self._held)
        pose = np.where(noisy, self._held, pose)
        phi = np.array([meas.phi_L, meas.phi_R])
        psi = np.array([meas.psi_L, meas.psi_R])
        quant = self._quantised & noisy
        q = self._q
        phi_q = q * np.floor(phi / q)
        psi_q = (phi_q - self._prev_phi) / self._dt if k else np.zeros_like(psi)
        self._prev_phi = phi_q
        phi = np.where(quant, phi_q, phi)
        psi = np.where(quant, psi_q, psi)
        yaw_rate = np.where(noisy, meas.yaw_rate + noise[5], meas.yaw_rate)
        now = np.concatenate((pose, yaw_rate[None], phi, psi))  # (10, B), _FIELDS order
        depth = self._depth
        self._history[k % depth] = now
        delay = self._delay
        if delay.any():
            # a member delayed by d sees the sample of max(0, k - d) (its first at the start)
            back = np.maximum(k - delay, 0) % depth
            now = np.where(noisy, self._history[back, :, np.arange(len(delay))].T, now)
        return BatchMeasurement(meas.t, *now)
