"""Scenario families: a base scenario and distributions over its keys, drawn by index.

A family file (``families/NAME.toml``, bundled like the scenarios, or any path)::

    name = "wet_circles"
    description = "..."
    base = "wet_patch"                  # a bundled scenario's name or a path
    seed = 0
    members = 32                        # draws a comparison judges by default
    shifted = "wet_circles_shifted"     # optional: the sibling whose ranges lie outside these
    [vary]                              # any dotted key a scenario takes, list items included
    "reference.v" = { uniform = [1.2, 2.2] }
    [patches]                           # optional: circles placed along the reference path
    count = { int = [1, 2] }
    mu = { log_uniform = [0.08, 0.3] }
    radius = { uniform = [0.4, 1.0] }   # m
    at = { uniform = [0.0, 1.0] }       # where: share of the evaluation window's time
    offset = { uniform = [-0.3, 0.3] }  # m, left of the path positive
    label = "wet"

Draw ``K`` takes its values from ``numpy.random.SeedSequence(seed, spawn_key=(K, a))``
(``a`` the attempt, 0 first): the ``[vary]`` keys in file order, then the patches' count,
then each patch's ``at``, ``offset``, ``radius`` and ``mu``. Its scenario is the base loaded
with those values (and the patches, which replace the base's) and checked like any scenario,
named after the family; then it is ensemble member ``K`` of itself (:func:`member`), so it
carries the base's perturbations too. A draw the checks refuse is drawn again with the next
attempt, at most :data:`ATTEMPTS` times; a family whose draw keeps failing is bad input.
Judging draws are ``0..N-1``; tuning draws are ``TUNING_OFFSET + j`` (never judged).
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from ..config.tomlfile import read_toml
from ..errors import InputError
from ..reference import make_reference
from ..scenario import Scenario, load_scenario, resolve_file
from .distributions import Distribution, parse
from .ensemble import member
from .family_files import bundled_dir

ATTEMPTS = 16
"""Attempts a draw gets before its family is refused."""
FAMILY_KEYS = ("name", "description", "base", "seed", "members", "shifted", "vary", "patches")
"""The keys a family file may have."""
PATCH_KEYS = ("count", "at", "offset", "radius", "mu", "label")
"""The keys of a family's ``[patches]`` table."""
PATCH_DEFAULTS: dict[str, Any] = {
    "count": 1,
    "at": {"uniform": [0.0, 1.0]},
    "offset": 0.0,
    "radius": 0.5,
    "mu": 0.15,
    "label": "wet",
}
"""What a ``[patches]`` table leaves out: one wet circle of 0.5 m anywhere along the path."""
PATCH_VALUES = ("patches.count", "patches.mu_min", "patches.radius_max")
"""What a draw records of its generated patches (the slipperiest one's mu, the largest radius)."""


@dataclass(frozen=True)
class Patches:
    """The patch generator: circles placed along the reference path.

    Attributes:
        count: how many patches (an integer distribution or constant).
        at: where along the path: share of the evaluation window's time, 0..1.
        offset: across the path, m (left of the direction of travel positive).
        radius: each circle's radius, m.
        mu: each circle's friction coefficient.
        label: the patches' label in recordings.
    """

    count: Distribution
    at: Distribution
    offset: Distribution
    radius: Distribution
    mu: Distribution
    label: str

    def generate(self, scenario: Scenario, rng: np.random.Generator) -> list[dict[str, Any]]:
        """The patches of one draw, as ``terrain.patches`` tables, on ``scenario``'s path."""
        n = self.count.draw(rng)
        ref = make_reference(scenario.reference)
        t0 = scenario.eval_window[0]
        t1 = min(scenario.eval_window[1], scenario.duration)
        out = []
        for _ in range(n):
            at, offset = self.at.draw(rng), self.offset.draw(rng)
            radius, mu = self.radius.draw(rng), self.mu.draw(rng)
            r = ref.at(t0 + at * (t1 - t0))
            cx = r.x_r - offset * math.sin(r.theta_r)
            cy = r.y_r + offset * math.cos(r.theta_r)
            out.append(
                {
                    "shape": "circle",
                    "label": self.label,
                    "mu": mu,
                    "center": [cx, cy],
                    "radius": radius,
                }
            )
        return out


@dataclass(frozen=True)
class Draw:
    """One draw of a family.

    Attributes:
        index: the draw's index ``K``.
        scenario: its scenario (ensemble member ``K`` of the base with the drawn values).
        values: the drawn values by key (``[vary]`` keys; ``patches.count``,
            ``patches.mu_min`` and ``patches.radius_max`` when the family places patches).
        attempt: which attempt the checks accepted (0: the first).
    """

    index: int
    scenario: Scenario
    values: dict[str, Any]
    attempt: int


