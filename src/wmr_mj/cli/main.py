"""The ``wmr-mj`` command: ``run``, ``compare``, ``sweep``, ``tune``, ``paper``, ``list``, ``view``.

Exit codes (see :mod:`wmr_mj.cli.guard`): 0 success; 1 a run diverged or a gate failed; 2 bad
input; 3 an internal error (a bug); 130 interrupted; 143 terminated.
"""

from __future__ import annotations

import sys

TYPE_CHECKING = False  # typing itself is not imported before the signal handlers are set
if TYPE_CHECKING:
    import argparse
    from collections.abc import Sequence


def make_parser() -> argparse.ArgumentParser:
    """The argument parser of ``wmr-mj``."""
    from .compare import add_compare_parser
    from .guard import Parser
    from .listing import add_list_parser
    from .paper import add_paper_parser
    from .run import add_run_parser
    from .sweep import add_sweep_parser
    from .view import add_view_parser

    parser = Parser(
        prog="wmr-mj",
        description=__doc__.splitlines()[0].replace("``", ""),  # plain text in --help
        epilog="exit codes: 0 ok, 1 diverged or gate failed, 2 bad input, 3 bug, "
        "130 interrupted, 143 terminated",
    )
    sub = parser.add_subparsers(dest="command", required=True, parser_class=Parser)
    add_run_parser(sub)
    add_paper_parser(sub)
    add_list_parser(sub)
    add_view_parser(sub)
    add_compare_parser(sub)
    add_sweep_parser(sub)
    from .tune import add_tune_parser

    add_tune_parser(sub)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of ``wmr-mj``; returns the exit code."""
    from ..gl import default_gl
    from .guard import run_guarded

    def body() -> int:
        default_gl()  # before mujoco is imported: frames render headless too
        args = make_parser().parse_args(argv)
        args.argv = list(sys.argv[1:] if argv is None else argv)  # for output headers
        return int(args.func(args))

    return run_guarded(body)


if __name__ == "__main__":
    sys.exit(main())
