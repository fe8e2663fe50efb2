"""The documentation site: its Python examples run, and its generated tables cover the code."""

from __future__ import annotations

import dataclasses
import os
import re
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
DOCS = ROOT / "docs"
sys.path.insert(0, str(ROOT / "scripts"))

import docs_tables  # noqa: E402

SEQUENTIAL = {"traces.md"}
"""Pages whose blocks build on each other: tests/test_docs_traces.py runs them in order."""


def _python_blocks() -> list[tuple[str, int, str]]:
    out = []
    for page in sorted(DOCS.glob("*.md")):
        if page.name in SEQUENTIAL:
            continue
        blocks = re.findall(r"```python\n(.*?)```", page.read_text(encoding="utf-8"), flags=re.S)
        out += [(page.name, i, code) for i, code in enumerate(blocks)]
    return out


def _run(code: str, cwd: Path) -> subprocess.CompletedProcess[str]:
    env = {**os.environ, "PYTHONPATH": os.pathsep.join([str(cwd), str(ROOT / "src")])}
    return subprocess.run(
        [sys.executable, "-c", code], cwd=cwd, capture_output=True, text=True, timeout=600, env=env
    )


@pytest.mark.slow
@pytest.mark.parametrize(
    ("page", "index", "code"), _python_blocks(), ids=[f"{p}-{i}" for p, i, _ in _python_blocks()]
)
def test_docs_python_block_runs(page, index, code, tmp_path):
    # A fresh process each: an example may register a controller, which must not leak.
    result = _run(code, tmp_path)
    assert result.returncode == 0, f"{page}, python block {index}:\n{result.stderr[-2000:]}"


def test_unit_is_read_from_the_attribute_text():
    assert docs_tables.split_unit("wheel radius, m.") == ("wheel radius.", "m")
    assert docs_tables.split_unit("yaw rate of the circle, rad/s (radius ``v / omega``).") == (
        "yaw rate of the circle (radius ``v / omega``).",
        "rad/s",
    )
    assert docs_tables.split_unit("total yaw inertia, kg m^2.")[1] == "kg m^2"
    assert docs_tables.split_unit("clamp of the integral term, N m (0: the limit).") == (
        "clamp of the integral term (0: the limit).",
        "N m",
    )
    assert docs_tables.split_unit("run the adaptive law, or not.") == (
        "run the adaptive law, or not.",
        "",
    )


@pytest.mark.slow
def test_scenario_keys_cover_every_field_and_show_the_loaders_checks():
    from wmr_mj import controllers
    from wmr_mj.scenario import from_dict

    text = docs_tables.scenario_keys()
    s = from_dict({})
    for table, obj in [("robot", s.robot), ("sensors", s.sensors), ("reference", s.reference)]:
        for name in obj.__dataclass_fields__:
            assert f"| `{table}.{name}` |" in text, f"{table}.{name} missing"
    for name, spec in controllers().items():
        for field in (f.name for f in dataclasses.fields(spec.params_cls)):
            assert f"| `controller.{name}.{field}` |" in text, f"controller.{name}.{field}"
    # a single-field range from a dataclass and a relation from the loader's table
    assert re.search(r"\| `robot\.m` \| number \| `5\.0` \| kg \| a number > 0 \|", text)
    assert "a whole multiple (>= 1) of physics_dt = 0.001 s" in text
