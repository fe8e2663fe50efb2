"""Hash every bundled scenario's trace under every closed-loop controller, alone and batched.

A refactor of the loop or the plant must leave these bits unchanged:
``python benchmarks/trace_hashes.py --write tests/data/trace_hashes.json`` records them for
this kind of machine (beside those of other machines in the file),
``python benchmarks/trace_hashes.py --check tests/data/trace_hashes.json`` compares with
this machine's record. numpy picks its SIMD code by the CPU, so the digests belong to a numpy
version and its SIMD extensions (:func:`machine`); record from the commit before the change.
Runs are cut to ``--duration`` seconds (default 3 s) to keep the check to a minute or two;
members 0 and 1 of each scenario run alone and as one batch of every scenario's members.
"""

from __future__ import annotations

import argparse
import hashlib
import json
import os
import sys

import numpy as np

import wmr_mj
from wmr_mj.experiments.ensemble import member

CONTROLLERS = ("paper", "paper_tc", "uncompensated", "no_dob", "kanayama_pi", "open_loop")


def _digest(run: wmr_mj.Run) -> str:
    h = hashlib.sha256()
    for name in sorted(run.trace):
        h.update(name.encode())
        h.update(np.ascontiguousarray(run.trace[name], dtype=np.float64).tobytes())
    return h.hexdigest()[:16]


def hashes(duration: float) -> dict[str, str]:
    """Key ``scenario/controller/member/alone|batch`` -> the trace's digest."""
    out: dict[str, str] = {}
    for name in wmr_mj.scenario_names() if hasattr(wmr_mj, "scenario_names") else _names():
        full = wmr_mj.load_scenario(name)
        cut = {"duration": duration, "eval_window": [0.0, duration]}
        base = wmr_mj.load_scenario(name, overrides=cut if full.duration > duration else {})
        members = [member(base, k) for k in (0, 1)]
        for ctrl in CONTROLLERS:
            for k, m in enumerate(members):
                out[f"{name}/{ctrl}/{k}/alone"] = _digest(wmr_mj.simulate(m, controller=ctrl))
            for k, run in enumerate(wmr_mj.simulate_batch(members, controller=ctrl)):
                out[f"{name}/{ctrl}/{k}/batch"] = _digest(run)
    return out


def _names() -> list[str]:
    from importlib import resources

    files = resources.files("wmr_mj").joinpath("scenarios").iterdir()
    return sorted(f.name[:-5] for f in files if f.name.endswith(".toml"))


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    g = ap.add_mutually_exclusive_group(required=True)
    g.add_argument("--write", metavar="PATH")
    g.add_argument("--check", metavar="PATH")
    ap.add_argument("--duration", type=float, help="s (default: the file's, else 3)")
    a = ap.parse_args()
    here = machine()
    path = a.write or a.check
    records: dict[str, dict[str, str]] = {}
    duration = 3.0
    if os.path.exists(path):
        with open(path) as f:
            recorded = json.load(f)
        records, duration = recorded.get("machines", {}), recorded.get("duration", duration)
    if records and a.duration is not None and a.duration != duration:
        print(f"--duration: expected {duration} s, the duration {path} holds", file=sys.stderr)
        return 2
    duration = duration if a.duration is None else a.duration
    if a.check and here not in records:
        known = "; ".join(sorted(records)) or "none"
        print(f"{path}: machines: no record for {here!r} (recorded: {known})", file=sys.stderr)
        return 2
    got = hashes(duration)
    if a.write:
        records[here] = got
        with open(path, "w") as f:
            json.dump({"duration": duration, "machines": records}, f, indent=0, sort_keys=True)
        print(f"{len(got)} hashes for {here} written to {path}")
        return 0
    want = records[here]
    bad = sorted(k for k in want if got.get(k) != want[k])
    print(f"{len(want) - len(bad)}/{len(want)} hashes unchanged ({here})")
    for k in bad[:20]:
        print(f"  changed: {k}")
    return 1 if bad else 0


def machine() -> str:
    """numpy's version and the SIMD extensions it uses here (digests depend on both)."""
    from numpy._core._multiarray_umath import __cpu_features__ as features

    found = [k for k in ("AVX2", "AVX512F", "AVX512_SKX", "AVX512_ICL") if features.get(k)]
    return f"numpy {np.__version__}, {' '.join(found) or 'no AVX2'}"


if __name__ == "__main__":
    sys.exit(main())
