"""``wmr-mj list``: bundled scenarios, families and controllers, one line each."""

from __future__ import annotations

import argparse
from typing import Any

from .guard import EXIT_OK


def cmd_list(args: argparse.Namespace) -> int:
    """``wmr-mj list``: bundled scenarios, families and controllers, one line each."""
    from ..control import registry
    from ..experiments.family_files import describe_all as describe_families
    from ..scenario import describe_all

    scenarios = describe_all()
    families = describe_families()
    specs = registry.controllers()
    width = max([len(n) for n, _ in scenarios + families] + [len(n) for n in specs])
    print("scenarios:")
    for name, desc in scenarios:
        print(f"  {name:<{width}}  {desc}")
    print("families:")
    for name, desc in families:
        print(f"  {name:<{width}}  {desc}")
    print("controllers:")
    for name, spec in specs.items():
        print(f"  {name:<{width}}  {spec.description}")
    return EXIT_OK


def add_list_parser(sub: Any) -> None:
    """Add the ``list`` subcommand to the CLI's subparsers."""
    lst = sub.add_parser("list", help="bundled scenarios, families and controllers")
    lst.set_defaults(func=cmd_list)
