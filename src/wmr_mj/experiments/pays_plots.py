"""Pictures of where compensation pays (extra ``plots``): effects along keys, 2-D maps."""

from __future__ import annotations

import math
from collections.abc import Mapping
from pathlib import Path
from typing import Any


def _safe(text: str) -> str:
    return "".join(ch if ch.isalnum() or ch in "-_" else "_" for ch in text)


def along_plot(path: Path, family: str, data: Mapping[str, Any]) -> None:
    """One panel a varied key: each controller's binned mean difference and 95 % interval."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from ..atomic import atomic_path

    controllers = list(data["along"])
    keys = list(next(iter(data["along"].values()), {}))
    cols = min(3, len(keys)) or 1
    rows = math.ceil(len(keys) / cols) or 1
    fig, axes = plt.subplots(rows, cols, figsize=(4.2 * cols, 3.0 * rows), squeeze=False)
    for ax, key in zip(axes.flat, keys, strict=False):
        for i, c in enumerate(controllers):
            bins = data["along"][c][key]
            x = [j + (i - (len(controllers) - 1) / 2) * 0.12 for j in range(len(bins))]
            y = [b["mean_diff"] for b in bins]
            lo = [max(0.0, b["mean_diff"] - b["ci95"][0]) for b in bins]
            hi = [max(0.0, b["ci95"][1] - b["mean_diff"]) for b in bins]
            ax.errorbar(x, y, yerr=[lo, hi], fmt="o", ms=3, capsize=2, lw=1, label=c)
        labels = [b["bin"] for b in data["along"][controllers[0]][key]]
        ax.set_xticks(range(len(labels)), labels, rotation=25, ha="right", fontsize=7)
        ax.axhline(0.0, color="k", lw=0.6)
        ax.set_title(key, fontsize=9)
        ax.tick_params(axis="y", labelsize=7)
        ax.grid(True, axis="y", alpha=0.25)
    for ax in list(axes.flat)[len(keys) :]:
        ax.set_visible(False)
    axes[0][0].set_ylabel(f"{data['metric']} minus {data['baseline']}", fontsize=8)
    axes[0][0].legend(fontsize=7)
    fig.suptitle(f"{family}: paired difference per bin, mean and 95 % CI", fontsize=9)
    fig.tight_layout()
    with atomic_path(path) as tmp:
        fig.savefig(tmp, format="png", dpi=110)
    plt.close(fig)


def map_plot(path: Path, family: str, controller: str, data: Mapping[str, Any]) -> None:
    """The 2-D map of one controller: mean difference a cell, ``~0`` where the CI holds 0."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    import numpy as np

    from ..atomic import atomic_path

    g = data["map"][controller]
    values = np.array([[c["mean_diff"] for c in row] for row in g["cells"]], float)
    finite = values[np.isfinite(values)]
    span = float(np.max(np.abs(finite))) if finite.size else 1.0
    fig, ax = plt.subplots(figsize=(5.0, 4.0))
    image = ax.imshow(values, cmap="RdBu_r", vmin=-span, vmax=span, origin="lower")
    for i, row in enumerate(g["cells"]):
        for j, cell in enumerate(row):
            text = "-" if cell["n"] == 0 else f"{cell['mean_diff']:+.3g}\nn={cell['n']}"
            if cell["n"] and cell["holds_zero"]:
                text = f"~0\n({cell['mean_diff']:+.2g})"
            ax.text(j, i, text, ha="center", va="center", fontsize=7)
    ax.set_xticks(range(len(g["cols"])), g["cols"], fontsize=7)
    ax.set_yticks(range(len(g["rows"])), g["rows"], fontsize=7)
    ax.set_xlabel(g["keys"][1], fontsize=8)
    ax.set_ylabel(g["keys"][0], fontsize=8)
    fig.colorbar(image, ax=ax, label=data["metric"])
    ax.set_title(
        f"{family}: {controller} - {data['baseline']}\n(~0: the 95 % CI holds 0)", fontsize=9
    )
    fig.tight_layout()
    with atomic_path(path) as tmp:
        fig.savefig(tmp, format="png", dpi=110)
    plt.close(fig)


def plot_paths(folder: Path, family: str, controllers: list[str], mapped: bool) -> list[Path]:
    """The files :func:`along_plot` and :func:`map_plot` write for one family, in order."""
    out = [folder / f"{_safe(family)}_along.png"]
    if mapped:
        out += [folder / f"{_safe(family)}_map_{_safe(c)}.png" for c in controllers]
    return out
