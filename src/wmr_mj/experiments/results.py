"""The compare JSON of ``docs/formats.md`` from every member's metrics.

:func:`compare_results`: per scenario and controller the nominal member's metrics at the
top, ``members``, ``summary`` and ``paired`` (against every other controller of the
scenario); :func:`diverged_counts` reads the divergences back out of it. The runs that give
the metrics are :mod:`.comparison`'s.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np

from ..metrics import METRIC_NAMES
from . import statistics

SUMMARY_METRICS: tuple[str, ...] = METRIC_NAMES[: METRIC_NAMES.index("diverged")]
"""Metrics summarised over the members: the tracking and effort figures, the ones before
``diverged`` in :data:`~wmr_mj.metrics.METRIC_NAMES` (``diverged`` gets a rate instead; the
run's times and step count are not outcomes)."""
PAIRED_METRICS: tuple[str, ...] = (
    "rms_position_error_m",
    "max_position_error_m",
    "rms_heading_error_rad",
    "effort_Nm2s",
)
"""Metrics compared member by member between controllers."""


def compare_results(
    metrics: Mapping[str, Mapping[str, Sequence[Mapping[str, Any]]]],
) -> dict[str, dict[str, dict[str, Any]]]:
    """The compare JSON of ``docs/formats.md`` from every member's metrics.

    Args:
        metrics: ``{scenario: {controller: [metrics of member 0, member 1, ...]}}``; every
            controller of a scenario has the same members.

    Returns:
        ``{scenario: {controller: {<member 0's metrics>, "members": [...], "summary": {...},
        "paired": {other controller: {metric: {"mean_diff", "ci95", "win_rate", "n"}}}}}}``.
    """
    out: dict[str, dict[str, dict[str, Any]]] = {}
    for scenario, per in metrics.items():
        sizes = {c: len(m) for c, m in per.items()}
        if len(set(sizes.values())) > 1:
            raise ValueError(f"{scenario}: controllers have different members: {sizes}")
        columns = {
            c: {k: np.array([_number(m[k]) for m in ms]) for k in METRIC_NAMES}
            for c, ms in per.items()
        }
        out[scenario] = {}
        for c, ms in per.items():
            col = columns[c]
            summary: dict[str, Any] = {k: statistics.summary(col[k]) for k in SUMMARY_METRICS}
            summary["diverged"] = statistics.rate(col["diverged"].astype(bool))
            pairs = {
                other: {k: statistics.paired(col[k], columns[other][k]) for k in PAIRED_METRICS}
                for other in per
                if other != c
            }
            out[scenario][c] = {
                **dict(ms[0]),
                "members": [dict(m) for m in ms],
                "summary": summary,
                "paired": pairs,
            }
    return out


def _number(value: Any) -> float:
    return float("nan") if value is None else float(value)


def diverged_counts(
    results: Mapping[str, Mapping[str, Mapping[str, Any]]],
) -> list[tuple[str, str, int, int]]:
    """``(scenario, controller, diverged, members)`` where any member diverged (compare JSON in)."""
    out = []
    for scenario, per in results.items():
        for controller, entry in per.items():
            members = entry["members"]
            n = sum(bool(m["diverged"]) for m in members)
            if n:
                out.append((scenario, controller, n, len(members)))
    return out
