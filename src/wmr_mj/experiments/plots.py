"""Pictures of ensembles (extra ``plots``): every member's error per controller."""

from __future__ import annotations

import math
from collections.abc import Mapping
from pathlib import Path
from typing import Any

from ..errors import InputError
from .report import LABELS, MAIN_METRIC


def require_matplotlib(flag: str) -> None:
    """Raise :class:`InputError` naming ``flag`` unless matplotlib is installed."""
    try:
        import matplotlib  # noqa: F401
    except ImportError:
        raise InputError(
            f"{flag}: needs matplotlib; install the plots extra (pip install 'wmr_mj[plots]')"
        ) from None


def member_plot(
    path: str | Path,
    results: Mapping[str, Mapping[str, Mapping[str, Any]]],
    title: str = "",
    metric: str = MAIN_METRIC,
) -> None:
    """A strip plot per scenario of every member's ``metric`` per controller, as a PNG.

    Beside each controller's members: the mean with its 95 % interval; the nominal member
    ringed, diverged members crossed.
    """
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    import numpy as np

    from ..atomic import atomic_path

    names = list(results)
    cols = min(4, len(names)) or 1
    rows = math.ceil(len(names) / cols) or 1
    fig, axes = plt.subplots(rows, cols, figsize=(3.6 * cols, 3.0 * rows), squeeze=False)
    rng = np.random.default_rng(0)  # jitter only: the same picture every time
    for ax, scenario in zip(axes.flat, names, strict=False):
        per = results[scenario]
        seen: list[float] = []
        for i, entry in enumerate(per.values()):
            values = np.array(
                [np.nan if m[metric] is None else m[metric] for m in entry["members"]], float
            )
            diverged = np.array([bool(m["diverged"]) for m in entry["members"]])
            x = i + rng.uniform(-0.18, 0.18, values.size)
            seen.extend(values[np.isfinite(values) & (values > 0)].tolist())
            ax.scatter(x[~diverged], values[~diverged], s=9, alpha=0.55, color=f"C{i}", lw=0)
            ax.scatter(x[diverged], values[diverged], s=16, marker="x", color="k", lw=0.8)
            ax.scatter([i], [values[0]], s=40, facecolors="none", edgecolors="k", lw=0.8)
            s = entry["summary"][metric]
            lo, hi = s["ci95"]
            if lo is not None and hi is not None and np.isfinite([lo, hi]).all():
                # max(0, .): a point interval sits a rounding error off the mean
                below, above = max(0.0, s["mean"] - lo), max(0.0, hi - s["mean"])
                ax.errorbar(
                    i + 0.32, s["mean"], yerr=[[below], [above]], fmt="_", color="k",
                    capsize=3, lw=1,
                )  # fmt: skip
        ax.set_xticks(range(len(per)), list(per), rotation=35, ha="right", fontsize=7)
        ax.set_title(scenario, fontsize=9)
        if seen and max(seen) > 5 * min(seen):  # a log axis only where the spread needs it
            ax.set_yscale("log")
        ax.tick_params(axis="y", labelsize=7)
        ax.grid(True, axis="y", which="both", alpha=0.25)
    for ax in list(axes.flat)[len(names) :]:
        ax.set_visible(False)
    axes[0][0].set_ylabel(LABELS[metric], fontsize=8)
    fig.suptitle(
        f"{title}: every member (dots; x diverged; ring: nominal), mean and 95 % CI (bar)",
        fontsize=9,
    )
    fig.tight_layout()
    with atomic_path(Path(path)) as tmp:
        fig.savefig(tmp, format="png", dpi=110)
    plt.close(fig)
