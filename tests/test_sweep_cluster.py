"""A real Dask cluster on 127.0.0.1: a worker killed mid-sweep costs only its batches, and the
final file equals the local engine's byte for byte."""

from __future__ import annotations

import json
import os
import shutil
import signal
import subprocess
import sys
import threading
import time
from pathlib import Path

import pytest

pytestmark = pytest.mark.cluster

distributed = pytest.importorskip(
    "distributed", reason='dask.distributed is not installed (pip install ".[cluster]")'
)

from wmr_mj.cli import main  # noqa: E402
from wmr_mj.errors import InputError  # noqa: E402
from wmr_mj.experiments.dask_engine import ENV_SCHEDULER, DaskEngine  # noqa: E402


def _dask() -> list[str]:
    exe = shutil.which("dask", path=str(Path(sys.executable).parent))
    return [exe] if exe else [sys.executable, "-m", "dask"]


class Cluster:
    """A scheduler and worker processes on 127.0.0.1, no dashboards, always cleaned up."""

    def __init__(self, workers: int, log: Path, port: int) -> None:
        self.port = port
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
def cluster(tmp_path, free_port):
    c = Cluster(2, tmp_path / "cluster.log", free_port())
    try:
        yield c
    finally:
        c.close()


QUICK = ["--set", "duration=2.0", "--set", "eval_window=[0.0, 2.0]"]
ARGV = ["sweep", "wet_patch", "--grid", "terrain.patches[0].mu=0.05,0.15,0.6", *QUICK]
ARGV += ["--controllers", "paper_tc,uncompensated", "--members", "3", "--chunk", "1"]


def _connect(address: str) -> DaskEngine:
    deadline = time.monotonic() + 30
    while True:
        try:
            return DaskEngine(address)
        except InputError:
            if time.monotonic() > deadline:
                raise
            time.sleep(0.2)


def test_a_worker_killed_mid_sweep_costs_only_its_batches(cluster, tmp_path, monkeypatch):
    assert main([*ARGV, "--workers", "1", "--json", str(tmp_path / "local.json")]) == 0
    watcher = _connect(cluster.address)
    watcher.client.wait_for_workers(2, timeout=30)
    info = watcher.client.scheduler_info()["workers"]
    address = next(a for a, w in info.items() if w["name"] == "w0")
    victim, held = cluster.workers[0], []
    cache = tmp_path / "dask.cache"

    def kill_in_the_middle():
        # Two of 18 batches done, and the victim holds one: kill it there.
        while victim.poll() is None and not stop.is_set():
            if len(list(cache.glob("*.json"))) >= 2:
                held[:] = watcher.client.processing(workers=[address])[address]
                if held:
                    victim.kill()
                    return
            time.sleep(0.02)

    stop = threading.Event()
    thread = threading.Thread(target=kill_in_the_middle)
    thread.start()
    monkeypatch.setenv(ENV_SCHEDULER, cluster.address)  # the environment names the cluster
    try:
        code = main([*ARGV, "--json", str(tmp_path / "dask.json")])
    finally:
        stop.set()
        thread.join()
        watcher.close()
    assert code == 0
    assert victim.poll() is not None and held, "the worker was not killed mid-batch"
    import shutil as _s

    _s.copy(tmp_path / "dask.json", "/tmp/names_dask.json")
    _s.copy(tmp_path / "local.json", "/tmp/names_local.json")
    assert (tmp_path / "dask.json").read_bytes() == (tmp_path / "local.json").read_bytes()


def _numbers(path: Path) -> object:
    """A compare JSON without its wall times (the one thing that depends on the machine)."""

    def strip(x: object) -> object:
        if isinstance(x, dict):
            return {k: strip(v) for k, v in x.items() if k != "wall_time_s"}
        return [strip(v) for v in x] if isinstance(x, list) else x

    return strip(json.loads(path.read_text()))


def test_compare_with_a_family_on_dask_equals_the_local_engine(cluster, tmp_path):
    argv = ["compare", "wet_patch", "--family", "wet_circles", *QUICK, "--members", "3"]
    argv += ["--controllers", "paper_tc,uncompensated", "--chunk", "2"]
    assert main([*argv, "--workers", "1", "--json", str(tmp_path / "local.json")]) == 0
    watcher = _connect(cluster.address)
    try:
        with distributed.get_task_stream(client=watcher.client) as stream:
            dask_argv = [*argv, "--scheduler", cluster.address]
            assert main([*dask_argv, "--json", str(tmp_path / "dask.json")]) == 0
    finally:
        watcher.close()
    assert {t["key"].split("-")[0] for t in stream.data} == {"simulate_chunk"}  # ran there
    local = _numbers(tmp_path / "local.json")
    assert local == _numbers(tmp_path / "dask.json")
    assert len(local["wet_circles"]["paper_tc"]["members"]) == 3  # type: ignore[index]
