"""``--set KEY=VALUE`` and ``--params FILE``: the overrides a command applies to scenarios."""

from __future__ import annotations

import argparse
from collections.abc import Sequence
from typing import Any

from ..errors import InputError


def set_overrides(items: Sequence[str] | None) -> dict[str, Any]:
    """The ``--set KEY=VALUE`` items as a key-path mapping (later items win)."""
    from ..config.keys import merge, parse_set

    return merge(*(dict([parse_set(item)]) for item in items or ()))


def add_override_args(parser: argparse.ArgumentParser, target: str) -> None:
    """Add ``--set KEY=VALUE`` and ``--params FILE`` (both repeatable), applied to ``target``."""
    parser.add_argument(
        "--set",
        action="append",
        metavar="KEY=VALUE",
        help=f"override a key of {target} (terrain.mu, terrain.patches[0].mu), value in TOML "
        "syntax (repeatable)",
    )
    add_params_arg(parser)


def add_params_arg(parser: argparse.ArgumentParser) -> None:
    """Add ``--params FILE`` (repeatable): TOML overlays applied before ``--set``."""
    parser.add_argument(
        "--params",
        action="append",
        metavar="FILE",
        help="TOML overlay of scenario keys (e.g. from tune --params-out), applied after the "
        "scenario file and before --set (repeatable; later files win)",
    )


def params_overlay(path: str) -> dict[str, Any]:
    """A ``--params`` file as key paths to values (tables flattened, arrays kept whole).

    A quoted key such as ``"terrain.patches[0].mu"`` is a key path.

    Raises:
        InputError: the file cannot be read, is not TOML or holds a key that is no key path
            (naming the file).
    """
    from ..config.keys import flatten
    from ..config.tomlfile import read_toml

    return flatten(read_toml(path, f"--params {path}"), f"--params {path}:")


def scenario_overrides(args: argparse.Namespace, refs: Sequence[str]) -> dict[str, Any]:
    """The overrides of ``--params`` files then ``--set`` items, in that order.

    Each ``--params`` file is checked on top of every scenario in ``refs`` as a scenario file
    is (unknown keys, types, ranges), so an error names the file.

    Raises:
        InputError: a file that cannot be read, is not TOML, or that a scenario refuses.
    """
    from ..config.keys import merge
    from ..scenario import load_scenario

    sources = [params_overlay(p) for p in getattr(args, "params", None) or ()]
    for path, overlay in zip(getattr(args, "params", None) or (), sources, strict=True):
        for ref in refs:
            try:
                load_scenario(ref, overlay)
            except InputError as exc:
                raise InputError(f"--params {path}: {exc}") from None
    return merge(*sources, set_overrides(getattr(args, "set", None)))
