"""A real Rerun gRPC server for tests: the ``rerun`` CLI of rerun-sdk, saving what arrives."""

from __future__ import annotations

import contextlib
import os
import signal
import socket
import subprocess
import sys
import time
from collections.abc import Iterator
from pathlib import Path


def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return int(s.getsockname()[1])


def _listening(port: int) -> bool:
    with socket.socket() as s:
        return s.connect_ex(("127.0.0.1", port)) == 0


@contextlib.contextmanager
def grpc_server(save: Path) -> Iterator[str]:
    """Run ``rerun --serve-grpc --port P --save FILE``; yield its URL on 127.0.0.1.

    The entry point starts a child binary: the server gets its own process group, and the
    whole group is stopped at the end (Ctrl-C first, so it closes the file, then kill).
    """
    port = free_port()
    rerun = Path(sys.executable).with_name("rerun")
    proc = subprocess.Popen(
        [str(rerun), "--serve-grpc", "--port", str(port), "--save", str(save)],
        start_new_session=True,
        stdout=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL,
    )
    try:
        deadline = time.monotonic() + 30.0
        while not _listening(port):
            if proc.poll() is not None or time.monotonic() > deadline:
                raise RuntimeError(f"rerun --serve-grpc did not start (exit {proc.poll()})")
            time.sleep(0.05)
        yield f"rerun+http://127.0.0.1:{port}/proxy"
    finally:
        with contextlib.suppress(ProcessLookupError):
            os.killpg(proc.pid, signal.SIGINT)
        try:
            proc.wait(timeout=15)
        except subprocess.TimeoutExpired:
            os.killpg(proc.pid, signal.SIGKILL)
            proc.wait(timeout=15)
        with contextlib.suppress(ProcessLookupError):
            os.killpg(proc.pid, signal.SIGKILL)  # the child binary, should it linger


def wait_stable(path: Path, settle: float = 0.5, timeout: float = 20.0) -> None:
    """Wait until ``path`` exists and its size has not changed for ``settle`` s."""
    deadline = time.monotonic() + timeout
    last, since = -1, time.monotonic()
    while time.monotonic() < deadline:
        size = path.stat().st_size if path.exists() else -1
        if size != last:
            last, since = size, time.monotonic()
        elif size > 0 and time.monotonic() - since >= settle:
            return
        time.sleep(0.05)