@dataclass(frozen=True)
class Family:
    """A loaded family file (see the module's docstring).

    Attributes:
        name, description, base, seed, members, shifted: the file's keys.
        vary: ``(dotted key, distribution)`` in file order.
        patches: the patch generator, or None.
        source: where the family came from (a path or ``"bundled:NAME"``).
        overrides: fixed overrides of the base (``--set``, ``--params``), applied to every draw.
    """

    name: str
    description: str
    base: str
    seed: int
    members: int
    shifted: str | None
    vary: tuple[tuple[str, Distribution], ...]
    patches: Patches | None
    source: str
    overrides: Mapping[str, Any] = field(default_factory=dict)

    def drawn_keys(self) -> list[str]:
        """The keys of every draw's :attr:`Draw.values`, in order."""
        return [k for k, _ in self.vary] + (list(PATCH_VALUES) if self.patches else [])

    def ranges(self) -> dict[str, str]:
        """Every varied dimension -> its distribution's text, for reports."""
        out = {k: d.describe() for k, d in self.vary}
        if self.patches is not None:
            p = self.patches
            out["patches"] = (
                f"count {p.count.describe()}, mu {p.mu.describe()}, radius {p.radius.describe()}"
                f" m, at {p.at.describe()} of the window, offset {p.offset.describe()} m"
            )
        return out

    def draw(self, k: int) -> Draw:
        """Draw ``k`` (an integer >= 0), checked; see the module's docstring.

        Raises:
            InputError: ``k`` is not an integer >= 0, or every attempt was refused (the last
                refusal's message, which names the key).
        """
        if isinstance(k, bool) or not isinstance(k, int) or k < 0:
            raise InputError(f"{self.source}: draw: expected an integer >= 0, got {k!r}")
        refusals: list[str] = []
        for attempt in range(ATTEMPTS):
            rng = np.random.default_rng(np.random.SeedSequence(self.seed, spawn_key=(k, attempt)))
            values = {key: d.draw(rng) for key, d in self.vary}
            try:
                fixed = {**self.overrides, **values, "name": self.name}
                if self.description:
                    fixed["description"] = self.description
                scenario = load_scenario(self.base, fixed)
                if self.patches is not None:
                    patches = self.patches.generate(scenario, rng)
                    scenario = scenario.with_overrides({"terrain.patches": patches})
                    values.update(_patch_summary(patches))
                return Draw(k, member(scenario, k), values, attempt)
            except InputError as exc:
                refusals.append(str(exc))
            if len(refusals) == 2 and refusals[0] == refusals[1]:
                # The same words whatever was drawn: a bad key or base, not an unlucky draw.
                raise InputError(f"{self.source}: draw {k}: {refusals[0]}")
        raise InputError(
            f"{self.source}: draw {k}: all {ATTEMPTS} attempts were refused; the last: "
            f"{refusals[-1]}"
        )

    def draws(self, n: int | None = None, start: int = 0) -> list[Draw]:
        """Draws ``start .. start + n - 1`` (``n`` default: the family's ``members``)."""
        count = self.members if n is None else n
        return [self.draw(start + j) for j in range(count)]


def _patch_summary(patches: list[dict[str, Any]]) -> dict[str, Any]:
    mus = [p["mu"] for p in patches]
    radii = [p["radius"] for p in patches]
    summary = (len(patches), min(mus) if mus else math.nan, max(radii) if radii else math.nan)
    return dict(zip(PATCH_VALUES, summary, strict=True))


# --------------------------------------------------------------------------- files


def resolve(path_or_name: str | Path) -> tuple[Path, str]:
    """Map a path or a bundled family's name to ``(file, source label)``."""
    return resolve_file(path_or_name, bundled_dir(), "family")


def base_of(path_or_name: str | Path) -> str:
    """The base scenario a family file names, resolved as :class:`Family` has it.

    Read without drawing: the scenario ``--params`` and ``--set`` are checked on before the
    family is loaded.

    Raises:
        InputError: the file is missing, not TOML, or its ``base`` is not a name or path.
    """
    path, label = resolve(path_or_name)
    raw = read_toml(path, label)
    if "base" not in raw:
        raise InputError(f"{label}: base: missing; expected the scenario the family varies")
    return _base_ref(raw["base"], path, label)


