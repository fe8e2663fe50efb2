"""The trace: its channels, the writer that fills it, the result of a run.

:func:`sample` is the one place that says which value goes into which channel, in which order;
:data:`CHANNELS` is read off it. The truth's channels are the fields of
:class:`wmr_mj.types.Truth`, by name and in their order: a new truth field is a new channel.
A run's trace is one (channels, periods) float64 buffer whose
rows are the channels; ``Run.trace`` maps each channel to its row (a view).
:class:`TraceWriter` collects the samples of every member of a batch a block of periods at a
time and hands out each member's trace (so far, for observers; at the end, cut to the
periods it ran).
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass, field, fields
from typing import Any

import numpy as np

from ..scenario import Scenario
from ..types import INTERNAL_CHANNELS, BatchMeasurement, BatchRef, Measurement, RefSample, Truth

BLOCK_ONE = 512
"""Control periods of a lone member's samples collected before they go into its trace."""

BLOCK_MANY = 64
"""The same for a batch: (periods, channels, members) stays small beside the cache (1.3 MB
at 64 members) however many members there are."""


def sample(
    t: Any,
    truth: Any,
    ref: Any,
    error: tuple[Any, Any, Any],
    torques: tuple[Any, Any],
    meas: Any,
    internals: Sequence[Any],
) -> tuple[Any, ...]:
    """One control period's sample, channel by channel (floats, or (B,) arrays but ``t``).

    Args:
        t: the period's time, s.
        truth: the plant's truth (:class:`wmr_mj.types.Truth`, of floats or (B,) arrays).
        ref: the reference sample.
        error: ``(e_x, e_y, e_theta)``, the tracking error of eq. (13).
        torques: ``(tau_L, tau_R)`` commanded, N m.
        meas: what the controllers read.
        internals: the controllers' internals in :data:`INTERNAL_CHANNELS` order, then the
            channels they declared (the writer's ``extra``).
    """
    return (
        t, *truth, ref.x_r, ref.y_r, ref.theta_r, ref.v_r, ref.omega_r, *error, *torques,
        meas.psi_L, meas.psi_R, *internals,
    )  # fmt: skip


class _Names:
    """Stands in for a record whose every field is its own name."""

    def __getattr__(self, name: str) -> str:
        return name


CHANNELS: tuple[str, ...] = sample(
    "t", Truth._fields, _Names(), ("e_x", "e_y", "e_theta"), ("tau_L", "tau_R"), _Names(),
    INTERNAL_CHANNELS,
)  # fmt: skip
"""Trace channels, SI units (:data:`wmr_mj.sim.export.UNITS`). Truth: the fields of
:class:`wmr_mj.types.Truth` (``contact_*`` as 1.0/0.0). Reference: x_r..omega_r; e_*: the
tracking error. Measurement: psi_* (encoder rates).
Controller: tau_* (commanded, saturated), and the common internals (NaN where a controller
has none). A run's trace has after these the channels its controller declared."""


_TRUTH_ROWS = slice(1, 1 + len(Truth._fields))
"""The rows of the truth's fields, in their order (a channel is named after its field)."""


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


