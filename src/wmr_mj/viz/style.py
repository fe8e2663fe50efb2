"""Colours and heights of the recording: run palette, friction ramp, tints, map layers."""

from __future__ import annotations

import itertools

PALETTE: tuple[tuple[int, int, int], ...] = (
    (31, 119, 180),
    (255, 127, 14),
    (44, 160, 44),
    (214, 39, 40),
    (148, 103, 189),
    (140, 86, 75),
    (227, 119, 194),
    (188, 189, 34),
    (23, 190, 207),
    (127, 127, 127),
)
"""Run colours, in order of the runs of a scenario."""

GREY = (150, 150, 150)
"""Colour of constant reference lines (torque limits, plant mass and inertia)."""

# Friction colour ramp (mu, RGB): icy white-blue, wet blue, dry grey-brown.
MU_STOPS: tuple[tuple[float, tuple[int, int, int]], ...] = (
    (0.0, (225, 240, 255)),
    (0.2, (140, 195, 240)),
    (0.5, (60, 110, 190)),
    (0.8, (110, 100, 90)),
    (1.2, (70, 62, 55)),
)

# Heights (m) that keep the flat map layers apart when seen from above.
Z_GROUND = -0.004
Z_PATCH0 = -0.003
Z_PATCH_STEP = 0.0001
Z_LINES = 0.005
PATH_RADIUS = 0.015
MAX_LEGEND = 4
"""Series in a panel up to which it shows its legend."""


def mu_color(mu: float) -> tuple[int, int, int]:
    """RGB colour of a friction coefficient on the map (icy light blue to dry dark grey)."""
    stops = MU_STOPS
    if mu <= stops[0][0]:
        return stops[0][1]
    for (m0, c0), (m1, c1) in itertools.pairwise(stops):
        if mu <= m1:
            w = (mu - m0) / (m1 - m0)
            r, g, b = (round(a + w * (z - a)) for a, z in zip(c0, c1, strict=True))
            return r, g, b
    return stops[-1][1]


def tint(color: tuple[int, int, int], k: int) -> tuple[int, int, int]:
    """``color`` mixed with white, more for larger ``k`` (0 gives ``color``)."""
    w = 1.0 - 0.55**k if k else 0.0
    r, g, b = (round(c + w * (255 - c)) for c in color)
    return r, g, b
