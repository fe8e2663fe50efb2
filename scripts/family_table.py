"""Tables of the family study from its compare JSONs (``scripts/family_study.sh``).

Run: ``python scripts/family_table.py DIR [--family F] [--shifted S] [--out PAGE.md]``.

``DIR`` holds ``F.TAG.json`` and ``S.TAG.json`` for TAG ``default`` (every controller at its
defaults), ``mean`` and ``cvar0.2`` (every controller with its overlay tuned for that
objective): compare JSONs of the same draws, so every pair below is paired draw by draw.
Tables, RMS position error in mm:

1. per controller and objective: tuned - default in the family and on the shifted family
   (mean and 95 % BCa interval over the draws), the relative change of the mean in each,
   and the generalization gap: the relative change on the shifted family minus that in the
   family (positive: tuning's gain shrinks or turns into a loss off its family);
2. per controller: ``cvar0.2``-tuned - ``mean``-tuned, in the family and shifted;
3. does compensation help: every controller - ``uncompensated`` within each file.

A diverged draw is left out of a pair's mean and counted apart ("div").
"""

from __future__ import annotations

import argparse
import json
import math
import sys
from pathlib import Path
from typing import Any

from wmr_mj.experiments.statistics import paired

METRIC = "rms_position_error_m"
BASELINE = "uncompensated"
TAGS = ("default", "mean", "cvar0.2")


def load(path: Path) -> dict[str, Any]:
    """The controllers' results of the one family in a compare JSON."""
    try:
        data = json.loads(path.read_text(encoding="utf-8"))
    except (OSError, ValueError) as exc:
        raise SystemExit(f"{path}: cannot read a compare JSON ({exc})") from None
    if not isinstance(data, dict) or len(data) != 1:
        raise SystemExit(f"{path}: expected the compare JSON of one family")
    return next(iter(data.values()))


def values(entry: dict[str, Any]) -> tuple[list[float], int]:
    """Each draw's RMS error (NaN where it diverged or has none) and the draws diverged."""
    out, div = [], 0
    for m in entry["members"]:
        bad = bool(m["diverged"]) or m.get(METRIC) is None
        div += bool(m["diverged"])
        out.append(math.nan if bad else float(m[METRIC]))
    return out, div


def _mean(xs: list[float]) -> float:
    ok = [x for x in xs if math.isfinite(x)]
    return sum(ok) / len(ok) if ok else math.nan


def pair(a: dict[str, Any], b: dict[str, Any]) -> dict[str, Any]:
    """``a - b`` paired over the draws, in mm, with each side's mean and divergences."""
    xa, da = values(a)
    xb, db = values(b)
    if len(xa) != len(xb):
        raise SystemExit(f"expected the same draws on both sides, got {len(xa)} and {len(xb)}")
    st = paired(xa, xb)
    both = [i for i in range(len(xa)) if math.isfinite(xa[i]) and math.isfinite(xb[i])]
    mean_a, mean_b = _mean([xa[i] for i in both]), _mean([xb[i] for i in both])
    return {**st, "rel": mean_a / mean_b - 1.0 if mean_b else math.nan, "div": (da, db)}


def cell(st: dict[str, Any]) -> str:
    """``mean [lo, hi]`` in mm, and the divergences where there are any."""
    if st["n"] == 0:
        return "n/a"
    lo, hi = st["ci95"]
    if math.isfinite(lo) and math.isfinite(hi):
        text = f"{st['mean_diff'] * 1e3:+.1f} [{lo * 1e3:+.1f}, {hi * 1e3:+.1f}]"
    else:
        text = f"{st['mean_diff'] * 1e3:+.1f} (no interval: {st['n']} pair)"
    return text + (f", div {st['div'][0]}/{st['div'][1]}" if any(st["div"]) else "")


def verdict(st: dict[str, Any]) -> str:
    """``lower`` / ``higher`` where the interval excludes 0, else ``no clear difference``."""
    lo, hi = st["ci95"]
    if st["n"] == 0 or not (math.isfinite(lo) and math.isfinite(hi)):
        return "n/a"
    return "lower" if hi < 0 else ("higher" if lo > 0 else "no clear difference")


def tables(folder: Path, family: str, shifted: str) -> str:
    """The three tables as markdown."""
    runs = {(f, t): load(folder / f"{f}.{t}.json") for f in (family, shifted) for t in TAGS}
    controllers = list(runs[(family, "default")])
    head = (
        f"| controller | objective | tuned - default, {family} (mm) | rel. | tuned - default, "
        f"{shifted} (mm) | rel. | gap |"
    )
    rows = [head, "|---|---|---|---|---|---|---|"]
    for c in controllers:
        for tag in TAGS[1:]:
            a = pair(runs[(family, tag)][c], runs[(family, "default")][c])
            b = pair(runs[(shifted, tag)][c], runs[(shifted, "default")][c])
            rows.append(
                f"| `{c}` | `{tag.replace('cvar', 'cvar:')}` | {cell(a)} | {a['rel']:+.1%} | "
                f"{cell(b)} | {b['rel']:+.1%} | {b['rel'] - a['rel']:+.1%} |"
            )
    out = ["\n".join(rows)]
    rows = [
        f"| controller | cvar:0.2 - mean, {family} (mm) | cvar:0.2 - mean, {shifted} (mm) |",
        "|---|---|---|",
    ]
    for c in controllers:
        a = pair(runs[(family, "cvar0.2")][c], runs[(family, "mean")][c])
        b = pair(runs[(shifted, "cvar0.2")][c], runs[(shifted, "mean")][c])
        rows.append(f"| `{c}` | {cell(a)} | {cell(b)} |")
    out.append("\n".join(rows))
    rows = [
        f"| family | parameters | controller | - {BASELINE} (mm) | verdict |",
        "|---|---|---|---|---|",
    ]
    for f in (family, shifted):
        for tag in TAGS:
            per = runs[(f, tag)]
            for c in controllers:
                if c == BASELINE:
                    continue
                st = pair(per[c], per[BASELINE])
                rows.append(f"| `{f}` | {tag} | `{c}` | {cell(st)} | {verdict(st)} |")
    out.append("\n".join(rows))
    return "\n\n".join(out) + "\n"


def main(argv: list[str] | None = None) -> int:
    """Print (or write) the tables; exit 2 on unreadable input."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("folder", type=Path)
    parser.add_argument("--family", default="wet_circles")
    parser.add_argument("--shifted", default="wet_circles_shifted")
    parser.add_argument("--out", type=Path)
    args = parser.parse_args(argv)
    try:
        text = tables(args.folder, args.family, args.shifted)
    except SystemExit as exc:
        print(exc, file=sys.stderr)
        return 2
    if args.out is None:
        print(text, end="")
    else:
        args.out.write_text(text, encoding="utf-8")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
