"""Suites: named sets of scenarios, an ensemble design, and gates on ensemble statistics.

A suite (``suites.toml`` in the package) lists scenarios and controllers, how many
``members`` each scenario's ensemble has, an optional ``[NAME.ensemble]`` table of
perturbations applied to every scenario of the suite (as ``ensemble.KEY`` overrides), and
expectations, each with a ``why``. One expectation is one of:

* ``{scenario, controller, metric, max = X, stat = S}``: the statistic ``S`` of the metric
  over the members is at most ``X``; ``S`` is ``"mean"`` (the default), ``"median"``,
  ``"p90"``, ``"ci_hi"`` (upper end of the mean's 95 % interval), ``"worst"`` (the largest
  member) or ``"nominal"`` (member 0);
* ``{scenario, controller, metric = "diverged", rate_max = R}``: at most the share ``R`` of
  the members diverged;
* ``{scenario, controller, metric, baseline, diff_max = S, diff_rel = F}``: the upper end of
  the 95 % interval of the paired mean difference (controller minus baseline) is at most
  ``S + F x`` the baseline's mean (``F`` defaults to 0; ``S`` in the metric's units);
* ``{scenario, controller, metric, baseline, win_rate_min = W}``: the controller is better
  (lower) than the baseline on at least the share ``W`` of the members (ties count half).
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass, field
from importlib import resources
from pathlib import Path
from typing import Any

from ..config.ensemble import EnsembleParams
from ..config.tomlfile import read_toml
from ..errors import InputError
from ..metrics import METRIC_NAMES
from ..scenario import to_dataclass
from .results import PAIRED_METRICS, SUMMARY_METRICS

DEFAULT_CONTROLLERS = ("paper", "paper_tc", "uncompensated", "no_dob", "kanayama_pi")
STATS = ("mean", "median", "p90", "ci_hi", "worst", "nominal")
KINDS = ("max", "rate_max", "diff_max", "win_rate_min")


@dataclass(frozen=True)
class Expectation:
    """One gate of a suite (see the module docstring)."""

    scenario: str
    controller: str
    metric: str
    why: str
    max: float | None = None
    stat: str = "mean"
    rate_max: float | None = None
    baseline: str | None = None
    diff_max: float | None = None
    diff_rel: float = 0.0
    win_rate_min: float | None = None

    def check(self, results: Mapping[str, Mapping[str, Mapping[str, Any]]]) -> str | None:
        """None when met, else one line naming scenario, controller, metric and the numbers.

        Args:
            results: the compare JSON (:func:`wmr_mj.experiments.results.compare_results`)
                keyed by the scenario as the suite names it.
        """
        entry = results[self.scenario][self.controller]
        head = f"{self.scenario} / {self.controller} / {self.metric}"
        if self.rate_max is not None:
            d = entry["summary"]["diverged"]
            if not d["rate"] <= self.rate_max:
                return (
                    f"{head}: {d['count']} of {d['n']} members diverged, rate {d['rate']:.3g} > "
                    f"{self.rate_max:g} ({self.why})"
                )
            return None
        if self.max is not None:
            value = _statistic(entry, self.metric, self.stat)
            if not _finite(value) or not value <= self.max:
                return f"{head}: {self.stat} {_num(value)} > {self.max:.4g} ({self.why})"
            return None
        assert self.baseline is not None  # the loader requires it for these kinds
        pair = entry["paired"][self.baseline][self.metric]
        if self.win_rate_min is not None:
            w = pair["win_rate"]
            if not _finite(w) or not w <= 1 or not w >= self.win_rate_min:
                return (
                    f"{head}: win rate against {self.baseline} {_num(w)} < "
                    f"{self.win_rate_min:g} over {pair['n']} members ({self.why})"
                )
            return None
        base = results[self.scenario][self.baseline]["summary"][self.metric]["mean"]
        bound = float(self.diff_max or 0.0) + self.diff_rel * (base if _finite(base) else 0.0)
        hi = pair["ci95"][1]
        if not _finite(hi) or not hi <= bound:
            lo = pair["ci95"][0]
            return (
                f"{head}: mean of {self.controller} - {self.baseline} {_num(pair['mean_diff'])} "
                f"[{_num(lo)}, {_num(hi)}] over {pair['n']} members, upper end > "
                f"{self.diff_max:g} + {self.diff_rel:g} x {_num(base)} = {bound:.4g} ({self.why})"
            )
        return None


def _finite(value: Any) -> bool:
    return isinstance(value, int | float) and math.isfinite(value)


def _num(value: Any) -> str:
    return f"{value:.4g}" if _finite(value) else "none"


def _statistic(entry: Mapping[str, Any], metric: str, stat: str) -> Any:
    if stat == "nominal":
        return entry[metric]
    if stat == "worst":
        values = [m[metric] for m in entry["members"] if _finite(m[metric])]
        return max(values) if values else None
    s = entry["summary"][metric]
    return s["ci95"][1] if stat == "ci_hi" else s[stat]


@dataclass(frozen=True)
class Suite:
    """A named set of scenarios, controllers, an ensemble design and expectations.

    Attributes:
        members: members per scenario (draws per family); None keeps each one's own.
        ensemble: ``ensemble.KEY`` overrides applied to every scenario of the suite.
        families: families (bundled names or paths) judged like the scenarios, on their
            draws; an expectation names one as its ``scenario``.
    """

    name: str
    description: str
    scenarios: tuple[str, ...]
    controllers: tuple[str, ...]
    expectations: tuple[Expectation, ...]
    members: int | None = None
    ensemble: Mapping[str, Any] = field(default_factory=dict)
    families: tuple[str, ...] = ()

    def overrides(self) -> dict[str, Any]:
        """The suite's ensemble design as dotted overrides of a scenario."""
        out = {f"ensemble.{k}": v for k, v in self.ensemble.items()}
        if self.members is not None:
            out["ensemble.members"] = self.members
        return out


