"""The local engine: batches on worker processes of this machine, surviving a dead worker.

``map`` keeps input order whatever the finishing order, so results never depend on the
number of workers. A worker process that dies (killed, out of memory) breaks Python's
process pool: the batches that had finished are kept, the lost ones are submitted again to
a fresh pool, at most :data:`MAX_RESTARTS` times a call. An exception raised by ``fn``
(a ``WmrError``) is not a fault: it reaches the caller as raised.
"""

from __future__ import annotations

import os
import pickle
import signal
from collections.abc import Callable, Sequence
from concurrent.futures import Future, ProcessPoolExecutor, as_completed
from concurrent.futures.process import BrokenProcessPool
from typing import Any, TypeVar

from ..errors import ArgumentError

T = TypeVar("T")
R = TypeVar("R")

MAX_RESTARTS = 3
"""Fresh pools one ``map`` may start after worker deaths before it gives up."""


def _worker_signals() -> None:
    """A worker leaves interrupts to its parent: SIGINT ignored, SIGTERM ends it at once.

    A terminal's Ctrl-C and a batch scheduler's SIGTERM reach the whole process group; the
    parent then stops the workers it no longer needs, and no worker prints a traceback.
    """
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    signal.signal(signal.SIGTERM, signal.SIG_DFL)


def _call(blob: bytes) -> Any:
    """Unpickle ``(fn, item)`` and return ``fn(item)``: a worker's side of :meth:`map`."""
    fn, item = pickle.loads(blob)
    return fn(item)


class LocalEngine:
    """Worker processes on this machine.

    Args:
        workers: processes (default: the machine's cores); 1 runs in this process.
    """

    def __init__(self, workers: int | None = None) -> None:
        if workers is not None and (isinstance(workers, bool) or workers < 1):
            raise ArgumentError("workers", f"expected an integer >= 1, got {workers}")
        self.workers = workers or os.cpu_count() or 1

    def map(
        self,
        fn: Callable[[T], R],
        items: Sequence[T],
        on_done: Callable[[int, R], None] | None = None,
    ) -> list[R]:
        """``[fn(x) for x in items]``, in input order.

        Args:
            fn: a picklable top-level function.
            items: its arguments, one task each.
            on_done: called here as ``on_done(index, result)`` as each task finishes.

        Raises:
            RuntimeError: worker processes kept dying (more than ``MAX_RESTARTS`` pools).
        """
        items = list(items)
        results: list[Any] = [None] * len(items)
        if self.workers == 1 or len(items) <= 1:
            for i, item in enumerate(items):
                results[i] = fn(item)
                if on_done is not None:
                    on_done(i, results[i])
            return results
        pending = list(range(len(items)))
        for _ in range(MAX_RESTARTS + 1):
            pending = self._round(fn, items, pending, results, on_done)
            if not pending:
                return results
        raise RuntimeError(
            f"worker processes died {MAX_RESTARTS + 1} times; {len(pending)} batch(es) never "
            "finished (out of memory? a crash in the simulator?)"
        )

    def _round(
        self,
        fn: Callable[[T], R],
        items: list[T],
        pending: list[int],
        results: list[Any],
        on_done: Callable[[int, R], None] | None,
    ) -> list[int]:
        """Run ``pending`` on a fresh pool; return the indices lost to a broken pool."""
        lost = []
        # Pickled here, not in the pool's feeder thread: a pickling error there can hang
        # Python 3.11's pool at shutdown; here it is raised like any other error.
        blobs = [pickle.dumps((fn, items[i])) for i in pending]
        executor = ProcessPoolExecutor(
            max_workers=min(self.workers, len(pending)), initializer=_worker_signals
        )
        try:
            futures: dict[Future[Any], int] = {
                executor.submit(_call, blob): i for i, blob in zip(pending, blobs, strict=True)
            }
            for future in as_completed(futures):
                i = futures[future]
                try:
                    results[i] = future.result()
                except BrokenProcessPool:
                    lost.append(i)
                    continue
                if on_done is not None:
                    on_done(i, results[i])
        except BaseException:
            # A signal (Ctrl-C, SIGTERM to this process alone) or an error here: the chunks
            # still running are no longer wanted, and would hold the exit for minutes.
            _stop_workers(executor)
            raise
        finally:
            executor.shutdown(wait=True, cancel_futures=True)
        return sorted(lost)


def _stop_workers(executor: ProcessPoolExecutor) -> None:
    """Terminate the pool's worker processes (Python 3.14 has ``terminate_workers``)."""
    stop = getattr(executor, "terminate_workers", None)
    if stop is not None:
        stop()
        return
    processes = getattr(executor, "_processes", None) or {}  # where CPython 3.11-3.13 has them
    for process in list(processes.values()):
        process.terminate()
