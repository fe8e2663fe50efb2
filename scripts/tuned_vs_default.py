"""Tables of tuned against default parameters from two ``wmr-mj compare --json`` files.

Run: ``python scripts/tuned_vs_default.py DEFAULT.json TUNED.json [--metric M] [--out PAGE.md]``.

Both files must come from the same scenarios and members (a suite run twice, once with the
``tune --params-out`` overlays). For every scenario and controller in both: the paired
difference tuned - default over the members (mean and its 95 % interval, the share of
members where tuned is better, ties counting half), and the members that diverged in each.
Then, within each file, every controller against ``uncompensated`` (the question the suites
ask: does compensation help?), paired the same way. A diverged member is left out of a
pair's mean and counted apart. Metric values in metres are shown in mm.
"""

from __future__ import annotations

import argparse
import json
import math
import sys
from pathlib import Path
from typing import Any

from wmr_mj.experiments.statistics import paired

BASELINE = "uncompensated"


def load(path: str) -> dict[str, dict[str, Any]]:
    """The per-scenario, per-controller results of a compare JSON."""
    try:
        data = json.loads(Path(path).read_text(encoding="utf-8"))
    except (OSError, ValueError) as exc:
        raise SystemExit(f"{path}: cannot read a compare JSON ({exc})") from None
    if not isinstance(data, dict):
        raise SystemExit(f"{path}: expected a compare JSON (scenario -> controller -> results)")
    return data


def values(result: dict[str, Any], metric: str) -> tuple[list[float], int]:
    """Each member's ``metric`` (NaN for a diverged member) and the members diverged."""
    out, diverged = [], 0
    for m in result["members"]:
        v = m.get(metric)
        bad = bool(m.get("diverged")) or v is None
        diverged += bool(m.get("diverged"))
        out.append(math.nan if bad else float(v))
    return out, diverged


def cell(stats: dict[str, Any], scale: float) -> str:
    """``mean [lo, hi]`` of a paired comparison, scaled."""
    if stats["n"] == 0:
        return "n/a"
    lo, hi = stats["ci95"]
    return f"{stats['mean_diff'] * scale:+.1f} [{lo * scale:+.1f}, {hi * scale:+.1f}]"


def verdict(stats: dict[str, Any]) -> str:
    """``better`` / ``worse`` when the interval excludes 0, else ``no clear difference``."""
    if stats["n"] == 0:
        return "n/a"
    lo, hi = stats["ci95"]
    return "better" if hi < 0 else ("worse" if lo > 0 else "no clear difference")


def tuned_table(default: dict[str, Any], tuned: dict[str, Any], metric: str, scale: float) -> str:
    """Markdown: tuned - default for every scenario and controller in both files."""
    rows = [
        f"| scenario | controller | tuned - default, {metric} [95 %] | tuned better (share) | "
        "diverged (default, tuned) | verdict |",
        "|---|---|---|---|---|---|",
    ]
    for scenario, ctrls in default.items():
        for name, res in ctrls.items():
            other = tuned.get(scenario, {}).get(name)
            if other is None:
                continue
            a, div_a = values(other, metric)
            b, div_b = values(res, metric)
            if len(a) != len(b):
                raise SystemExit(f"{scenario}/{name}: {len(b)} default members, {len(a)} tuned")
            st = paired(a, b)
            wins = "n/a" if st["n"] == 0 else f"{st['win_rate']:.2f} of {st['n']}"
            rows.append(
                f"| `{scenario}` | `{name}` | {cell(st, scale)} | {wins} | {div_b}, {div_a} | "
                f"{verdict(st)} |"
            )
    return "\n".join(rows)


def baseline_table(results: dict[str, Any], metric: str, scale: float) -> str:
    """Markdown: every controller - ``uncompensated``, paired, within one file."""
    rows = [
        f"| scenario | controller | - {BASELINE}, {metric} [95 %] | diverged (it, {BASELINE}) "
        "| verdict |",
        "|---|---|---|---|---|",
    ]
    for scenario, ctrls in results.items():
        if BASELINE not in ctrls:
            continue
        base, div_base = values(ctrls[BASELINE], metric)
        for name, res in ctrls.items():
            if name == BASELINE:
                continue
            mine, div = values(res, metric)
            st = paired(mine, base)
            rows.append(
                f"| `{scenario}` | `{name}` | {cell(st, scale)} | {div}, {div_base} | "
                f"{verdict(st)} |"
            )
    return "\n".join(rows)


def main(argv: list[str] | None = None) -> int:
    """Print (or write) the tables; exit 2 on unreadable input."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("default", help="compare JSON at the default parameters")
    parser.add_argument("tuned", help="compare JSON with the tuned overlays")
    parser.add_argument("--metric", default="rms_position_error_m")
    parser.add_argument("--out", help="markdown file to write (default: standard output)")
    args = parser.parse_args(argv)
    try:
        default, tuned = load(args.default), load(args.tuned)
    except SystemExit as exc:
        print(exc, file=sys.stderr)
        return 2
    scale = 1000.0 if args.metric.endswith("_m") else 1.0
    unit = " (mm)" if scale == 1000.0 else ""
    text = "\n\n".join(
        [
            f"### Tuned - default{unit}",
            tuned_table(default, tuned, args.metric, scale),
            f"### Against `{BASELINE}`, default parameters{unit}",
            baseline_table(default, args.metric, scale),
            f"### Against `{BASELINE}`, tuned parameters{unit}",
            baseline_table(tuned, args.metric, scale),
        ]
    )
    if args.out:
        Path(args.out).write_text(text + "\n", encoding="utf-8")
    else:
        print(text)
    return 0


if __name__ == "__main__":
    sys.exit(main())
