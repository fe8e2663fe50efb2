"""The bundled family files: where they are, their names and descriptions.

Apart from :mod:`.family` so that ``wmr-mj list`` reads them without importing the draws'
numerics.
"""

from __future__ import annotations

from importlib import resources
from pathlib import Path

from ..config.tomlfile import read_toml


def bundled_dir() -> Path:
    """Folder of the bundled families inside the installed package."""
    return Path(str(resources.files("wmr_mj") / "families"))


def bundled_names() -> list[str]:
    """Names of the bundled families, sorted."""
    return sorted(p.stem for p in bundled_dir().glob("*.toml"))


def describe_all() -> list[tuple[str, str]]:
    """``(name, description)`` of every bundled family."""
    out = []
    for name in bundled_names():
        raw = read_toml(bundled_dir() / f"{name}.toml", f"bundled:{name}")
        out.append((name, str(raw.get("description", ""))))
    return out