def suites_file() -> Path:
    """The bundled suites file."""
    return Path(str(resources.files("wmr_mj") / "suites.toml"))


def _expectation(item: Any, where: str, file: str, controllers: tuple[str, ...]) -> Expectation:
    for key in ("scenario", "controller", "metric", "why"):
        if not isinstance(item, dict) or key not in item:
            raise InputError(f"{file}: {where}.{key}: missing; every expectation needs it")
    e: Expectation = to_dataclass(Expectation, item, where, file)
    if e.metric not in METRIC_NAMES:
        raise InputError(
            f"{file}: {where}.metric: expected one of: {', '.join(METRIC_NAMES)}, got {e.metric!r}"
        )
    kinds = [k for k in KINDS if item.get(k) is not None]
    if len(kinds) != 1:
        raise InputError(
            f"{file}: {where}: expected exactly one of {', '.join(KINDS)}, got "
            f"{', '.join(kinds) or 'none'}"
        )
    kind = kinds[0]
    if e.stat not in STATS:
        raise InputError(f"{file}: {where}.stat: expected one of: {', '.join(STATS)}")
    if kind == "rate_max" and (e.metric != "diverged" or not 0 <= e.rate_max <= 1):  # type: ignore[operator]
        raise InputError(f"{file}: {where}: rate_max goes with metric diverged, in [0, 1]")
    if kind == "max" and e.metric not in SUMMARY_METRICS and e.stat != "nominal":
        raise InputError(
            f"{file}: {where}.metric: max with stat {e.stat} needs one of: "
            f"{', '.join(SUMMARY_METRICS)}"
        )
    if kind in ("diff_max", "win_rate_min"):
        if e.baseline is None:
            raise InputError(f"{file}: {where}.baseline: missing; {kind} compares against it")
        if e.metric not in PAIRED_METRICS:
            raise InputError(
                f"{file}: {where}.metric: {kind} needs one of: {', '.join(PAIRED_METRICS)}"
            )
    elif e.baseline is not None:
        raise InputError(f"{file}: {where}.baseline: goes with diff_max or win_rate_min")
    for c in (e.controller, e.baseline):
        if c is not None and c not in controllers:
            raise InputError(
                f"{file}: {where}: names controller {c!r} that the suite does not run "
                f"({', '.join(controllers)})"
            )
    return e


@dataclass(frozen=True)
class SuiteTable:
    """A suite's table in ``suites.toml``, key by key (checked by the scenario loader's rules).

    Attributes:
        description: one line.
        scenarios: bundled names or paths.
        families: bundled family names or paths.
        controllers: registered controller names.
        members: members per scenario (None: each scenario's own).
        ensemble: ``[ensemble]`` keys applied to every scenario.
        expect: the expectations' tables.
    """

    description: str = ""
    scenarios: tuple[str, ...] = ()
    families: tuple[str, ...] = ()
    controllers: tuple[str, ...] = DEFAULT_CONTROLLERS
    members: int | None = None
    ensemble: Any = None
    expect: tuple[Any, ...] = ()


def load_suite(name: str, path: Path | None = None) -> Suite:
    """Load suite ``name`` from ``path`` (default: the bundled suites file).

    Raises:
        InputError: the file or the suite is malformed (one line naming file, key, expected).
    """
    path = path or suites_file()
    file = path.name
    raw = read_toml(path)
    if name not in raw:
        raise InputError(f"{file}: unknown suite {name!r}; expected one of: {', '.join(raw)}")
    t: SuiteTable = to_dataclass(SuiteTable, raw[name], name, file)
    design = t.ensemble or {}
    to_dataclass(EnsembleParams, design, f"{name}.ensemble", file)  # checks keys and ranges
    if t.members is not None:
        to_dataclass(EnsembleParams, {"members": t.members}, name, file)
    expectations = []
    for i, item in enumerate(t.expect):
        e = _expectation(item, f"{name}.expect[{i}]", file, t.controllers)
        if e.scenario not in t.scenarios + t.families:
            raise InputError(
                f"{file}: {name}.expect[{i}].scenario: {e.scenario!r} is not one of the "
                "suite's scenarios or families"
            )
        expectations.append(e)
    return Suite(
        name,
        t.description,
        t.scenarios,
        t.controllers,
        tuple(expectations),
        t.members,
        dict(design),
        t.families,
    )


def check(suite: Suite, results: Mapping[str, Mapping[str, Mapping[str, Any]]]) -> list[str]:
    """Every failed expectation of ``suite`` as one line (results keyed as the suite names)."""
    return [f for e in suite.expectations if (f := e.check(results)) is not None]
