"""Where a command's work runs: ``--workers`` and ``--scheduler``, declared once for all.

Every command that runs ensembles (``compare``, ``sweep``, ``tune``) takes both: local worker
processes, or a running Dask cluster (``--scheduler`` or ``$WMR_MJ_SCHEDULER``; the
``cluster`` extra). The numbers never depend on which, nor on how many workers.
"""

from __future__ import annotations

import argparse
import contextlib
import os
from collections.abc import Iterator
from typing import Any

from ..errors import InputError
from ..experiments.dask_engine import ENV_SCHEDULER  # only re: the extra loads on use


def add_engine_args(parser: argparse.ArgumentParser) -> None:
    """Add ``--workers N`` and ``--scheduler tcp://HOST:PORT`` in a "where it runs" group."""
    where = parser.add_argument_group("where it runs")
    where.add_argument(
        "--workers", type=int, default=None, help="local worker processes (default: cores)"
    )
    where.add_argument(
        "--scheduler",
        metavar="tcp://HOST:PORT",
        help=f"a running Dask scheduler (default: ${ENV_SCHEDULER}; else local; extra: cluster)",
    )


def engine_from_args(args: argparse.Namespace) -> Any:
    """The engine ``--workers`` and ``--scheduler`` (or ``$WMR_MJ_SCHEDULER``) name.

    A Dask scheduler is reached here, before any run.

    Raises:
        InputError: both a scheduler and ``--workers`` are given, the address is malformed,
            the cluster extra is missing or the scheduler cannot be reached.
    """
    address = args.scheduler or os.environ.get(ENV_SCHEDULER) or None
    if address is None:
        from ..experiments.engine import LocalEngine

        return LocalEngine(args.workers)
    if args.workers is not None:
        raise InputError(
            f"--workers: goes with the local engine; the Dask cluster at {address} has its own"
        )
    from ..experiments.dask_engine import DaskEngine

    return DaskEngine(address)


@contextlib.contextmanager
def engine_for(args: argparse.Namespace) -> Iterator[Any]:
    """:func:`engine_from_args`, closed (a Dask client disconnected) when the block ends."""
    engine = engine_from_args(args)
    try:
        yield engine
    finally:
        close = getattr(engine, "close", None)
        if close is not None:
            close()
