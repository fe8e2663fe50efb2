"""The JSON every command writes: strict (non-finite floats as ``null``), indented."""

from __future__ import annotations

import json
import math
from collections.abc import Mapping
from typing import Any


def _json_value(value: Any) -> Any:
    if isinstance(value, float) and not math.isfinite(value):
        return None
    if isinstance(value, Mapping):
        return {k: _json_value(v) for k, v in value.items()}
    if isinstance(value, list | tuple):
        return [_json_value(v) for v in value]
    return value


def to_json(data: Any) -> str:
    """Strict JSON text (non-finite floats become ``null``), indented, with a final newline."""
    return json.dumps(_json_value(data), indent=2, allow_nan=False) + "\n"
