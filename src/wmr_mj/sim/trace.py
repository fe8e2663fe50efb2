"""The trace: its channels, the result of a run, and the samples' conversions.

A run's trace is one (channels, periods) float64 buffer whose rows are the channels of
:data:`CHANNELS`; ``Run.trace`` maps each channel to its row (a view).
"""

from __future__ import annotations

from dataclasses import dataclass, field, fields
from typing import Any

import numpy as np

from ..scenario import Scenario
from ..types import INTERNAL_CHANNELS, BatchMeasurement, BatchRef, Measurement, RefSample

CHANNELS: tuple[str, ...] = (
    "t",
    "x", "y", "theta",
    "x_r", "y_r", "theta_r", "v_r", "omega_r",
    "e_x", "e_y", "e_theta",
    "v", "omega", "skid_u",
    "tau_L", "tau_R",
    "psi_L", "psi_R",
    "slip_L", "slip_R",
    "mu_L", "mu_R",
    "normal_L", "normal_R",
    "contact_L", "contact_R",
    "Fx_L", "Fx_R", "Fy_L", "Fy_R", "slip_angle_L", "slip_angle_R",
    *INTERNAL_CHANNELS,
)  # fmt: skip
"""Trace channels, SI units: see docs/comparisons.md. Truth: x..theta, v, omega, skid_u, slip_*,
mu_*, normal_*, contact_* (1.0/0.0), Fx_*, Fy_* (tangential wheel forces), slip_angle_*.
Measurement: psi_* (encoder rates). Controller: tau_* (commanded, saturated), and the internals
(NaN where a controller has none)."""

TRUTH_CHANNELS = (
    "x", "y", "theta", "v", "omega", "skid_u", "slip_L", "slip_R", "mu_L", "mu_R",
    "normal_L", "normal_R", "contact_L", "contact_R", "Fx_L", "Fx_R", "Fy_L", "Fy_R",
    "slip_angle_L", "slip_angle_R",
)  # fmt: skip
"""The channels taken from the truth, each the field of the same name."""

INDEX = {c: i for i, c in enumerate(CHANNELS)}
INTERNAL_ROWS = tuple(INDEX[c] for c in INTERNAL_CHANNELS)

_MEAS_FIELDS = tuple(f.name for f in fields(BatchMeasurement))[1:]
_REF_FIELDS = tuple(f.name for f in fields(BatchRef))[1:]


@dataclass
class Run:
    """The result of one simulation.

    Attributes:
        scenario: the scenario that was run.
        controller: the controller's registered name.
        trace: channel name -> array, all the same length (one sample per control period).
        metrics: name -> value, see :data:`wmr_mj.metrics.METRIC_NAMES`.
        diverged_reason: why the run stopped early, or None.
    """

    scenario: Scenario
    controller: str
    trace: dict[str, np.ndarray]
    metrics: dict[str, float | bool] = field(default_factory=dict)
    diverged_reason: str | None = None

    def to_frame(self) -> Any:
        """The trace as a pandas DataFrame (pandas needed): :func:`wmr_mj.sim.export.to_frame`."""
        from .export import to_frame

        return to_frame(self)

    def to_arrow(self) -> Any:
        """The trace as a pyarrow Table with units: see :func:`wmr_mj.sim.export.to_arrow`."""
        from .export import to_arrow

        return to_arrow(self)


def take_measurement(meas: BatchMeasurement, idx: np.ndarray | None) -> Any:
    """Members ``idx`` of a batch measurement (all for None); one member as floats."""
    if idx is None:
        return meas
    if len(idx) == 1:
        i = int(idx[0])
        return Measurement(meas.t, *(getattr(meas, f)[i].item() for f in _MEAS_FIELDS))
    return BatchMeasurement(meas.t, *(getattr(meas, f)[idx] for f in _MEAS_FIELDS))


def take_ref(ref: BatchRef, idx: np.ndarray | None) -> Any:
    """Members ``idx`` of a batch reference sample (all for None); one member as floats."""
    if idx is None:
        return ref
    if len(idx) == 1:
        i = int(idx[0])
        return RefSample(ref.t, *(getattr(ref, f)[i].item() for f in _REF_FIELDS))
    return BatchRef(ref.t, *(getattr(ref, f)[idx] for f in _REF_FIELDS))


def as_batch(meas: Measurement) -> BatchMeasurement:
    """One member's measurement as a batch of one ((1,) arrays)."""
    return BatchMeasurement(meas.t, *(np.array([getattr(meas, f)]) for f in _MEAS_FIELDS))


def as_scalar(meas: BatchMeasurement) -> Measurement:
    """A batch of one's measurement as floats."""
    return Measurement(meas.t, *(getattr(meas, f)[0].item() for f in _MEAS_FIELDS))
