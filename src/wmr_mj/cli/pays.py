"""``wmr-mj compare --family F --plots DIR [--map K1,K2]``: where compensation pays.

The request is checked with the other outputs, before anything runs; after the runs
:meth:`Pays.write` bins each family's paired differences (:mod:`wmr_mj.experiments.pays`)
and draws them (:mod:`wmr_mj.experiments.pays_plots`).
"""

from __future__ import annotations

import argparse
from pathlib import Path
from typing import Any

from ..errors import InputError
from .json_text import to_json
from .outputs import check_folder


class Pays:
    """What ``--plots DIR`` (and ``--map``) draws of each family, its files known up front."""

    def __init__(
        self,
        folder: Path,
        families: list[Any],
        controllers: list[str],
        baseline: str,
        map_keys: tuple[str, str] | None,
    ) -> None:
        from ..experiments.pays_plots import plot_paths

        self.folder, self.families, self.baseline, self.map_keys = (
            folder, families, baseline, map_keys
        )  # fmt: skip
        self.others = [c for c in controllers if c != baseline]
        self.paths: list[Path] = []
        for f in families:
            self.paths.append(folder / f"{f.name}_pays.json")
            self.paths += plot_paths(folder, f.name, self.others, map_keys is not None)

    def write(self, results: Any) -> None:
        """The binned effects (JSON) and their plots, per family, from the compare JSON."""
        from ..atomic import write_text
        from ..experiments.pays import effects
        from ..experiments.pays_plots import along_plot, map_plot, plot_paths
        from ..experiments.report import MAIN_METRIC

        for f in self.families:
            data = effects(results[f.name], self.baseline, MAIN_METRIC, self.map_keys)
            write_text(self.folder / f"{f.name}_pays.json", to_json(data))
            along, *maps = plot_paths(self.folder, f.name, self.others, "map" in data)
            along_plot(along, f.name, data)
            for c, path in zip(self.others if maps else (), maps, strict=True):
                map_plot(path, f.name, c, data)


def pays_request(args: argparse.Namespace, families: list[Any], controllers: list[str]) -> Any:
    """The ``--plots``/``--map``/``--baseline`` request, checked; None without ``--plots``."""
    if args.plots is None:
        for flag, value in (("--map", args.map), ("--baseline", args.baseline)):
            if value is not None:
                raise InputError(f"{flag}: goes with --plots DIR")
        return None
    if not families:
        raise InputError("--plots: draws a family's effects; add --family FILE")
    from ..experiments.plots import require_matplotlib

    require_matplotlib("--plots")
    baseline = args.baseline or ("uncompensated" if "uncompensated" in controllers else None)
    if baseline not in controllers:
        raise InputError(
            f"--baseline {baseline!r}: expected one of the compared controllers "
            f"({', '.join(controllers)})"
        )
    if len(controllers) < 2:
        raise InputError("--plots: pairs controllers against --baseline; expected two or more")
    map_keys = None
    if args.map is not None:
        keys = [k.strip() for k in args.map.split(",")]
        if len(keys) != 2 or not all(keys) or keys[0] == keys[1]:
            raise InputError(f"--map {args.map!r}: expected two drawn keys KEY1,KEY2")
        for f in families:
            drawn = f.drawn_keys()
            for k in keys:
                if k not in drawn:
                    raise InputError(
                        f"--map {k}: not a key family {f.name} draws (expected one of: "
                        f"{', '.join(drawn)})"
                    )
        map_keys = (keys[0], keys[1])
    folder = check_folder("--plots", args.plots)
    return Pays(folder, families, controllers, baseline, map_keys)
