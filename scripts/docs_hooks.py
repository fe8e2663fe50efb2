"""MkDocs hooks (``hooks:`` in ``mkdocs.yml``): tables generated from the code at build time.

A page asks for a table with a marker on a line of its own, ``<!-- generated: NAME -->``,
where NAME is one of :data:`TABLES`; an unknown name fails the build.
"""

from __future__ import annotations

import os
import re
import sys
from pathlib import Path
from typing import Any

ROOT = Path(__file__).resolve().parents[1]
sys.path[:0] = [str(ROOT / "src"), str(ROOT / "scripts")]
os.environ.setdefault("MUJOCO_GL", "egl")

import docs_tables  # noqa: E402

TABLES = {
    "scenario-keys": docs_tables.scenario_keys,
    "scenarios": docs_tables.bundled_scenarios,
    "controllers": docs_tables.controller_table,
    "cli-help": docs_tables.cli_help,
    "suite-gates": docs_tables.suite_gates,
}
"""Marker name -> the function that writes its markdown."""

_MARKER = re.compile(r"^<!-- generated: ([\w-]+) -->$", re.M)
_CACHE: dict[str, str] = {}


def _table(match: re.Match[str]) -> str:
    name = match.group(1)
    if name not in TABLES:
        raise KeyError(f"<!-- generated: {name} -->: expected one of {', '.join(TABLES)}")
    if name not in _CACHE:
        _CACHE[name] = TABLES[name]()
    return _CACHE[name]


def on_page_markdown(markdown: str, page: Any, config: Any, files: Any) -> str:
    """Replace every ``<!-- generated: NAME -->`` line of a page by its table."""
    return _MARKER.sub(_table, markdown)
