"""The package's layers, as import-linter's contract in pyproject.toml holds them.

``lint-imports`` reads the imports without running them; the contract is the layer order of
docs/architecture.md (one folder a layer, each using only those below it) and no import cycle
between the modules of any one package. import-linter leaves out imports made for type
checking only (``exclude_type_checking_imports``); the AST check below counts them, and
imports inside functions, between the modules of every subpackage.
"""

from __future__ import annotations

import ast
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


def _imported(path: Path, package: str) -> set[str]:
    """Every ``wmr_mj`` module ``path`` (a module of ``package``) names in any import."""
    found: set[str] = set()
    for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
        if isinstance(node, ast.Import):
            found |= {a.name for a in node.names}
        elif isinstance(node, ast.ImportFrom):
            if node.level:  # relative: 1 is ``package`` itself, 2 its parent, ...
                up = package.split(".")[: package.count(".") + 2 - node.level]
                module = ".".join([*up, node.module] if node.module else up)
            else:
                module = node.module or ""
            found |= {module} | {f"{module}.{a.name}" for a in node.names}
    return {m for m in found if m.startswith("wmr_mj.")}


def _sibling_cycles(root: Path) -> list[str]:
    """Import cycles between the children of each subpackage of the package at ``root``.

    A child is a module or a subpackage (with everything in it); an edge, any import one
    child's code makes of another's, type-only and inside functions included.
    """
    modules: dict[str, tuple[Path, str]] = {}
    for path in root.rglob("*.py"):
        parts = ["wmr_mj", *path.relative_to(root).with_suffix("").parts]
        if parts[-1] == "__init__":
            parts.pop()
            modules[".".join(parts)] = (path, ".".join(parts))
        else:
            modules[".".join(parts)] = (path, ".".join(parts[:-1]))
    imports = {m: _imported(path, pkg) for m, (path, pkg) in modules.items()}
    cycles = []
    for pkg in sorted({pkg for m, (_, pkg) in modules.items() if m == pkg and "." in pkg}):
        depth = pkg.count(".") + 1

        def child(name: str, pkg: str = pkg, depth: int = depth) -> str | None:
            return name.split(".")[depth] if name.startswith(pkg + ".") else None

        edges: dict[str, set[str]] = {}
        for m, names in imports.items():
            if (a := child(m)) is not None:
                kids = {child(n) for n in names} & {child(k) for k in modules}
                edges.setdefault(a, set()).update(k for k in kids if k not in (None, a))
        state: dict[str, int] = {}  # 1: on the path, 2: done

        def visit(a: str, path: list[str], pkg: str = pkg, edges=edges, state=state) -> None:
            state[a] = 1
            for b in sorted(edges.get(a, ())):
                if state.get(b) == 1:
                    cycles.append(f"{pkg}: {' -> '.join([*path[path.index(b) :], b])}")
                elif b not in state:
                    visit(b, [*path, b])
            state[a] = 2

        for a in sorted(edges):
            if a not in state:
                visit(a, [a])
    return cycles


def test_no_import_cycle_between_modules_type_only_imports_included():
    assert _sibling_cycles(ROOT / "src" / "wmr_mj") == []


@pytest.mark.parametrize(
    ("module", "line", "members"),
    [
        ("sim/export.py", "if TYPE_CHECKING:\n    from .trace import Run", {"export", "trace"}),
        ("viz/scene.py", "def _late():\n    from . import live", {"scene", "live"}),
    ],
    ids=["type-only", "in-a-function"],
)
def test_the_cycle_check_sees_type_only_and_late_imports(copy, module, line, members):
    path = copy / "src" / "wmr_mj" / module
    path.write_text(path.read_text(encoding="utf-8") + f"\n{line}\n", encoding="utf-8")
    package = "wmr_mj." + module.split("/")[0]
    found = _sibling_cycles(copy / "src" / "wmr_mj")
    loops = [set(c.split(": ")[1].split(" -> ")) for c in found if c.startswith(package + ":")]
    assert any(members <= loop for loop in loops), found
