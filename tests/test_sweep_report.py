"""The sweep's table and figures, from a hand-made sweep JSON with known statistics."""

from __future__ import annotations

import pytest

from wmr_mj.experiments import sweep_report


def _entry(mean, lo, hi, rate=0.0, paired=None):
    return {
        "rms_position_error_m": mean + 0.5,  # the nominal member: not what the table shows
        "max_position_error_m": 2 * mean,
        "diverged": False,
        "members": [],
        "summary": {
            "rms_position_error_m": {"mean": mean, "ci95": [lo, hi]},
            "max_position_error_m": {"mean": 2 * mean, "ci95": [2 * lo, 2 * hi]},
            "rms_heading_error_rad": {"mean": 0.1, "ci95": [0.05, 0.15]},
            "effort_Nm2s": {"mean": 1.0, "ci95": [0.5, 1.5]},
            "saturation_fraction": {"mean": 0.0, "ci95": [0.0, 0.0]},
            "diverged": {"rate": rate, "ci95": [0.0, 0.3]},
        },
        "paired": paired or {},
    }


DATA = {
    "axes": {"terrain.mu": [0.3, 0.9], "reference.v": [1.0, 2.0]},
    "points": [
        {
            "overrides": {"terrain.mu": mu, "reference.v": v},
            "results": {
                "wet": {
                    "paper_tc": _entry(
                        0.1 * mu,
                        0.05,
                        0.2,
                        paired={
                            "uncompensated": {
                                "rms_position_error_m": {
                                    "mean_diff": -0.25,
                                    "ci95": [-0.5, -0.125],
                                    "win_rate": 0.75,
                                }
                            }
                        },
                    ),
                    "uncompensated": _entry(0.2, 0.1, 0.3, rate=0.25),
                }
            },
        }
        for mu in (0.3, 0.9)
        for v in (1.0, 2.0)
    ],
}


def test_table_has_a_row_per_point_and_controller_with_means_intervals_and_pairs():
    table = sweep_report.markdown_table(DATA, baseline="uncompensated")
    lines = table.splitlines()
    assert lines[0].startswith("| terrain.mu | reference.v | controller | rms pos [m]")
    assert len(lines) == 2 + 4 * 2
    assert "| 0.3 | 1 | paper_tc | 0.03 [0.05, 0.2] | 0.06 [0.1, 0.4] | 0 [0, 0.3] |" in table
    assert "| -0.25 [-0.5, -0.125] | 0.75 |" in table
    assert (
        "| 0.9 | 2 | uncompensated | 0.2 [0.1, 0.3] | 0.4 [0.2, 0.6] | 0.25 [0, 0.3] |  |  |"
        in table
    )


def test_one_member_points_show_the_nominal_value_alone():
    data = {
        "axes": {"terrain.mu": [0.5]},
        "points": [
            {
                "overrides": {"terrain.mu": 0.5},
                "results": {
                    "s": {
                        "paper": {
                            "rms_position_error_m": 0.125,
                            "max_position_error_m": 0.5,
                            "diverged": True,
                            "members": [],
                        }
                    }
                },
            }
        ],
    }
    assert "| 0.5 | paper | 0.125 | 0.5 | 1 |" in sweep_report.markdown_table(data)


@pytest.mark.slow
def test_a_png_per_metric(tmp_path):
    pytest.importorskip("matplotlib", reason="the plots extra is not installed")
    files = sweep_report.plot_files(tmp_path, "wet")
    sweep_report.write_plots(DATA, files, "wet")
    assert [f.name for f in files] == [f"wet_{m}.png" for m, _ in sweep_report.PLOT_METRICS]
    for f in files:
        assert f.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert not list(tmp_path.glob(".*"))
