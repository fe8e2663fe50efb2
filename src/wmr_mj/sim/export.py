"""A run's trace as a table: Arrow, pandas, and Parquet or CSV files with the channels' units.

One row a control period, one column a channel of :data:`wmr_mj.sim.CHANNELS` (float64, in
that order), then those its controller declared. :data:`UNITS` gives each common channel's SI
unit, the controller's registration those it declared (:func:`units`); a Parquet file carries
it in each column's field metadata (key ``unit``), with the run's scenario, controller and
member in the file's metadata. A CSV file has one header line of channel names and nothing
else, so that any reader takes it as it is (NaN is an empty field); its units are those of
:func:`units`.
pyarrow comes with rerun-sdk; pandas is needed only for :func:`to_frame`.
"""

from __future__ import annotations

import os
from collections.abc import Mapping
from pathlib import Path
from typing import TYPE_CHECKING, Any, Protocol

from ..control import registry
from ..errors import InputError
from ..types import INTERNALS, TRUTH_UNITS

if TYPE_CHECKING:
    import numpy as np
    import pyarrow as pa

    from ..scenario import Scenario


class Run(Protocol):
    """What a trace's export reads of a run; :class:`wmr_mj.sim.trace.Run` is one.

    (A protocol, so that this module needs nothing of :mod:`.trace`, which uses it.)
    """

    @property
    def scenario(self) -> Scenario:
        """The member's scenario (its name, member index and control step)."""
        ...

    @property
    def controller(self) -> str:
        """The controller's name."""
        ...

    @property
    def trace(self) -> Mapping[str, np.ndarray]:
        """Channel -> (periods,) float64 samples: :data:`wmr_mj.sim.CHANNELS`, then declared."""
        ...


UNITS: dict[str, str] = {
    "t": "s",
    **TRUTH_UNITS,
    "x_r": "m", "y_r": "m", "theta_r": "rad", "v_r": "m/s", "omega_r": "rad/s",
    "e_x": "m", "e_y": "m", "e_theta": "rad",
    "tau_L": "N m", "tau_R": "N m",
    "psi_L": "rad/s", "psi_R": "rad/s",
    **INTERNALS,
}  # fmt: skip
"""Channel -> SI unit (``"1"``: a ratio, a friction coefficient or a 1.0/0.0 flag), in the
trace's order; the truth's and the common internals' as :mod:`wmr_mj.types` declares them."""

FORMATS: dict[str, str] = {".parquet": "parquet", ".csv": "csv"}
"""File suffix -> trace file format."""


def trace_format(label: str, path: str | os.PathLike[str]) -> str:
    """The format of a trace file by its suffix (lower case), checked before a run.

    Raises:
        InputError: the suffix is neither ``.parquet`` nor ``.csv``, naming ``label``.
    """
    suffix = Path(os.fspath(path)).suffix.lower()
    if suffix not in FORMATS:
        raise InputError(
            f"{label} {os.fspath(path)}: unknown suffix {suffix or '(none)'!r}; "
            "expected .parquet or .csv"
        )
    return FORMATS[suffix]


def _columns(run: Run) -> list[str]:
    return list(run.trace)  # the trace's own order: that of CHANNELS, then the declared


def units(run: Run) -> dict[str, str]:
    """Each channel of ``run``'s trace -> its SI unit, in the trace's order.

    Raises:
        KeyError: a channel neither common nor declared by the run's controller.
    """
    spec = registry.controllers().get(run.controller)
    declared = {} if spec is None else spec.channels
    return {c: UNITS[c] if c in UNITS else declared[c] for c in _columns(run)}


def to_arrow(run: Run) -> pa.Table:
    """The trace as an Arrow table: a float64 column a channel, its unit in its metadata.

    The table's metadata holds ``scenario``, ``controller``, ``member`` and ``control_dt``
    (s), as text.
    """
    import pyarrow as pa

    fields, arrays = [], []
    for name, unit in units(run).items():
        fields.append(pa.field(name, pa.float64(), metadata={"unit": unit}))
        arrays.append(pa.array(run.trace[name], type=pa.float64()))
    meta = {
        "scenario": run.scenario.name,
        "controller": run.controller,
        "member": str(run.scenario.member),
        "control_dt": repr(run.scenario.plant.control_dt),
    }
    return pa.Table.from_arrays(arrays, schema=pa.schema(fields, metadata=meta))


def to_frame(run: Run) -> Any:
    """The trace as a pandas DataFrame, a column a channel; ``attrs["units"]`` has the units.

    Raises:
        ImportError: pandas is not installed.
    """
    try:
        import pandas as pd
    except ImportError:
        raise ImportError(
            "Run.to_frame() needs pandas: pip install pandas (or use Run.to_arrow())"
        ) from None
    names = _columns(run)
    frame = pd.DataFrame({name: run.trace[name] for name in names}, columns=names)
    frame.attrs["units"] = units(run)
    frame.attrs["scenario"], frame.attrs["controller"] = run.scenario.name, run.controller
    frame.attrs["member"] = run.scenario.member
    return frame


def write_trace(path: str | Path, run: Run) -> None:
    """Write the trace to ``path`` atomically, as Parquet or CSV by its suffix.

    Raises:
        InputError: the suffix is neither ``.parquet`` nor ``.csv``.
        OutputError: the file cannot be written.
    """
    import pyarrow as pa

    from ..atomic import atomic_path

    kind = trace_format("trace", path)
    table = to_arrow(run)
    with atomic_path(path) as tmp:
        if kind == "parquet":
            import pyarrow.parquet as pq

            pq.write_table(table, tmp)
        else:
            import pyarrow.compute as pc
            import pyarrow.csv as pcsv

            # NaN as an empty field: a blank cell in a spreadsheet, NaN in pandas and numpy.
            blank = [pc.if_else(pc.is_nan(col), None, col) for col in table.columns]
            pcsv.write_csv(pa.Table.from_arrays(blank, schema=table.schema), tmp)
