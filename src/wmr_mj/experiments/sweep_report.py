"""A sweep's markdown table and its figures, read from the sweep JSON alone.

Each point's results follow the compare JSON of ``docs/formats.md``: per controller the nominal
member's metrics, and with an ensemble a ``summary`` (``mean``, ``ci95`` per metric,
``rate`` and ``ci95`` for ``diverged``) and ``paired`` statistics. Where a point has no
summary (one member) its nominal value stands alone, without a band.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

from .cells import cell, estimate

PLOT_METRICS = (
    ("rms_position_error_m", "RMS position error (m)"),
    ("max_position_error_m", "max position error (m)"),
    ("rms_heading_error_rad", "RMS heading error (rad)"),
    ("effort_Nm2s", "effort (N² m² s)"),
    ("saturation_fraction", "time at the torque limit (fraction)"),
    ("diverged", "divergence rate"),
)
"""The metrics a sweep draws, one figure each: ``(key, axis label)``."""

TABLE_METRICS = ("rms_position_error_m", "max_position_error_m", "diverged")


def _entry(per: Mapping[str, Any], metric: str) -> tuple[float, float, float]:
    """``(value, ci low, ci high)`` of ``metric``: the ensemble mean or the nominal value."""
    stats = per.get("summary", {}).get(metric)
    if stats is not None:
        value = stats.get("rate", stats.get("mean"))
        lo, hi = stats.get("ci95") or (None, None)
    else:
        value, lo, hi = per.get(metric), None, None
    return tuple(math.nan if v is None else float(v) for v in (value, lo, hi))  # type: ignore[return-value]


def _controllers(data: Mapping[str, Any]) -> list[str]:
    first = next(iter(data["points"][0]["results"].values()))
    return list(first)


def _value_text(v: Any) -> str:
    return f"{v:g}" if isinstance(v, float) else str(v)


def markdown_table(data: Mapping[str, Any], baseline: str | None = None) -> str:
    """The sweep as a markdown table: a row per point and controller.

    Columns: the axes' values, the controller, mean and 95 % interval of the position errors
    and the divergence rate, and with ``baseline`` (a controller of the sweep) the paired
    mean difference of RMS position error against it and the win rate.
    """
    axes = list(data["axes"])
    metric_heads = ["rms pos [m]", "max pos [m]", "diverged"]
    head = [*axes, "controller", *metric_heads]
    if baseline:
        head += [f"rms pos − {baseline} [m]", f"wins vs {baseline}"]
    lines = ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    for point in data["points"]:
        (per_controller,) = point["results"].values()
        for controller, per in per_controller.items():
            cells = [_value_text(point["overrides"][k]) for k in axes]
            cells.append(controller)
            for m in TABLE_METRICS:
                value, lo, hi = _entry(per, m)
                cells.append(estimate(value, (lo, hi)))
            if baseline:
                paired = per.get("paired", {}).get(baseline, {}).get("rms_position_error_m")
                if controller == baseline or paired is None:
                    cells += ["", ""]
                else:
                    ci = paired.get("ci95") or (None, None)
                    cells += [estimate(paired["mean_diff"], ci), cell(paired["win_rate"])]
            lines.append("| " + " | ".join(cells) + " |")
    return "\n".join(lines) + "\n"


def plot_files(folder: Path, scenario: str) -> list[Path]:
    """The PNG paths :func:`write_plots` writes: ``FOLDER/SCENARIO_METRIC.png``."""
    return [folder / f"{scenario}_{metric}.png" for metric, _ in PLOT_METRICS]


def write_plots(data: Mapping[str, Any], files: Sequence[Path], title: str) -> None:
    """One PNG per metric of :data:`PLOT_METRICS`, against the first axis.

    A line per controller (and line style per value of any further axis), with its 95 %
    band where the points have an ensemble summary.

    Raises:
        ImportError: matplotlib (the ``plots`` extra) is not installed.
    """
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from ..atomic import atomic_path

    axes = list(data["axes"])
    xs = list(data["axes"][axes[0]])
    numeric = all(isinstance(x, int | float) and not isinstance(x, bool) for x in xs)
    pos = [float(x) for x in xs] if numeric else list(range(len(xs)))
    rest = sorted({tuple(_value_text(p["overrides"][k]) for k in axes[1:]) for p in data["points"]})
    controllers = _controllers(data)
    for (metric, label), path in zip(PLOT_METRICS, files, strict=True):
        fig, ax = plt.subplots(figsize=(6.4, 4.0))
        drawn: list[float] = []
        for ci, controller in enumerate(controllers):
            for ri, others in enumerate(rest):
                series = []
                for x in xs:
                    point = next(
                        p
                        for p in data["points"]
                        if p["overrides"][axes[0]] == x
                        and tuple(_value_text(p["overrides"][k]) for k in axes[1:]) == others
                    )
                    (per_controller,) = point["results"].values()
                    series.append(_entry(per_controller[controller], metric))
                value, lo, hi = (list(col) for col in zip(*series, strict=True))
                where = ", ".join(f"{k}={v}" for k, v in zip(axes[1:], others, strict=True))
                name = f"{controller} ({where})" if others else controller
                dash = ["-", "--", ":", "-."][ri % 4]
                drawn += [v for v in value if math.isfinite(v)]
                ax.plot(pos, value, marker="o", ms=3, label=name, color=f"C{ci}", ls=dash)
                ax.fill_between(pos, lo, hi, color=f"C{ci}", alpha=0.18, lw=0)
        if drawn and min(drawn) > 0 and max(drawn) > 30 * min(drawn):
            ax.set_yscale("log")  # errors from millimetres to metres: each decade readable
        ax.set(xlabel=axes[0], ylabel=label, title=title)
        if not numeric:
            ax.set_xticks(pos, [_value_text(x) for x in xs])
        ax.grid(alpha=0.3)
        ax.legend(fontsize=8)
        fig.tight_layout()
        with atomic_path(path) as tmp:
            fig.savefig(tmp, format="png", dpi=100)
        plt.close(fig)
