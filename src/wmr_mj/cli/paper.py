"""``wmr-mj paper``: the paper's Section 5 on its ideal model; figures and data in ``--out``."""

from __future__ import annotations

import argparse
from typing import Any

from .common import EXIT_OK, check_folder, check_outputs, to_json


def cmd_paper(args: argparse.Namespace) -> int:
    """``wmr-mj paper``: the paper's Section 5 on its ideal model; figures and data in --out."""
    out = check_folder("--out", args.out)
    # The files reproduce() writes into the folder, besides its figures.
    check_outputs(
        [("--out", out / name) for name in ("paper_repro.json", "paper_repro_traces.npz")]
    )
    from ..paper_repro import reproduce

    summary = reproduce(out)
    print(to_json(summary), end="")
    return EXIT_OK


def add_paper_parser(sub: Any) -> None:
    """Add the ``paper`` subcommand to the CLI's subparsers."""
    paper = sub.add_parser("paper", help="reproduce the paper's Section 5 on the ideal model")
    paper.add_argument("--out", default="out/paper", help="output folder (default: out/paper)")
    paper.set_defaults(func=cmd_paper)
