"""``scripts/tuned_vs_default.py``: the pairing of two compare JSONs, checked by hand."""

from __future__ import annotations

import importlib.util
import json
from pathlib import Path
from types import ModuleType

import pytest

SCRIPT = Path(__file__).resolve().parents[1] / "scripts" / "tuned_vs_default.py"


def _script() -> ModuleType:
    spec = importlib.util.spec_from_file_location("tuned_vs_default", SCRIPT)
    assert spec is not None and spec.loader is not None
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


def _compare(errors: dict[str, list[float | None]]) -> dict:
    """A compare JSON of one scenario; None marks a diverged member."""
    return {
        "wet": {
            name: {"members": [{"rms_position_error_m": e, "diverged": e is None} for e in values]}
            for name, values in errors.items()
        }
    }


def test_pairs_members_and_counts_divergence(tmp_path: Path) -> None:
    default = _compare({"paper_tc": [0.05, 0.06, 0.07, 0.08], "uncompensated": [0.04] * 4})
    # tuned: 10 mm better on every member but the last, which diverged
    tuned = _compare({"paper_tc": [0.04, 0.05, 0.06, None], "uncompensated": [0.04] * 4})
    a, b = tmp_path / "d.json", tmp_path / "t.json"
    a.write_text(json.dumps(default))
    b.write_text(json.dumps(tuned))
    out = tmp_path / "page.md"
    assert _script().main([str(a), str(b), "--out", str(out)]) == 0
    text = out.read_text()
    row = next(line for line in text.splitlines() if "`paper_tc` | -10.0" in line)
    assert "| 1.00 of 3 | 0, 1 | better |" in row
    # at the defaults paper_tc is 10-40 mm worse than uncompensated on every member
    assert "| `wet` | `paper_tc` | +25.0 [" in text
    assert text.count("| worse |") == 1


def test_unreadable_input_exits_2(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    bad = tmp_path / "bad.json"
    bad.write_bytes(b"\x00\x01")
    assert _script().main([str(bad), str(bad)]) == 2
    assert str(bad) in capsys.readouterr().err
