"""Traces out: Arrow and pandas tables with units, ``wmr-mj run --trace`` as Parquet or CSV."""

from __future__ import annotations

import errno
import sys

import numpy as np
import pyarrow as pa
import pyarrow.csv as pcsv
import pyarrow.parquet as pq
import pytest

from wmr_mj.cli import main
from wmr_mj.sim import CHANNELS, simulate
from wmr_mj.sim.export import UNITS, write_trace
from wmr_mj.types import TRUTH_UNITS, Truth

QUICK = ["--set", "duration=0.1", "--set", "eval_window=[0.0, 0.1]"]


@pytest.fixture(scope="module")
def run(short):
    # kanayama_pi: its slip, observer and adaptive internals are NaN, which the files keep.
    return simulate(short("wet_patch", 0.1), "kanayama_pi")


def _same(a: np.ndarray, b: np.ndarray) -> bool:
    return bool(np.array_equal(a, b, equal_nan=True))


def test_every_channel_has_a_unit():
    assert list(UNITS) == list(CHANNELS)
    assert UNITS["t"] == "s" and UNITS["tau_L"] == "N m" and UNITS["slip_L"] == "1"


def test_the_truth_channels_are_the_truths_fields_with_their_declared_units():
    fields = Truth._fields
    assert CHANNELS[1 : 1 + len(fields)] == fields  # together, in the record's order
    assert list(TRUTH_UNITS) == list(fields)
    assert {c: UNITS[c] for c in fields} == TRUTH_UNITS
    assert TRUTH_UNITS["normal_L"] == "N" and TRUTH_UNITS["theta"] == "rad"
    assert TRUTH_UNITS["slip_angle_R"] == "rad" and TRUTH_UNITS["skid_u"] == "m/s"


def test_the_arrow_table_is_the_trace_with_units(run):
    table = run.to_arrow()
    assert table.column_names == list(CHANNELS)
    assert table.num_rows == len(run.trace["t"]) == 50  # 0.1 s at 2 ms: a row a period
    for field in table.schema:
        assert field.type == pa.float64()
        assert field.metadata == {b"unit": UNITS[field.name].encode()}
        assert _same(table.column(field.name).to_numpy(), run.trace[field.name]), field.name
    meta = table.schema.metadata
    assert meta[b"scenario"] == b"wet_patch" and meta[b"controller"] == b"kanayama_pi"
    assert meta[b"member"] == b"0" and float(meta[b"control_dt"]) == 0.002
    assert np.isnan(run.trace["slip_L_hat"]).all()  # the NaN case is exercised


def test_to_frame_is_the_trace_in_pandas(run):
    frame = run.to_frame()
    assert list(frame.columns) == list(CHANNELS) and len(frame) == 50
    for name in CHANNELS:
        assert _same(frame[name].to_numpy(), run.trace[name]), name
    assert frame.attrs["units"] == UNITS
    assert (frame.attrs["scenario"], frame.attrs["controller"]) == ("wet_patch", "kanayama_pi")


def test_to_frame_without_pandas_says_what_to_install(run, monkeypatch):
    monkeypatch.setitem(sys.modules, "pandas", None)  # import pandas -> ImportError
    with pytest.raises(ImportError, match=r"^Run\.to_frame\(\) needs pandas: pip install pandas"):
        run.to_frame()


@pytest.mark.parametrize("suffix", [".parquet", ".csv", ".CSV"])
def test_run_writes_the_trace_by_suffix(tmp_path, capsys, run, suffix):
    path = tmp_path / f"trace{suffix}"
    argv = ["run", "wet_patch", "--controller", "kanayama_pi", *QUICK, "--no-rrd"]
    assert main([*argv, "--out", str(tmp_path), "--trace", str(path)]) == 0
    assert f"trace: {path}" in capsys.readouterr().out
    if suffix == ".parquet":
        table = pq.read_table(path)
        assert table.schema.field("tau_L").metadata == {b"unit": b"N m"}
    else:
        assert path.read_text().splitlines()[0] == ",".join(f'"{c}"' for c in CHANNELS)
        assert ",,,,,," in path.read_text()  # NaN is an empty field (a blank cell)
        table = pcsv.read_csv(path)
    assert table.column_names == list(CHANNELS)
    for name in CHANNELS:  # the same numbers as the run in-process, bit for bit
        got = table.column(name).cast(pa.float64()).to_numpy(zero_copy_only=False)
        assert _same(got, run.trace[name]), name
    assert sorted(p.name for p in tmp_path.iterdir()) == [
        path.name,
        "wet_patch_kanayama_pi.metrics.json",
    ]  # no temporary left


@pytest.mark.parametrize(
    ("trace", "message"),
    [
        ("t.xlsx", "--trace {p}: unknown suffix '.xlsx'; expected .parquet or .csv"),
        ("trace", "--trace {p}: unknown suffix '(none)'; expected .parquet or .csv"),
        ("sub/", "--trace {p}: ends with a separator; expected a file path"),
        ("m.json", "--trace {p}: is also the file of --metrics"),
    ],
)
def test_a_bad_trace_path_is_one_line_exit_2_before_the_run(tmp_path, capsys, trace, message):
    path = f"{tmp_path}/{trace}"
    argv = ["run", "dry_circle", *QUICK, "--rrd", str(tmp_path / "r.rrd")]
    argv += ["--metrics", str(tmp_path / "m.json"), "--trace", path]
    assert main(argv) == 2
    err = capsys.readouterr().err
    assert message.format(p=path) in err and err.count("\n") == 1, err
    assert not list(tmp_path.iterdir())  # nothing ran, nothing written


def test_the_trace_may_not_be_the_scenario_file(tmp_path, capsys):
    scenario = tmp_path / "my.csv"
    scenario.write_text('name = "mine"\n')
    argv = ["run", str(scenario), *QUICK, "--no-rrd", "--out", str(tmp_path)]
    assert main([*argv, "--trace", str(scenario)]) == 2
    assert "is the input file" in capsys.readouterr().err
    assert scenario.read_text() == 'name = "mine"\n'


def test_a_failed_write_leaves_the_old_file_and_no_temporary(tmp_path, monkeypatch, run):
    path = tmp_path / "t.parquet"
    path.write_bytes(b"older")

    def full_disk(table, where, **kwargs):
        with open(where, "wb") as f:
            f.write(b"PAR1 partial")
        raise OSError(errno.ENOSPC, "No space left on device")

    monkeypatch.setattr(pq, "write_table", full_disk)
    from wmr_mj.errors import OutputError

    with pytest.raises(OutputError, match=r"t\.parquet: cannot write \(No space left on device\)"):
        write_trace(path, run)
    assert path.read_bytes() == b"older"
    assert [p.name for p in tmp_path.iterdir()] == ["t.parquet"]
