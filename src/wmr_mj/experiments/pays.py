"""Where compensation pays: a family's per-draw paired differences, binned along its keys.

Each draw of a family is one paired comparison: controller minus baseline on the same draw
(lower is better). Along one varied key the draws are cut into bins of nearly equal count
by the key's value (a choice key: one bin a value) and each bin gets the mean difference and
its 95 % BCa bootstrap interval (:func:`.statistics.paired`); two keys give a 2-D map, each
cell the draws in one bin of both. A bin whose interval holds 0 has no resolved effect.
The numbers come from the compare JSON alone (each member's ``"draw"`` and metrics).
"""

from __future__ import annotations

import itertools
import math
from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np

from . import statistics

BINS = 4
"""Bins along one key (quantiles of its drawn values)."""
MAP_BINS = 3
"""Bins along each key of a 2-D map."""


def varied_keys(members: Sequence[Mapping[str, Any]]) -> list[str]:
    """The drawn keys whose value is a number or a string and differs between members."""
    if not members or "draw" not in members[0]:
        return []
    out = []
    for key, value in members[0]["draw"].items():
        if isinstance(value, bool) or not isinstance(value, int | float | str):
            continue
        if len({repr(m["draw"][key]) for m in members}) > 1:
            out.append(key)
    return out


def bin_members(values: Sequence[Any], bins: int) -> list[tuple[str, list[int]]]:
    """The members' indices cut into bins by their value: ``[(label, indices), ...]``.

    Numbers: ``bins`` bins of nearly equal count in order of value (ties kept together, so
    there may be fewer; no more than one a distinct value), labelled ``lo..hi`` (the values'
    range in the bin) or the value. Anything else: one bin a value, in order of first
    appearance.
    """
    if not values:
        return []
    if not all(isinstance(v, int | float) and not isinstance(v, bool) for v in values):
        groups: dict[str, list[int]] = {}
        for i, v in enumerate(values):
            groups.setdefault(str(v), []).append(i)
        return list(groups.items())
    order = sorted(range(len(values)), key=lambda i: (values[i], i))
    if len(set(values)) <= bins:  # few values (an integer count): one bin a value
        out = [[i for i in order if values[i] == v] for v in sorted(set(values))]
    else:
        n = len(order)
        cuts = [round(n * j / bins) for j in range(bins + 1)]
        out = []
        for a, b in itertools.pairwise(cuts):
            part = order[a:b]
            while out and part and values[part[0]] == values[out[-1][-1]]:
                out[-1].append(part.pop(0))  # ties stay together, in the bin before
            if part:
                out.append(part)
    return [(_label(values[p[0]], values[p[-1]]), p) for p in out]


def _label(lo: Any, hi: Any) -> str:
    return f"{lo:.3g}" if lo == hi else f"{lo:.3g}..{hi:.3g}"


def _cell(diffs: tuple[np.ndarray, np.ndarray], idx: Sequence[int]) -> dict[str, Any]:
    a, b = diffs
    p = statistics.paired(a[list(idx)], b[list(idx)])
    lo, hi = p["ci95"]
    holds_zero = not (math.isfinite(lo) and math.isfinite(hi)) or lo <= 0.0 <= hi
    return {"n": p["n"], "mean_diff": p["mean_diff"], "ci95": [lo, hi], "holds_zero": holds_zero}


def _values(members: Sequence[Mapping[str, Any]], metric: str) -> np.ndarray:
    return np.array([math.nan if m[metric] is None else float(m[metric]) for m in members])


def along(
    members: Sequence[Mapping[str, Any]],
    baseline: Sequence[Mapping[str, Any]],
    key: str,
    metric: str,
    bins: int = BINS,
) -> list[dict[str, Any]]:
    """The paired difference (members minus baseline) in bins of ``key``'s drawn value.

    Returns:
        ``[{"bin": label, "n", "mean_diff", "ci95": [lo, hi], "holds_zero"}, ...]``.
    """
    diffs = (_values(members, metric), _values(baseline, metric))
    keyed = [m["draw"][key] for m in members]
    return [{"bin": label, **_cell(diffs, idx)} for label, idx in bin_members(keyed, bins)]


def grid(
    members: Sequence[Mapping[str, Any]],
    baseline: Sequence[Mapping[str, Any]],
    keys: tuple[str, str],
    metric: str,
    bins: int = MAP_BINS,
) -> dict[str, Any]:
    """A 2-D map of the paired difference: bins of ``keys[0]`` (rows) by ``keys[1]``.

    Returns:
        ``{"keys": [k0, k1], "rows": [labels], "cols": [labels], "cells": [[cell, ...], ...]}``
        with each cell as in :func:`along` (``n`` 0 and NaN where no draw falls).
    """
    diffs = (_values(members, metric), _values(baseline, metric))
    rows = bin_members([m["draw"][keys[0]] for m in members], bins)
    cols = bin_members([m["draw"][keys[1]] for m in members], bins)
    cells = [[_cell(diffs, sorted(set(r) & set(c))) for _, c in cols] for _, r in rows]
    return {
        "keys": list(keys),
        "rows": [label for label, _ in rows],
        "cols": [label for label, _ in cols],
        "cells": cells,
    }


def effects(
    entry: Mapping[str, Mapping[str, Any]],
    baseline: str,
    metric: str,
    map_keys: tuple[str, str] | None = None,
) -> dict[str, Any]:
    """Every controller's binned effect against ``baseline`` on one family's results.

    Args:
        entry: one family's compare JSON (``{controller: {"members": [...], ...}}``).
        baseline: the controller the others are paired against.
        metric: the compared metric.
        map_keys: two drawn keys for a 2-D map, or None.

    Returns:
        ``{"baseline", "metric", "along": {controller: {key: bins}}, "map": {controller:
        grid}}`` (``map`` only with ``map_keys``).
    """
    base = entry[baseline]["members"]
    keys = varied_keys(base)
    out: dict[str, Any] = {"baseline": baseline, "metric": metric, "along": {}}
    for c, e in entry.items():
        if c == baseline:
            continue
        out["along"][c] = {k: along(e["members"], base, k, metric) for k in keys}
        if map_keys is not None:
            out.setdefault("map", {})[c] = grid(e["members"], base, map_keys, metric)
    return out