def _base_ref(base: Any, file: Path, label: str) -> str:
    if not isinstance(base, str) or not base:
        raise InputError(f"{label}: base: expected a scenario's name or path, got {base!r}")
    # A relative path is relative to the family file, as a user writes it beside the file.
    if (base.endswith(".toml") or "/" in base) and not Path(base).is_absolute():
        return str(file.parent / base)
    return base


def _patches(raw: Any, label: str) -> Patches:
    if not isinstance(raw, dict):
        raise InputError(f"{label}: patches: expected a table, got {raw!r}")
    unknown = sorted(set(raw) - set(PATCH_KEYS))
    if unknown:
        raise InputError(
            f"{label}: patches: unknown key {unknown[0]!r}; expected one of {', '.join(PATCH_KEYS)}"
        )
    spec = {**PATCH_DEFAULTS, **raw}
    dists = {k: parse(spec[k], f"{label}: patches.{k}") for k in PATCH_KEYS if k != "label"}
    count = dists["count"]
    ok = (count.kind == "int" and count.args[0] >= 0) or (
        count.kind == "constant" and isinstance(count.args[0], int) and count.args[0] >= 0
    )
    if not ok or isinstance(count.args[0], bool):
        raise InputError(
            f"{label}: patches.count: expected an integer >= 0 or {{ int = [LO, HI] }}"
        )
    if not isinstance(spec["label"], str):
        raise InputError(f"{label}: patches.label: expected a string, got {spec['label']!r}")
    return Patches(
        dists["count"], dists["at"], dists["offset"], dists["radius"], dists["mu"], spec["label"]
    )


def from_dict(
    raw: Mapping[str, Any], file: Path, label: str, overrides: Mapping[str, Any] | None = None
) -> Family:
    """A family from its parsed TOML, checked (draw 0 included).

    Raises:
        InputError: an unknown or ill-typed key, a bad distribution, a ``--set`` of a varied
            key, or a draw 0 that every attempt fails (naming the file and the key).
    """
    unknown = sorted(set(raw) - set(FAMILY_KEYS))
    if unknown:
        raise InputError(
            f"{label}: unknown key {unknown[0]!r}; expected one of {', '.join(FAMILY_KEYS)}"
        )
    name = raw.get("name", file.stem)
    if not isinstance(name, str) or not name:
        raise InputError(f"{label}: name: expected a non-empty string, got {name!r}")
    description = raw.get("description", "")
    if not isinstance(description, str):
        raise InputError(f"{label}: description: expected a string, got {description!r}")
    if "base" not in raw:
        raise InputError(f"{label}: base: missing; expected the scenario the family varies")
    base = _base_ref(raw["base"], file, label)
    seed = raw.get("seed", 0)
    if isinstance(seed, bool) or not isinstance(seed, int) or seed < 0:
        raise InputError(f"{label}: seed: expected an integer >= 0, got {seed!r}")
    members = raw.get("members", 32)
    if isinstance(members, bool) or not isinstance(members, int) or members < 1:
        raise InputError(f"{label}: members: expected an integer >= 1, got {members!r}")
    shifted = raw.get("shifted")
    if shifted is not None and (not isinstance(shifted, str) or not shifted):
        raise InputError(f"{label}: shifted: expected a family's name or path, got {shifted!r}")
    vary_raw = raw.get("vary", {})
    if not isinstance(vary_raw, dict):
        raise InputError(f"{label}: vary: expected a table of KEY = distribution")
    vary = tuple((k, parse(v, f"{label}: vary.{k}")) for k, v in vary_raw.items())
    patches = _patches(raw["patches"], label) if "patches" in raw else None
    fixed = dict(overrides or {})
    for key, _ in vary:
        if key in fixed:
            raise InputError(f"{label}: {key}: the family varies it; a fixed value cannot be set")
    if patches is not None and "terrain.patches" in fixed:
        raise InputError(f"{label}: terrain.patches: the family places the patches")
    family = Family(name, description, base, seed, members, shifted, vary, patches, label, fixed)
    family.draw(0)  # every key checked: a bad one is refused here, before anything runs
    return family


def load_family(path_or_name: str | Path, overrides: Mapping[str, Any] | None = None) -> Family:
    """Load a family file or a bundled family by name, checked.

    Args:
        path_or_name: a ``.toml`` path, or the name of a bundled family (``wmr-mj list``).
        overrides: dotted keys of the base scenario to fix in every draw (as ``--set``).

    Raises:
        InputError: the file is missing, not TOML, or fails a check (naming the key).
    """
    path, label = resolve(path_or_name)
    raw = read_toml(path, label)
    return from_dict(raw, path, label, overrides)
