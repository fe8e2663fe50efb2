"""The Dask engine: the same batches as the local engine, sent to a running Dask cluster.

Needs the ``cluster`` extra (``pip install "wmr_mj[cluster]"``, i.e. ``dask.distributed``)
here and on every worker, with the same version of this package. The batches are fixed by
the command, never by the cluster, so the numbers equal the local engine's bit for bit.

Faults: a worker that dies loses only the tasks it held; the scheduler runs them again on
another worker (up to Dask's ``distributed.scheduler.allowed-failures`` times a task, then
``KilledWorker``). Results are gathered as each task finishes, so a finished batch never
depends on its worker staying alive. An exception raised by a task (a ``WmrError``) reaches
the caller as raised, and the remaining tasks are cancelled.
"""

from __future__ import annotations

import re
from collections.abc import Callable, Sequence
from typing import Any, TypeVar

from ..errors import ArgumentError

T = TypeVar("T")
R = TypeVar("R")

ENV_SCHEDULER = "WMR_MJ_SCHEDULER"
"""The environment variable the commands read when ``--scheduler`` is not given."""

CONNECT_TIMEOUT_S = 3.0
"""How long to try to reach the scheduler before giving up, s: short, it is checked first."""

_ADDRESS = re.compile(r"^(tcp|tls)://[^\s/]+:[0-9]{1,5}$")


class DaskEngine:
    """An engine on a running Dask cluster (see the module docstring).

    Args:
        address: the scheduler, ``tcp://HOST:PORT`` (or ``tls://``).
        timeout: seconds to reach it.

    Raises:
        InputError: the extra is not installed, the address is malformed, or the scheduler
            cannot be reached within ``timeout`` (checked here, before any work).
    """

    def __init__(self, address: str, timeout: float = CONNECT_TIMEOUT_S) -> None:
        if not _ADDRESS.match(address):
            raise ArgumentError(
                "scheduler", "expected tcp://HOST:PORT, the Dask scheduler's address", repr(address)
            )
        try:
            from distributed import Client
        except ImportError:
            raise ArgumentError(
                "scheduler",
                'needs dask.distributed; install the cluster extra: pip install "wmr_mj[cluster]"',
                address,
            ) from None
        try:
            self.client = Client(address, timeout=timeout, set_as_default=False)
        except (OSError, TimeoutError) as exc:
            first = str(exc).splitlines()[0] if str(exc) else type(exc).__name__
            raise ArgumentError(
                "scheduler",
                f"cannot reach the Dask scheduler within {timeout:g} s ({first})",
                address,
            ) from None
        self.address = address

    def map(
        self,
        fn: Callable[[T], R],
        items: Sequence[T],
        on_done: Callable[[int, R], None] | None = None,
    ) -> list[R]:
        """``[fn(x) for x in items]`` on the cluster, in input order.

        Args:
            fn: a picklable top-level function, importable on the workers.
            items: its arguments, one task each.
            on_done: called here as ``on_done(index, result)`` as each task finishes
                (in finishing order), e.g. to cache and to show progress.
        """
        from distributed import as_completed

        futures = self.client.map(fn, list(items), pure=False)
        index = {f.key: i for i, f in enumerate(futures)}
        results: list[Any] = [None] * len(futures)
        try:
            for future in as_completed(futures, loop=self.client.loop):
                i = index[future.key]
                results[i] = future.result()  # re-raises the task's own exception
                future.release()  # the result is here now; the cluster may forget it
                if on_done is not None:
                    on_done(i, results[i])
        except BaseException:
            self.client.cancel(futures)
            raise
        return results

    def close(self) -> None:
        """Disconnect from the scheduler (the cluster keeps running)."""
        self.client.close()

    def __enter__(self) -> DaskEngine:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()
