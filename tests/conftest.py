"""Shared test set-up: the GL backend, the test tiers, and the fixtures several files use.

GL: MuJoCo's backend is chosen here, before anything imports mujoco, exactly as the
``wmr-mj`` command chooses it (:func:`wmr_mj.gl.default_gl`): on a machine without
a display ``MUJOCO_GL`` becomes ``egl`` (or ``osmesa``) unless it is set already, so the
tests pass headless with ``MUJOCO_GL`` unset, and the commands they start inherit it.

Tiers: a test is marked ``slow`` (over about 2 s, or one of many variants of a fast test),
``gui`` (renders with OpenGL or opens a window: the camera, the viewer, Xvfb) or
``cluster`` (a Dask scheduler and workers). Plain ``pytest`` runs the fast tier: every
unmarked test, a fast test for every module. ``pytest --full`` runs every test (that is
what ``.ci/run`` runs). Naming files or tests (``pytest tests/test_camera.py``) or giving
``-m EXPR`` selects by that alone, whatever the tier.
"""

from __future__ import annotations

import contextlib
import importlib
import re
import shutil
import sys
from collections.abc import Callable
from pathlib import Path
from typing import Any

import pytest

import rerun_server  # tests/: also the benchmarks' server
from wmr_mj.gl import default_gl

default_gl()

TIERS = ("slow", "gui", "cluster")
"""The markers that take a test out of the fast tier."""

pytest_plugins = ("pytester",)  # tests/test_tiers.py runs pytest on made-up tests


# ------------------------------------------------------------------------------------ tiers


def pytest_addoption(parser: pytest.Parser) -> None:
    parser.addoption(
        "--full",
        action="store_true",
        help="run every test: the fast tier and the slow, gui and cluster ones",
    )


def _tiered(config: pytest.Config) -> bool:
    """Whether this run is the fast tier: no --full, no -m, no files or tests named."""
    return not (
        config.getoption("--full")
        or config.getoption("markexpr")
        or config.args_source == pytest.Config.ArgsSource.ARGS
    )


def pytest_report_header(config: pytest.Config) -> str:
    if _tiered(config):
        return "tier: fast (slow, gui and cluster tests deselected; pytest --full runs them)"
    return "tier: none (--full, -m EXPR or the tests named select)"


def pytest_collection_modifyitems(config: pytest.Config, items: list[pytest.Item]) -> None:
    if not _tiered(config):
        return
    keep: list[pytest.Item] = []
    drop: list[pytest.Item] = []
    for item in items:
        (drop if any(item.get_closest_marker(m) for m in TIERS) else keep).append(item)
    if drop:
        config.hook.pytest_deselected(items=drop)
        items[:] = keep


# ----------------------------------------------------------------------------- short runs


def short_overrides(duration: float) -> dict[str, Any]:
    """Overrides that shorten a scenario to ``duration`` s, evaluated over all of it."""
    return {"duration": duration, "eval_window": [0.0, duration]}


@pytest.fixture(scope="session")
def short() -> Callable[..., Any]:
    """``short(name, duration=0.5, **overrides)``: a bundled scenario cut to ``duration`` s."""
    from wmr_mj import load_scenario

    def make(name: str = "dry_circle", duration: float = 0.5, **overrides: Any) -> Any:
        return load_scenario(name, short_overrides(duration) | overrides)

    return make


@pytest.fixture(scope="session")
def wmr_mj_exe() -> str:
    """The ``wmr-mj`` console script of this environment."""
    return shutil.which("wmr-mj") or str(Path(sys.executable).with_name("wmr-mj"))


# ------------------------------------------------------------------ the docs' controller


def controllers_page_module() -> str:
    """The module of docs/controllers.md's "Adding a controller" section, as its text."""
    page = Path(__file__).resolve().parents[1] / "docs" / "controllers.md"
    section = page.read_text(encoding="utf-8").split("## Adding a controller", 1)[1]
    (code,) = re.findall(r"```python\n(.*?)```", section.split("\n## ", 1)[0], flags=re.S)
    return code


@pytest.fixture
def my_pd(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> Any:
    """The docs' example controller module, imported (it registers ``pd``; removed after)."""
    from wmr_mj.control import registry

    (tmp_path / "my_pd.py").write_text(controllers_page_module(), encoding="utf-8")
    monkeypatch.syspath_prepend(str(tmp_path))
    module = importlib.import_module("my_pd")
    yield module
    registry.unregister("pd")
    sys.modules.pop("my_pd", None)


# --------------------------------------------------------------------------- small values


@pytest.fixture(scope="session")
def metrics_row() -> Callable[..., dict[str, float | bool]]:
    """``metrics_row(rms, diverged=False)``: every metric 0 but the RMS position error."""
    from wmr_mj.metrics import METRIC_NAMES

    def make(rms: float, diverged: bool = False) -> dict[str, float | bool]:
        return {k: 0.0 for k in METRIC_NAMES} | {"rms_position_error_m": rms, "diverged": diverged}

    return make


# -------------------------------------------------------------------------- ports, servers


@pytest.fixture(scope="session")
def free_port() -> Callable[[], int]:
    """``free_port()``: a TCP port on 127.0.0.1 that nothing listens on (just now)."""
    return rerun_server.free_port


@pytest.fixture(scope="session")
def grpc_server() -> Callable[[Path], contextlib.AbstractContextManager[str]]:
    """``with grpc_server(save) as url``: a real Rerun gRPC server saving what arrives."""
    return rerun_server.grpc_server


@pytest.fixture(scope="session")
def wait_stable() -> Callable[..., None]:
    """``wait_stable(path, settle=0.5, timeout=20)``: until a file a server writes is whole."""
    return rerun_server.wait_stable
