"""The package's layers, as import-linter's contract in pyproject.toml holds them.

``lint-imports`` reads the imports without running them; the contract is the layer order of
docs/architecture.md (one folder a layer, each using only those below it) and no import cycle
between the modules of any one package.
"""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
LINT = shutil.which("lint-imports") or str(Path(sys.executable).with_name("lint-imports"))


def _lint(src: Path, config: Path) -> subprocess.CompletedProcess[str]:
    if not Path(LINT).is_file():
        pytest.fail("lint-imports is missing: pip install -e '.[test]' installs import-linter")
    env = {
        **os.environ,
        "PYTHONPATH": os.pathsep.join([str(src), os.environ.get("PYTHONPATH", "")]),
    }
    return subprocess.run(
        [LINT, "--no-cache", "--no-logo", str(config)],
        cwd=config.parent,
        env=env,
        capture_output=True,
        text=True,
        timeout=120,
    )


def test_the_layer_contracts_hold():
    out = _lint(ROOT / "src", ROOT / "pyproject.toml")
    assert out.returncode == 0, out.stdout + out.stderr
    assert "Contracts: 2 kept, 0 broken." in out.stdout, out.stdout


@pytest.fixture
def copy(tmp_path: Path) -> Path:
    """A copy of the package and its pyproject.toml to break."""
    shutil.copytree(ROOT / "src" / "wmr_mj", tmp_path / "src" / "wmr_mj",
                    ignore=shutil.ignore_patterns("__pycache__"))  # fmt: skip
    shutil.copy(ROOT / "pyproject.toml", tmp_path / "pyproject.toml")
    return tmp_path


@pytest.mark.slow
@pytest.mark.parametrize(
    ("module", "line", "broken"),
    [
        (
            "control/registry.py",
            "from ..sim import loop",
            "wmr_mj.control is not allowed to import wmr_mj.sim",
        ),
        (
            "plants/ideal.py",
            "from .. import config",
            "wmr_mj.plants is not allowed to import wmr_mj.config",
        ),
        ("viz/scene.py", "from . import live", "No cycles are allowed in wmr_mj.viz."),
    ],
    ids=["upward", "config-over-plants", "cycle"],
)
def test_a_broken_contract_fails(copy, module, line, broken):
    path = copy / "src" / "wmr_mj" / module
    path.write_text(path.read_text(encoding="utf-8") + f"\n{line}  # noqa\n", encoding="utf-8")
    out = _lint(copy / "src", copy / "pyproject.toml")
    assert out.returncode != 0
    assert broken in out.stdout, out.stdout
