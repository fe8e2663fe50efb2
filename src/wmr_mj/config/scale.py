"""Scale guards: what a scenario will cost, estimated at load, against fixed budgets.

The trace is preallocated as ``(channels, periods)`` float64, so its size is known before the
run; the physics steps bound the run's time. A scenario over either budget is refused at load
with the figure it would need, instead of ending in a ``MemoryError`` or running for days.
"""

from __future__ import annotations

import functools
import math
import os
from typing import Any

TRACE_CHANNELS = 64
"""Upper bound of the trace's channels (``wmr_mj.sim.CHANNELS`` has 41; a test keeps the bound
above it), so the estimate needs no import of the loop."""

MAX_PHYSICS_STEPS = 1_000_000_000
"""Most physics steps a run may take, settling included: about 1.5 h of bare ``mj_step`` and
7 h of closed loop at this robot's 5.5 and 26 us a step (docs/performance.md)."""

MEMORY_FRACTION = 0.5
"""Share of the memory available at load that one run's trace may take: the rest is for the
recording's copy, the metrics' temporaries and everything else on the machine."""

FALLBACK_MEMORY = 8 * 2**30
"""Memory assumed available where the system does not say, bytes."""


def periods(s: Any) -> float:
    """Control periods of a run of scenario ``s`` (what the loop preallocates); inf if absurd."""
    ratio = s.duration / s.plant.control_dt
    return max(1, round(ratio)) if math.isfinite(ratio) else math.inf


def trace_bytes(s: Any) -> float:
    """Upper bound of the bytes of ``s``'s trace: channels x periods x 8."""
    return TRACE_CHANNELS * periods(s) * 8


def physics_steps(s: Any) -> float:
    """Physics steps of a run of ``s``, the MuJoCo plant's settling before ``t = 0`` included."""
    from ..plants import plant_kind

    settle = plant_kind(s.plant.kind).settle_time(s)
    return (s.duration + settle) / s.plant.physics_dt


@functools.cache
def available_memory() -> int:
    """Memory available to a new allocation, bytes (Linux MemAvailable; else free pages)."""
    try:
        with open("/proc/meminfo", encoding="ascii") as f:
            for line in f:
                if line.startswith("MemAvailable:"):
                    return int(line.split()[1]) * 1024
    except (OSError, ValueError, IndexError):
        pass
    try:
        return os.sysconf("SC_AVPHYS_PAGES") * os.sysconf("SC_PAGE_SIZE")
    except (OSError, ValueError, AttributeError):
        return FALLBACK_MEMORY


def trace_budget() -> int:
    """Bytes one run's trace may take: :data:`MEMORY_FRACTION` of the memory available."""
    return int(MEMORY_FRACTION * available_memory())


def gib(n: float) -> str:
    """``n`` bytes in GiB for a message."""
    return f"{n / 2**30:.3g} GiB"
