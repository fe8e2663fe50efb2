"""docs/formats.md names every key the outputs have: metrics, and the compare JSON's."""

from __future__ import annotations

import re
from pathlib import Path

from wmr_mj.experiments.results import PAIRED_METRICS, compare_results
from wmr_mj.metrics import METRIC_NAMES

PAGE = (Path(__file__).parents[1] / "docs" / "formats.md").read_text()


def _metric_rows() -> list[str]:
    section = PAGE.split("## Metrics", 1)[1].split("\n## ", 1)[0]
    return re.findall(r"^\| `([A-Za-z_0-9]+)` \|", section, flags=re.M)


def test_metrics_table_is_metric_names_in_order() -> None:
    assert _metric_rows() == list(METRIC_NAMES)


def test_compare_json_keys_are_documented() -> None:
    def member(rms: float, diverged: bool) -> dict[str, object]:
        m: dict[str, object] = {k: 1.0 for k in METRIC_NAMES}
        m.update(rms_position_error_m=rms, diverged=diverged)
        return m

    out = compare_results(
        {"s": {"a": [member(0.1, False), member(0.2, True)], "b": [member(0.3, False)] * 2}}
    )
    entry = out["s"]["a"]
    assert set(entry) == {*METRIC_NAMES, "members", "summary", "paired"}
    section = PAGE.split("## Compare JSON", 1)[1].split("\n## ", 1)[0]
    for key in [*entry["summary"]["rms_position_error_m"], *entry["summary"]["diverged"]]:
        assert f'"{key}"' in section, key
    for key in entry["paired"]["b"]["rms_position_error_m"]:
        assert f'"{key}"' in section, key
    assert list(entry["paired"]["b"]) == list(PAIRED_METRICS)
    for name in PAIRED_METRICS:
        assert f"`{name}`" in section, name
