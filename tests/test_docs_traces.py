"""Every snippet of docs/traces.md runs, in order, in one folder: the commands, then Python."""

from __future__ import annotations

import re
import shlex
from pathlib import Path

import numpy as np
import pytest

from wmr_mj.cli import main

PAGE = Path(__file__).resolve().parents[1] / "docs" / "traces.md"
TEXT = PAGE.read_text(encoding="utf-8")


def _blocks() -> list[tuple[str, str]]:
    """``(language, text)`` of each fenced block of the page, in order."""
    return re.findall(r"```(python|sh)\n(.*?)```", TEXT, flags=re.S)


@pytest.mark.slow
def test_every_snippet_of_the_traces_page_runs(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    blocks = _blocks()
    assert [lang for lang, _ in blocks].count("sh") == 1 and len(blocks) >= 6
    namespace: dict = {}
    for lang, text in blocks:
        if lang == "sh":
            for line in text.splitlines():
                argv = shlex.split(line)
                assert argv[0] == "wmr-mj", line
                assert main(argv[1:]) == 0, line
        else:
            exec(compile(text, str(PAGE), "exec"), namespace)
    assert {"wet.parquet", "wet.csv", "wet.rrd"} <= {p.name for p in tmp_path.iterdir()}
    # The file's numbers are the in-process run's, bit for bit (the same scenario and 2 s).
    wet, run = namespace["wet"], namespace["run"]
    for name in ("x", "tau_L", "slip_L_hat", "m_hat"):
        assert np.array_equal(wet[name].to_numpy(), run.trace[name], equal_nan=True), name


def test_the_units_table_is_the_code_s():
    from wmr_mj.sim.export import UNITS

    section = TEXT.split("## The units", 1)[1].split("\n## ", 1)[0]
    table: dict[str, str] = {}
    for line in section.splitlines():
        cells = [c.strip() for c in line.strip().strip("|").split("|")]
        if len(cells) == 2 and cells[0].startswith("`"):
            for channel in re.findall(r"`(\w+)`", cells[0]):
                assert channel not in table, channel
                table[channel] = cells[1]
    assert table == UNITS
