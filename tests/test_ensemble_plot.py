"""The ensemble strip plot (extra ``plots``) from a hand-made compare JSON."""

from __future__ import annotations

import pytest

from wmr_mj.experiments.results import compare_results

pytest.importorskip("matplotlib")


def test_member_plot_writes_a_png_for_every_scenario(tmp_path, metrics_row):
    _m = metrics_row
    from wmr_mj.experiments.plots import member_plot

    results = compare_results(
        {
            "a": {"x": [_m(0.1), _m(0.2), _m(3.0, True)], "y": [_m(0.1), _m(0.1), _m(0.1)]},
            "b": {"x": [_m(0.01), _m(0.011), _m(0.012)], "y": [_m(0.02), _m(0.02), _m(0.03)]},
        }
    )
    out = tmp_path / "p.png"
    member_plot(out, results, title="t")
    data = out.read_bytes()
    assert data[:8] == b"\x89PNG\r\n\x1a\n" and len(data) > 10_000
    assert not list(tmp_path.glob(".*"))  # written atomically: no temporary left
