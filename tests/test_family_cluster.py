"""A family comparison gives one answer on one worker, on two, and on a Dask cluster."""

from __future__ import annotations

import json

import pytest

pytestmark = pytest.mark.cluster

pytest.importorskip(
    "distributed", reason='dask.distributed is not installed (pip install ".[cluster]")'
)

from test_sweep_cluster import Cluster, _connect  # noqa: E402
from wmr_mj.experiments.comparison import member_metrics, run_ensembles  # noqa: E402
from wmr_mj.experiments.engine import LocalEngine  # noqa: E402
from wmr_mj.experiments.family import load_family  # noqa: E402
from wmr_mj.experiments.results import compare_results  # noqa: E402


def _numbers(engine) -> str:
    family = load_family("wet_circles", {"duration": 1.5, "eval_window": [0.0, 1.5]})
    runs = run_ensembles([family], ["paper_tc", "uncompensated"], members=4, engine=engine, chunk=3)
    out = compare_results(member_metrics(runs))
    for entry in out["wet_circles"].values():
        entry.pop("wall_time_s")
        for m in entry["members"]:
            m.pop("wall_time_s")
    return json.dumps(out, sort_keys=True)  # NaN (a run that never settles) compares as text


def test_one_answer_on_one_two_workers_and_dask(tmp_path, free_port):
    one = _numbers(LocalEngine(1))
    assert _numbers(LocalEngine(2)) == one
    cluster = Cluster(2, tmp_path / "cluster.log", free_port())
    try:
        engine = _connect(cluster.address)
        engine.client.wait_for_workers(2, timeout=30)
        try:
            assert _numbers(engine) == one
        finally:
            engine.close()
    finally:
        cluster.close()