class TraceWriter:
    """The traces of a batch, filled a sample (one control period of every member) at a time.

    A batch of one takes samples of floats into a flat list; a larger batch takes samples of
    (B,) arrays (``t`` a float) into a (periods, channels, B) block. Either goes into the
    members' buffers a block at a time: one numpy conversion a block, not a strided column
    write every period.

    A plant that computes its truth a block at a time (``truth``: its ``truth_block``) gives
    each sample without its truth (:func:`sample` of an empty truth) and the inputs of its
    truth (``extra``) instead; the truth channels are filled from them when the block goes
    into the buffers.

    Args:
        lengths: each member's periods (the buffer's columns).
        truth: the plant's ``truth_block``, or None (the samples hold the truth itself).
        inputs: how many values :meth:`write` takes in ``extra`` (with ``truth``).
        extra: the channels the batch's controllers declared, after :data:`CHANNELS`.

    Attributes:
        channels: the buffers' rows: :data:`CHANNELS`, then ``extra``.
    """

    def __init__(
        self,
        lengths: Sequence[int],
        truth: Callable[[np.ndarray], Sequence[Any]] | None = None,
        inputs: int = 0,
        extra: Sequence[str] = (),
    ) -> None:
        self.channels: tuple[str, ...] = (*CHANNELS, *extra)
        C = self._C = len(self.channels)
        self.size = len(lengths)
        self.bufs = [np.full((C, int(n)), np.nan) for n in lengths]
        self.lengths = [int(n) for n in lengths]
        self.written = 0
        """Periods written so far (in the buffers or in the block)."""
        self._k0 = 0
        self._truth = truth
        T = len(Truth._fields)
        # with a truth block, a sample has no truth: t, then the channels after the truth's
        self._rest = 1 + T if truth is not None else 1
        self._width = C - T + inputs if truth is not None else C
        """Values a lone member's sample holds."""
        if self.size == 1:
            self._flat: list[Any] = []
            self._extend = self._flat.extend
            self.write = self._write_floats
        else:
            # a batch's block keeps a row for each channel: the truth's are filled at flush
            rows = C + (inputs if truth is not None else 0)
            self._block = np.full((BLOCK_MANY, rows, self.size), np.nan)
            self.write = self._write_arrays

    def _write_floats(self, row: tuple[Any, ...], extra: Sequence[Any] = ()) -> None:
        """Take one period's sample of floats (see :func:`sample`) and its truth inputs."""
        self._extend(row)
        self._extend(extra)
        self.written += 1
        if self.written - self._k0 == BLOCK_ONE:
            self.flush()

    def _write_arrays(self, row: tuple[Any, ...], extra: Sequence[Any] = ()) -> None:
        """Take one period's sample of (B,) arrays (see :func:`sample`) and its truth inputs."""
        blk = self._block[self.written - self._k0]
        blk[0] = row[0]
        C = self._C
        blk[self._rest : C] = row[1:]  # each a (B,) array (ClosedLoop.step): one copy
        if extra:
            blk[C:] = extra
        self.written += 1
        if self.written - self._k0 == BLOCK_MANY:
            self.flush()

    def flush(self) -> None:
        """Move the collected samples into the members' buffers."""
        k0, k = self._k0, self.written
        if k == k0:
            return
        C, truth = self._C, self._truth
        if self.size == 1:
            buf = self.bufs[0]
            flat = np.fromiter(self._flat, np.float64, len(self._flat))
            rows = flat.reshape(k - k0, self._width).T  # (width, periods)
            if truth is None:
                buf[:, k0:k] = rows[:C]
            else:  # rows: t, the channels after the truth's, the truth's inputs
                rest = C - self._rest
                buf[0, k0:k] = rows[0]
                buf[self._rest : C, k0:k] = rows[1 : 1 + rest]
                buf[_TRUTH_ROWS, k0:k] = truth(rows[1 + rest :])
            self._flat.clear()
        else:
            block = self._block[: k - k0]
            if truth is not None:  # (periods, inputs, B) -> (inputs, periods, B)
                fields = truth(block[:, C:].transpose(1, 0, 2))
                block[:, _TRUTH_ROWS] = np.stack(fields, axis=1)
            # every channel of a row is written each period: no need to clear the block
            for i, buf in enumerate(self.bufs):
                stop = min(k, self.lengths[i])
                if stop > k0:
                    buf[:, k0:stop] = block[: stop - k0, :C, i].T
        self._k0 = k

    def buffer(self, member: int) -> np.ndarray:
        """Member ``member``'s (channels, periods) buffer, flushed up to :attr:`written`."""
        self.flush()
        return self.bufs[member]

    def trace(
        self, member: int, used: int, keep: Sequence[str] | None = None
    ) -> dict[str, np.ndarray]:
        """Member ``member``'s trace of its first ``used`` periods (the rest freed).

        Args:
            member: the member's index.
            used: the periods it ran.
            keep: the channels its trace holds, in :attr:`channels` order (None: all).
        """
        buf = self.buffer(member)
        if used < buf.shape[1]:
            buf = buf[:, :used].copy()
        channels = self.channels
        if keep is None or len(keep) == len(channels):
            return {c: buf[i] for i, c in enumerate(channels)}
        wanted = set(keep)
        return {c: buf[i] for i, c in enumerate(channels) if c in wanted}


_MEAS_FIELDS = tuple(f.name for f in fields(BatchMeasurement))[1:]
_REF_FIELDS = tuple(f.name for f in fields(BatchRef))[1:]


def take_measurement(meas: BatchMeasurement, idx: slice | None) -> Any:
    """Members ``idx`` of a batch measurement (all for None); one member as floats."""
    if idx is None:
        return meas
    if idx.stop - idx.start == 1:
        i = idx.start
        return Measurement(meas.t, *(getattr(meas, f)[i].item() for f in _MEAS_FIELDS))
    return BatchMeasurement(meas.t, *(getattr(meas, f)[idx] for f in _MEAS_FIELDS))


def take_ref(ref: BatchRef, idx: slice | None) -> Any:
    """Members ``idx`` of a batch reference sample (all for None); one member as floats."""
    if idx is None:
        return ref
    if idx.stop - idx.start == 1:
        i = idx.start
        return RefSample(ref.t, *(getattr(ref, f)[i].item() for f in _REF_FIELDS))
    return BatchRef(ref.t, *(getattr(ref, f)[idx] for f in _REF_FIELDS))


def as_batch(meas: Measurement) -> BatchMeasurement:
    """One member's measurement as a batch of one ((1,) arrays)."""
    return BatchMeasurement(meas.t, *(np.array([getattr(meas, f)]) for f in _MEAS_FIELDS))


def as_scalar(meas: BatchMeasurement) -> Measurement:
    """A batch of one's measurement as floats."""
    return Measurement(meas.t, *(getattr(meas, f)[0].item() for f in _MEAS_FIELDS))
