"""scripts/family_table.py: the family study's tables from compare JSONs, hand-worked."""

from __future__ import annotations

import json
import sys
from pathlib import Path

import pytest

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "scripts"))

import family_table


def _entry(values, diverged=()):
    return {
        "members": [
            {"rms_position_error_m": v, "diverged": i in diverged} for i, v in enumerate(values)
        ]
    }


def _write(folder: Path, fam: str, tag: str, per: dict) -> None:
    (folder / f"{fam}.{tag}.json").write_text(json.dumps({fam: per}), encoding="utf-8")


def test_tables_against_hand_worked_values(tmp_path):
    base = [0.10, 0.20, 0.30, 0.40]
    for fam, scale in (("f", 1.0), ("s", 2.0)):
        default = {"paper": _entry([v * scale for v in base]), "uncompensated": _entry(base)}
        # tuned paper: 10 mm better on every draw in f; 10 mm worse in s
        shift = -0.01 if fam == "f" else 0.01
        tuned = {
            "paper": _entry([v * scale + shift for v in base]),
            "uncompensated": _entry(base),
        }
        _write(tmp_path, fam, "default", default)
        _write(tmp_path, fam, "mean", tuned)
        _write(tmp_path, fam, "cvar0.2", tuned)
    text = family_table.tables(tmp_path, "f", "s")
    row = next(line for line in text.splitlines() if line.startswith("| `paper` | `mean`"))
    cells = [c.strip() for c in row.split("|")[1:-1]]
    assert cells[2].startswith("-10.0 [-10.0, -10.0]")
    assert cells[3] == f"{-0.01 / 0.25:+.1%}"  # mean 0.25 m in f
    assert cells[4].startswith("+10.0 [+10.0, +10.0]")
    assert cells[5] == f"{0.01 / 0.5:+.1%}"  # mean 0.5 m in s
    assert cells[6] == f"{0.01 / 0.5 + 0.01 / 0.25:+.1%}"  # the gap
    assert "| `s` | default | `paper` | +250.0 [" in text  # 2x the baseline's 0.25 m


def test_a_diverged_draw_is_left_out_and_counted(tmp_path):
    for fam in ("f", "s"):
        per = {
            "paper": _entry([0.1, 0.2, 0.3], diverged={1}),
            "uncompensated": _entry([0.1, 0.1, 0.3]),
        }
        for tag in family_table.TAGS:
            _write(tmp_path, fam, tag, per)
    text = family_table.tables(tmp_path, "f", "s")
    assert "| `f` | default | `paper` | +0.0 [+0.0, +0.0], div 1/0 |" in text
    one = family_table.pair(_entry([0.1, 0.2], diverged={1}), _entry([0.1, 0.1]))
    assert family_table.cell(one) == "+0.0 (no interval: 1 pair), div 1/0"


def test_a_missing_file_is_exit_2(tmp_path, capsys):
    assert family_table.main([str(tmp_path)]) == 2
    assert "cannot read a compare JSON" in capsys.readouterr().err


@pytest.mark.parametrize("content", ["[]", '{"a": {}, "b": {}}'])
def test_a_json_of_other_shape_is_refused(tmp_path, content):
    (tmp_path / "x.json").write_text(content)
    with pytest.raises(SystemExit, match="one family"):
        family_table.load(tmp_path / "x.json")
