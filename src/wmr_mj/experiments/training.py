"""What tuning trains and judges on: a scenario's ensemble members or a family's draws.

A training target is a scenario (its tuning members are ensemble members ``TUNING_OFFSET + j``,
its judging members ``0 .. n-1``) or a family (its tuning draws ``TUNING_OFFSET + j``, its
judging draws ``0 .. n-1``). Both stream offsets are the same, so in either case no judged
member is ever trained on.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

from ..scenario import Scenario, load_scenario
from .ensemble import ensemble, member
from .family import Family, base_of, load_family

TUNING_OFFSET = 1_000_000
"""Index of a target's first tuning member or draw (above any judging ensemble's members)."""


@dataclass(frozen=True)
class Target:
    """A training scenario or family, by reference.

    Attributes:
        ref: a path or bundled name.
        family: whether ``ref`` names a family.
    """

    ref: str
    family: bool = False

    def load(self, overrides: Mapping[str, Any]) -> Scenario | Family:
        """The scenario or family with ``overrides`` (checked)."""
        if self.family:
            return load_family(self.ref, overrides)
        return load_scenario(self.ref, overrides)

    def base_ref(self) -> str:
        """The scenario whose keys ``overrides`` and a search space's values set."""
        return base_of(self.ref) if self.family else self.ref


def nominal(loaded: Scenario | Family) -> Scenario:
    """The scenario that stands for a target: itself, or a family's draw 0."""
    return loaded.draw(0).scenario if isinstance(loaded, Family) else loaded


def tuning_set(loaded: Scenario | Family, n: int) -> list[Scenario]:
    """The ``n`` tuning members (``TUNING_OFFSET + j``) of a scenario or family."""
    if isinstance(loaded, Family):
        return [d.scenario for d in loaded.draws(n, TUNING_OFFSET)]
    return [member(loaded, TUNING_OFFSET + j) for j in range(n)]


def judging_set(loaded: Scenario | Family, n: int) -> list[Scenario]:
    """The ``n`` judging members (``0 .. n-1``) of a scenario or family."""
    if isinstance(loaded, Family):
        return [d.scenario for d in loaded.draws(n)]
    return ensemble(loaded, n)
