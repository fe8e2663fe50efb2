"""``wmr-mj paper``: the paper's Section 5 on its ideal model; figures and data in ``--out``."""

from __future__ import annotations

import argparse
from pathlib import Path
from typing import Any

from .guard import EXIT_OK
from .outputs import check_folder, check_outputs


def cmd_paper(args: argparse.Namespace) -> int:
    """``wmr-mj paper``: the paper's Section 5 on its ideal model; figures and data in --out."""
    out = check_folder("--out", args.out)
    # The files reproduce() writes into the folder, besides its figures.
    check_outputs(
        [("--out", out / name) for name in ("paper_repro.json", "paper_repro_traces.npz")]
    )
    from ..experiments.paper_repro import reproduce

    summary = reproduce(out)
    print(summary_table(summary, out), end="")
    return EXIT_OK


def summary_table(summary: dict[str, Any], out: Path) -> str:
    """A few lines of ``reproduce``'s summary, written into ``out`` (all of it, as JSON)."""
    lines = [
        f"{summary['scenario']}: the paper's Section 5 on its ideal model",
        f"{'controller':<14} {'e(1 s) [m]':>11} {'e(3 s) [m]':>11} {'e(10 s) [m]':>11} "
        f"{'rms e [m]':>10} {'peak tau [N m]':>14}",
    ]
    for name, run in summary["runs"].items():
        at = [run["position_error"][k]["position_error_m"] for k in ("1s", "3s", "10s")]
        lines.append(
            f"{name:<14} {at[0]:>11.3g} {at[1]:>11.3g} {at[2]:>11.3g} "
            f"{run['rms_position_error_m']:>10.3g} {max(run['peak_torque_Nm'].values()):>14.3g}"
        )
    obs = summary["observer_error"]
    lines.append(
        f"observer error (paper): rms {obs['rms_d_v']:.3g} N, {obs['rms_d_omega']:.3g} N m; "
        f"smoothed {obs['rms_d_v_smoothed']:.3g} N, {obs['rms_d_omega_smoothed']:.3g} N m"
    )
    figures = "" if summary["figures"] == "written" else f" (figures: {summary['figures']})"
    lines.append(f"written in {out}: {', '.join(summary['files'])}{figures}")
    return "\n".join(lines) + "\n"


def add_paper_parser(sub: Any) -> None:
    """Add the ``paper`` subcommand to the CLI's subparsers."""
    paper = sub.add_parser("paper", help="reproduce the paper's Section 5 on the ideal model")
    paper.add_argument("--out", default="out/paper", help="output folder (default: out/paper)")
    paper.set_defaults(func=cmd_paper)
