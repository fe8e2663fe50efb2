"""A real Dask cluster on 127.0.0.1: the same numbers as the local engine, a dead worker costs
only its batches, and an unreachable scheduler is bad input before any run."""

from __future__ import annotations

import json
import os
import shutil
import signal
import socket
import subprocess
import sys
import time
from pathlib import Path

import pytest

distributed = pytest.importorskip(
    "distributed", reason='dask.distributed is not installed (pip install ".[cluster]")'
)

from wmr_mj.errors import InputError  # noqa: E402
from wmr_mj.experiments import grid, sweep  # noqa: E402
from wmr_mj.experiments.dask_engine import DaskEngine  # noqa: E402
from wmr_mj.experiments.pool import LocalEngine  # noqa: E402

SHORT = {"duration": 3.0, "eval_window": [0.0, 3.0]}  # long enough to reach the patch


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return int(s.getsockname()[1])


def _dask() -> list[str]:
    exe = shutil.which("dask", path=str(Path(sys.executable).parent))
    return [exe] if exe else [sys.executable, "-m", "dask"]


class Cluster:
    """A scheduler and worker processes on 127.0.0.1, no dashboards, always cleaned up."""

    def __init__(self, workers: int, log: Path) -> None:
        self.port = _free_port()
        self.address = f"tcp://127.0.0.1:{self.port}"
        self.log = log
        self.procs: list[subprocess.Popen[bytes]] = []
        env = {**os.environ, "MUJOCO_GL": "egl"}
        self._start(
            [
                *_dask(),
                "scheduler",
                "--host",
                "127.0.0.1",
                "--port",
                str(self.port),
                "--no-dashboard",
            ],
            env,
        )
        self.workers = [
            self._start(
                [
                    *_dask(),
                    "worker",
                    self.address,
                    "--host",
                    "127.0.0.1",
                    "--nthreads",
                    "1",
                    "--no-nanny",
                    "--no-dashboard",
                    "--name",
                    f"w{i}",
                ],
                env,
            )
            for i in range(workers)
        ]

    def _start(self, argv: list[str], env: dict[str, str]) -> subprocess.Popen[bytes]:
        out = open(self.log, "ab")  # noqa: SIM115 (closed with the process)
        proc = subprocess.Popen(argv, stdout=out, stderr=subprocess.STDOUT, env=env)
        out.close()
        self.procs.append(proc)
        return proc

    def close(self) -> None:
        for proc in reversed(self.procs):
            if proc.poll() is None:
                proc.send_signal(signal.SIGTERM)
        for proc in self.procs:
            try:
                proc.wait(timeout=10)
            except subprocess.TimeoutExpired:
                proc.kill()
                proc.wait()


@pytest.fixture
def cluster(tmp_path):
    c = Cluster(2, tmp_path / "cluster.log")
    try:
        yield c
    finally:
        c.close()


def _plan():
    axes = grid.parse_grid(["terrain.patches[0].mu=0.05,0.15,0.6"])
    return sweep.plan(
        "wet_patch", axes, ["paper_tc", "uncompensated"], overrides=SHORT, batch_size=1
    )


def test_dask_engine_survives_a_killed_worker_and_matches_the_local_engine(cluster, tmp_path):
    plan = _plan()
    deadline = time.monotonic() + 30
    engine = None
    while engine is None:
        try:
            engine = DaskEngine(cluster.address)
        except InputError:
            if time.monotonic() > deadline:
                raise
            time.sleep(0.2)
    with engine:
        engine.client.wait_for_workers(2, timeout=30)
        victim = cluster.workers[0]
        info = engine.client.scheduler_info()["workers"]
        address = next(a for a, w in info.items() if w["name"] == "w0")
        seen, held = [], []

        def progress(done, total):
            seen.append(done)
            if done >= 2 and victim.poll() is None:  # in the middle, while it holds a batch
                held[:] = engine.client.processing(workers=[address])[address]
                if held:
                    victim.kill()

        remote = sweep.run(plan, engine, progress=progress)
        assert victim.poll() is not None and held, "the worker was not killed mid-batch"
        assert seen[-1] == len(plan.batches)
    local = sweep.run(plan, LocalEngine(1))
    assert json.dumps(remote) == json.dumps(local)  # every number, bit for bit


def test_unreachable_scheduler_is_bad_input_quickly():
    port = _free_port()  # nothing listens there
    t0 = time.monotonic()
    with pytest.raises(InputError, match=rf"--scheduler tcp://127.0.0.1:{port}: cannot reach"):
        DaskEngine(f"tcp://127.0.0.1:{port}", timeout=1.0)
    assert time.monotonic() - t0 < 20
