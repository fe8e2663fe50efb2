"""Tables of a comparison: the nominal members' metrics and the ensembles' statistics.

Metric labels are defined here once (:data:`LABELS`); tables, reports and plots take them
from here, and every cell's text from :mod:`.cells`.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any

from .cells import cell, estimate

LABELS: dict[str, str] = {
    "rms_position_error_m": "rms pos [m]",
    "max_position_error_m": "max pos [m]",
    "rms_heading_error_rad": "rms head [rad]",
    "final_position_error_m": "final pos [m]",
    "settling_time_s": "settling [s]",
    "effort_Nm2s": "effort [N²m²s]",
    "saturation_fraction": "sat",
    "slip_estimate_rms_error": "slip err",
    "diverged": "diverged",
    "sim_time_s": "sim time [s]",
    "wall_time_s": "wall time [s]",
    "physics_steps": "physics steps",
}
"""Column label of every metric, unit in brackets."""
NOMINAL_COLUMNS = (
    "rms_position_error_m",
    "max_position_error_m",
    "rms_heading_error_rad",
    "effort_Nm2s",
    "saturation_fraction",
    "slip_estimate_rms_error",
    "diverged",
)
"""Metrics of the nominal member's table."""
MAIN_METRIC = "rms_position_error_m"
"""The metric the ensemble table and the plots rank by."""


def _row(cells: Sequence[str]) -> str:
    return "| " + " | ".join(cells) + " |"


def _head(cells: Sequence[str]) -> list[str]:
    return [_row(cells), "|" + "---|" * len(cells)]


def nominal_table(results: Mapping[str, Mapping[str, Mapping[str, Any]]]) -> str:
    """The nominal members (member 0) as a markdown table: a row per scenario and controller."""
    lines = _head(["scenario", "controller", *[LABELS[k] for k in NOMINAL_COLUMNS]])
    for scenario, per in results.items():
        for controller, m in per.items():
            lines.append(_row([scenario, controller, *[cell(m[k]) for k in NOMINAL_COLUMNS]]))
    return "\n".join(lines) + "\n"


def _baseline(per: Mapping[str, Any], preferred: str) -> str | None:
    if preferred in per:
        return preferred
    return next(iter(per), None)


def ensemble_table(
    results: Mapping[str, Mapping[str, Mapping[str, Any]]],
    baseline: str = "uncompensated",
    metric: str = MAIN_METRIC,
) -> str:
    """The ensembles as a markdown table: a row per scenario and controller.

    Columns: members, the metric's mean with its 95 % interval, median and p90, the max
    position error's mean, the divergence count with its 95 % interval, and the paired
    difference against ``baseline`` (mean, 95 % interval) with the win rate.
    """
    label = LABELS[metric]
    lines = _head(
        [
            "scenario",
            "controller",
            "n",
            f"{label} mean [95 % CI]",
            "median",
            "p90",
            f"{LABELS['max_position_error_m']} mean",
            "diverged [95 % CI]",
            f"minus {baseline} [95 % CI]",
            "win rate",
        ]
    )
    for scenario, per in results.items():
        base = _baseline(per, baseline)
        for controller, entry in per.items():
            s = entry["summary"][metric]
            d = entry["summary"]["diverged"]
            pair = entry["paired"].get(base, {}).get(metric) if base != controller else None
            diff = estimate(pair["mean_diff"], pair["ci95"]) if pair else "-"
            lines.append(
                _row(
                    [
                        scenario,
                        controller,
                        str(d["n"]),
                        estimate(s["mean"], s["ci95"]),
                        cell(s["median"]),
                        cell(s["p90"]),
                        cell(entry["summary"]["max_position_error_m"]["mean"]),
                        estimate(f"{d['count']}/{d['n']}", d["ci95"]),
                        diff,
                        cell(pair["win_rate"]) if pair else "-",
                    ]
                )
            )
    return "\n".join(lines) + "\n"


def markdown_report(
    results: Mapping[str, Mapping[str, Mapping[str, Any]]],
    title: str,
    failures: Sequence[str] = (),
    baseline: str = "uncompensated",
) -> str:
    """A report: the ensemble table, the nominal table, and the failed gates."""
    parts = [
        f"# {title}\n",
        "Ensembles (95 % intervals: BCa bootstrap of the mean, exact binomial for rates; "
        "win rate: share of members where the controller beats the baseline, ties half):\n",
        ensemble_table(results, baseline),
        "Nominal members (member 0):\n",
        nominal_table(results),
    ]
    if failures:
        parts.append("Failed expectations:\n\n" + "".join(f"- FAIL {f}\n" for f in failures))
    return "\n".join(parts)


def families_markdown(families: Sequence[Any]) -> str:
    """What each family of a comparison draws: its base, seed and every varied dimension."""
    if not families:
        return ""
    lines = ["", "## Families", ""]
    for f in families:
        lines += [f"`{f.name}`: draws of `{f.base}` (seed {f.seed}). {f.description}", ""]
        lines += _head(["key", "drawn from"])
        lines += [_row([f"`{k}`", text]) for k, text in f.ranges().items()]
        lines.append("")
    return "\n".join(lines)
