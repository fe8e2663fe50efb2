"""Two checkouts' loop-to-bare ratios, taking turns in fresh processes.

Run: ``python benchmarks/turns.py OTHER [--members 1] [--duration 20] [--repeats 5]
[--turns 8] [--scenario dry_circle]``, where ``OTHER`` is another checkout of this repository
(``git worktree add``). Each turn runs one checkout's ``benchmarks/bench.py``
:func:`side_by_side` on the scenario (``wet_patch_fiala`` for the tyre model's path) in a fresh
process with that checkout's ``src`` first on ``PYTHONPATH``; the two alternate
(ABBA), so a slow minute of the shared machine falls on both. Prints each turn's ratio and,
for each checkout, the median and range of the ratios and the median loop cost (us a
robot-step).
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
from pathlib import Path

HERE = Path(__file__).resolve().parents[1]

# One turn: the checkout's own bench.py, its printing kept out of the JSON line.
_TURN = """
import contextlib, io, json, os, sys
sys.path.insert(0, os.path.join(sys.argv[1], "benchmarks"))
import bench
with contextlib.redirect_stdout(io.StringIO()):
    out = bench.side_by_side(sys.argv[5], int(sys.argv[2]), float(sys.argv[3]), int(sys.argv[4]))
out["load"] = os.getloadavg()[0]
print(json.dumps(out))
"""


def turn(
    checkout: Path, members: int, duration: float, repeats: int, scenario: str
) -> dict[str, float]:
    """One fresh process's ``side_by_side`` figures for ``checkout``."""
    env = dict(os.environ, PYTHONPATH=str(checkout / "src"))
    argv = [sys.executable, "-c", _TURN, str(checkout), str(members), str(duration), str(repeats)]
    argv.append(scenario)
    done = subprocess.run(argv, capture_output=True, text=True, env=env, check=False)
    if done.returncode:
        raise SystemExit(f"{checkout}: the turn failed:\n{done.stderr[-2000:]}")
    return json.loads(done.stdout.strip().splitlines()[-1])


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("other", type=Path, help="another checkout of this repository")
    ap.add_argument("--members", type=int, default=1)
    ap.add_argument("--duration", type=float, default=20.0, help="s")
    ap.add_argument("--repeats", type=int, default=5, help="best of N within a turn")
    ap.add_argument("--turns", type=int, default=8, help="turns of each checkout")
    ap.add_argument("--scenario", default="dry_circle", help="a bundled scenario")
    a = ap.parse_args()
    if not (a.other / "benchmarks" / "bench.py").is_file():
        print(f"{a.other}: expected a checkout holding benchmarks/bench.py", file=sys.stderr)
        return 2
    trees = {"this": HERE, "other": a.other.resolve()}
    got: dict[str, list[dict[str, float]]] = {name: [] for name in trees}
    for k in range(a.turns):
        for name in ("this", "other") if k % 2 == 0 else ("other", "this"):
            out = turn(trees[name], a.members, a.duration, a.repeats, a.scenario)
            got[name].append(out)
            print(
                f"  {name}: {out['ratio']:.2f}x bare ({out['loop_us']:.1f} us against "
                f"{out['bare_us']:.2f}; load {out['load']:.2f})",
                flush=True,
            )
    for name, outs in got.items():
        ratios = [o["ratio"] for o in outs]
        print(
            f"{name} ({trees[name]}): median {statistics.median(ratios):.2f}x "
            f"({min(ratios):.2f}-{max(ratios):.2f}x), loop "
            f"{statistics.median(o['loop_us'] for o in outs):.1f} us a robot-step"
        )
    return 0


if __name__ == "__main__":
    sys.exit(main())
