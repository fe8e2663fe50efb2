"""Who owns what (one module steps MuJoCo), and the files comments cite exist.

``plants/mujoco/worlds.py`` holds the members' models and data, as MjData or as rows of one
``mujoco.batch.Batch``; stepping them anywhere else would bypass its bookkeeping (which rows
have stepped, the batch or the data).
"""

from __future__ import annotations

import ast
import re
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
ROOT = REPO / "src" / "wmr_mj"  # the source tree, wherever the package is installed
STEPPERS = {"mj_step", "mj_step1", "mj_step2", "rollout", "batch"}
"""MuJoCo's functions (and module) that advance a simulation."""


def test_one_module_steps_mujoco():
    owner = Path("plants/mujoco/worlds.py")
    uses: dict[str, list[str]] = {}
    for path in sorted(ROOT.rglob("*.py")):
        tree = ast.parse(path.read_text(encoding="utf-8"))
        for node in ast.walk(tree):
            name = None
            if isinstance(node, ast.Attribute) and isinstance(node.value, ast.Name):
                if node.value.id == "mujoco" and node.attr in STEPPERS:
                    name = f"mujoco.{node.attr}"
            elif isinstance(node, ast.ImportFrom) and (node.module or "").startswith("mujoco"):
                picked = {a.name for a in node.names} & STEPPERS
                if picked or node.module == "mujoco.batch":
                    name = f"from {node.module} import {', '.join(a.name for a in node.names)}"
            elif isinstance(node, ast.Import):
                name = next((a.name for a in node.names if a.name == "mujoco.batch"), None)
            if name is not None:
                uses.setdefault(str(path.relative_to(ROOT)), []).append(f"{node.lineno}: {name}")
    assert set(uses) == {str(owner)}, uses


PATH = re.compile(r"(?<![\w/.-])((?:[\w-]+/)+[\w-]+\.(?:py|toml|xml|json|md))\b")
"""A file path with at least one folder, as comments and docs cite them."""
CHECKED = ("tests", "benchmarks", "scripts", "examples", "src")
"""First folders of repository paths checked (docs/ links are the site builder's)."""


def _cited(text: str) -> list[tuple[int, str]]:
    return [(text[: m.start()].count("\n") + 1, m.group(1)) for m in PATH.finditer(text)]


def test_the_files_comments_and_docs_cite_exist():
    """Paths into the package (``plants/mujoco/params.py``) or the repository must exist."""
    packages = {p.name for p in ROOT.iterdir() if (p / "__init__.py").exists()}
    sources = [*ROOT.rglob("*.py"), *ROOT.rglob("*.toml"), *(REPO / "docs").rglob("*.md")]
    missing = []
    for source in [*sources, REPO / "README.md"]:
        for line, path in _cited(source.read_text(encoding="utf-8")):
            first = path.split("/")[0]
            if first in packages:
                ok = (ROOT / path).exists()
            elif first in CHECKED:
                ok = (REPO / path).exists()
            else:
                continue
            if not ok:
                missing.append(f"{source.relative_to(REPO)}:{line}: {path}")
    assert missing == [], missing
