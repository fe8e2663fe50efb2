"""What a tuning study hands back: the held-out line, the table, the overlay and the plots.

The held-out verdict per scenario is the paired difference tuned - default of the objective
over the judging members (:func:`wmr_mj.experiments.statistics.paired`): *helped* when the
whole 95 % interval is below zero and no more tuned members diverged than default ones,
*hurt* when the interval is above zero or more tuned members diverged, otherwise *no clear
difference*.
"""

from __future__ import annotations

import json
import math
import warnings
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import numpy as np

from ..config.keys import toml_key
from . import statistics
from .cells import VALUE_DIGITS, cell


def verdicts(held_out: Mapping[str, Mapping[str, Any]], objective: str) -> dict[str, Any]:
    """Per scenario: the paired statistics of tuned - default and the verdict.

    Returns:
        ``{scenario: {"mean_diff", "ci95", "win_rate", "n", "diverged": [tuned, default],
        "verdict": "helped" | "hurt" | "no clear difference"}}``.
    """
    out: dict[str, Any] = {}
    for name, per in held_out.items():
        tuned = [m[objective] for m in per["tuned"]["members"]]
        default = [m[objective] for m in per["default"]["members"]]
        p = statistics.paired(
            np.array([np.nan if v is None else v for v in tuned], dtype=float),
            np.array([np.nan if v is None else v for v in default], dtype=float),
        )
        div = [sum(bool(m["diverged"]) for m in per[c]["members"]) for c in ("tuned", "default")]
        lo, hi = p["ci95"]
        if div[0] > div[1] or (math.isfinite(lo) and lo > 0):
            verdict = "hurt"
        elif math.isfinite(hi) and hi < 0 and div[0] <= div[1]:
            verdict = "helped"
        else:
            verdict = "no clear difference"
        out[name] = {**p, "diverged": div, "verdict": verdict}
    return out


def held_out_line(held_out: Mapping[str, Mapping[str, Any]], objective: str) -> str:
    """One line: did tuning help on the judging members, with each scenario's interval."""
    v = verdicts(held_out, objective)
    words = {x["verdict"] for x in v.values()}
    n = max((x["n"] for x in v.values()), default=0)
    if words == {"helped"}:
        head = "tuning helped"
    elif "hurt" in words:
        head = (
            "tuning did not help (worse on "
            + ", ".join(s for s, x in v.items() if x["verdict"] == "hurt")
            + ")"
        )
    else:
        head = "tuning did not clearly help"
    parts = []
    for name, x in v.items():
        lo, hi = x["ci95"]
        div = f", diverged {x['diverged'][0]} vs {x['diverged'][1]}" if any(x["diverged"]) else ""
        parts.append(f"{name} {x['verdict']}: {x['mean_diff']:+.3g} [{lo:+.3g}, {hi:+.3g}]{div}")
    return (
        f"held out ({n} judging members a scenario, tuned - default {objective}): "
        f"{head}; " + "; ".join(parts)
    )


def markdown(data: Mapping[str, Any]) -> str:
    """The study as a markdown report: the settings, the best, the held-out line, trials."""
    keys = list(data["space"])
    lines = [
        f"# Tuning {data['controller']} on {', '.join(data['scenarios'])}",
        "",
        f"Objective: mean {data['objective']} over {data['members']} tuning members a scenario "
        f"(members {data['tuning_members'][0]}..{data['tuning_members'][1]}), divided by "
        f"the loaded parameters' on the same members, averaged over the scenarios (1.0: "
        f"as loaded). Sampler {data['sampler']}, seed {data['seed']}, "
        f"{len(data['trials'])} trials in generations of {data['generation']}.",
        "",
    ]
    best = data["best"]
    if best is not None:
        objective = cell(best["objective"], VALUE_DIGITS)
        lines += [f"Best: trial {best['number']}, objective {objective}", ""]
        lines += ["| key | tuned | space |", "|---|---|---|"]
        for k in keys:
            tuned = cell(best["params"].get(k), VALUE_DIGITS)
            lines.append(f"| `{k}` | {tuned} | `{data['space'][k]}` |")
        lines.append("")
    else:
        lines += ["No feasible trial.", ""]
    lines += [data["held_out_line"], ""]
    head = ["trial", "objective", "feasible", *[k.rsplit(".", 1)[-1] for k in keys]]
    lines += ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    for t in data["trials"]:
        cells = [str(t["number"]), cell(t["objective"], VALUE_DIGITS), cell(bool(t["feasible"]))]
        cells += [cell(t["params"].get(k), VALUE_DIGITS) for k in keys]
        lines.append("| " + " | ".join(cells) + " |")
    return "\n".join(lines) + "\n"


def _toml(value: Any) -> str:
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, int):
        return str(value)
    if isinstance(value, float):
        return repr(value)
    return json.dumps(str(value))


def overlay(data: Mapping[str, Any], command: str, version: str) -> str:
    """The TOML overlay of the best parameters (tuned keys only) with its header comments.

    Raises:
        ValueError: the study has no feasible trial.
    """
    best = data["best"]
    if best is None:
        raise ValueError("no feasible trial")
    feasible = sum(t["feasible"] for t in data["trials"])
    head = [
        f"# {command}",
        f"# wmr_mj {version}",
        f"# trials: {len(data['trials'])} ({feasible} feasible), best trial {best['number']}",
        f"# best objective: {best['objective']:.6g} (1.0: the parameters as loaded)",
        f"# {data['held_out_line']}",
    ]
    body = [f"{toml_key(k)} = {_toml(v)}" for k, v in best["params"].items()]
    return "\n".join(head + body) + "\n"


def plots(study: Any, folder: Path) -> list[Path]:
    """Optuna's optimization history and parameter importances as PNGs in ``folder``."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    import optuna
    from optuna.visualization import matplotlib as ovm

    folder.mkdir(parents=True, exist_ok=True)
    with_values = [t for t in study.get_trials(deepcopy=False) if t.value is not None]
    out = []
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", optuna.exceptions.ExperimentalWarning)
        axes = [("history.png", ovm.plot_optimization_history(study))]
        if len(with_values) >= 2:  # PED-ANOVA: no scikit-learn needed
            evaluator = optuna.importance.PedAnovaImportanceEvaluator()
            axes.append(("importances.png", ovm.plot_param_importances(study, evaluator=evaluator)))
    for name, ax in axes:
        figure: Any = ax.figure
        figure.savefig(folder / name, dpi=120, bbox_inches="tight")
        plt.close(figure)
        out.append(folder / name)
    return out
