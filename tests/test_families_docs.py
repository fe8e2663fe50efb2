"""Every command of docs/families.md runs and exits 0."""

from __future__ import annotations

import re
import shlex
from pathlib import Path

import pytest

from wmr_mj.cli import main

PAGE = (Path(__file__).resolve().parents[1] / "docs" / "families.md").read_text(encoding="utf-8")
COMMANDS = [
    line.split("  #")[0].strip()
    for block in re.findall(r"```bash\n(.*?)```", PAGE, flags=re.S)
    for line in block.splitlines()
    if line.strip()
]


def test_the_page_has_commands():
    assert len(COMMANDS) >= 4 and all(c.startswith("wmr-mj ") for c in COMMANDS)


@pytest.mark.slow
@pytest.mark.parametrize("command", COMMANDS, ids=[c[:50] for c in COMMANDS])
def test_a_families_page_command_runs(command, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    assert main(shlex.split(command)[1:]) == 0, command
