"""The friction field: patch shapes, boundaries, and which patch wins where they overlap."""

from __future__ import annotations

import math

import numpy as np
import pytest

from wmr_mj.errors import ParamError
from wmr_mj.plants.shapes import SHAPES, Box, Circle, Disc, Rect, Strip
from wmr_mj.plants.terrain import Patch, Terrain, TerrainIndex, patch_clearance


def test_uniform_terrain_is_its_base_mu_everywhere() -> None:
    terrain = Terrain(mu=0.7)
    for point in [(0.0, 0.0), (-100.0, 3.0), (1e6, -1e6)]:
        assert terrain.mu_at(*point) == 0.7


@pytest.mark.parametrize(
    ("point", "inside"),
    [
        ((1.5, 0.5), True),
        ((1.0, -1.0), True),  # a corner: boundaries belong to the patch
        ((2.0, 1.0), True),
        ((0.999, 0.0), False),
        ((1.5, 1.001), False),
        ((2.5, 0.0), False),
    ],
)
def test_rect_covers_its_closed_box(point: tuple[float, float], inside: bool) -> None:
    terrain = Terrain(1.0, (Patch("rect", 0.2, x=(1.0, 2.0), y=(-1.0, 1.0)),))
    assert terrain.mu_at(*point) == (0.2 if inside else 1.0), point


@pytest.mark.parametrize(
    ("point", "inside"),
    [((3.0, 4.0), True), ((3.5, 4.0), True), ((3.0, 3.5), True), ((3.36, 4.36), False)],
)
def test_circle_covers_its_closed_disc(point: tuple[float, float], inside: bool) -> None:
    # (3.36, 4.36) is 0.509 m from the centre, just outside the 0.5 m radius.
    terrain = Terrain(1.0, (Patch("circle", 0.1, center=(3.0, 4.0), radius=0.5),))
    assert terrain.mu_at(*point) == (0.1 if inside else 1.0), point


def test_strip_in_x_covers_every_y() -> None:
    terrain = Terrain(1.0, (Patch("strip", 0.3, x=(2.0, 3.0)),))
    assert terrain.mu_at(2.5, 1e4) == 0.3
    assert terrain.mu_at(2.0, -1e4) == 0.3
    assert terrain.mu_at(3.01, 0.0) == 1.0


def test_strip_in_y_covers_every_x() -> None:
    terrain = Terrain(1.0, (Patch("strip", 0.1, y=(0.2, 10.0)),))
    assert terrain.mu_at(-1e4, 0.45) == 0.1
    assert terrain.mu_at(1e4, 10.0) == 0.1
    assert terrain.mu_at(0.0, -0.45) == 1.0


def test_later_patch_wins_where_patches_overlap() -> None:
    wet = Patch("rect", 0.4, label="wet", x=(0.0, 4.0), y=(-1.0, 1.0))
    ice = Patch("circle", 0.1, label="ice", center=(2.0, 0.0), radius=0.5)
    assert Terrain(1.0, (wet, ice)).mu_at(2.0, 0.0) == 0.1
    assert Terrain(1.0, (ice, wet)).mu_at(2.0, 0.0) == 0.4
    # Outside the later patch, the earlier one still applies.
    assert Terrain(1.0, (wet, ice)).mu_at(3.5, 0.0) == 0.4


@pytest.mark.parametrize(
    ("kwargs", "key"),
    [
        ({"shape": "hexagon"}, "shape"),
        ({"shape": "rect", "x": (0.0, 1.0)}, "y"),
        ({"shape": "rect", "x": (1.0, 0.0), "y": (0.0, 1.0)}, "x"),
        ({"shape": "circle", "center": (0.0, 0.0)}, "radius"),
        ({"shape": "circle", "radius": 1.0}, "center"),
        ({"shape": "strip"}, "x"),
        ({"shape": "strip", "x": (0.0, 1.0), "y": (0.0, 1.0)}, "x"),
        ({"shape": "rect", "mu": -0.1, "x": (0.0, 1.0), "y": (0.0, 1.0)}, "mu"),
    ],
)
def test_bad_patches_name_the_key(kwargs: dict, key: str) -> None:
    with pytest.raises(ParamError) as info:
        Patch(**kwargs)
    assert info.value.key == key


def test_negative_base_mu_is_rejected() -> None:
    with pytest.raises(ParamError) as info:
        Terrain(mu=-1.0)
    assert info.value.key == "mu"


# --------------------------------------------------------------------------- shapes


FAR = (-9.0, 9.0, -8.0, 8.0)


def test_each_shape_name_is_its_class() -> None:
    assert {"rect": Rect, "circle": Circle, "strip": Strip} == SHAPES
    assert type(Patch("rect", x=(0.0, 1.0), y=(2.0, 3.0)).form) is Rect
    assert type(Patch("circle", center=(1.0, 2.0), radius=0.5).form) is Circle
    assert type(Patch("strip", y=(0.0, 1.0)).form) is Strip


@pytest.mark.parametrize(
    ("patch", "bounds", "drawn"),
    [
        (Patch("rect", x=(0.0, 1.0), y=(2.0, 3.0)), (0.0, 1.0, 2.0, 3.0), Box(0.0, 1.0, 2.0, 3.0)),
        (Patch("circle", center=(1.0, 2.0), radius=0.5), (0.5, 1.5, 1.5, 2.5), Disc(1.0, 2.0, 0.5)),
        (Patch("strip", x=(1.0, 2.0)), None, Box(1.0, 2.0, -8.0, 8.0)),
        (Patch("strip", y=(1.0, 2.0)), None, Box(-9.0, 9.0, 1.0, 2.0)),
    ],
)
def test_shapes_bounds_and_drawing(patch: Patch, bounds: object, drawn: object) -> None:
    assert patch.form.bounds == bounds
    assert patch.form.footprint(FAR) == drawn


@pytest.mark.parametrize(
    ("patch", "fields"),
    [
        (Patch("rect", x=(0.0, 1.0), y=(2.0, 3.0)), {"x": (0.5, 1.5), "y": (1.75, 2.75)}),
        (Patch("circle", center=(1.0, 2.0), radius=0.5), {"center": (1.5, 1.75)}),
        (Patch("strip", x=(1.0, 2.0)), {"x": (1.5, 2.5)}),  # a strip moves across only
        (Patch("strip", y=(1.0, 2.0)), {"y": (0.75, 1.75)}),
    ],
)
def test_shapes_move_their_own_fields(patch: Patch, fields: dict) -> None:
    assert patch.form.moved(0.5, -0.25) == fields


# --------------------------------------------------------------------------- spatial index


def _random_terrain(rng: np.random.Generator, n: int, span: float) -> Terrain:
    patches = []
    for i in range(n):
        kind = ("rect", "circle", "strip")[i % 3] if i % 7 else "strip"
        cx, cy = (float(v) for v in rng.uniform(-span, span, 2))
        size = float(rng.uniform(0.05, span / 3))
        mu = float(rng.uniform(0.0, 1.0))
        if kind == "rect":
            patches.append(Patch("rect", mu, x=(cx, cx + size), y=(cy, cy + size * 0.7)))
        elif kind == "circle":
            patches.append(Patch("circle", mu, center=(cx, cy), radius=size / 2))
        elif rng.uniform() < 0.5:
            patches.append(Patch("strip", mu, x=(cx, cx + size / 4)))
        else:
            patches.append(Patch("strip", mu, y=(cy, cy + size / 4)))
    return Terrain(0.9, tuple(patches))


@pytest.mark.parametrize(
    ("n", "seed"), [(1, 0), (12, 1), (60, 2), pytest.param(400, 3, marks=pytest.mark.slow)]
)
def test_index_gives_mu_at_exactly_and_a_conservative_clearance(n: int, seed: int) -> None:
    rng = np.random.default_rng(seed)
    terrain = _random_terrain(rng, n, 5.0)
    index = TerrainIndex(terrain)
    # Random points, points on patch edges and corners (the closed boundary), and far away.
    points = list(rng.uniform(-7.0, 7.0, (1000, 2)))
    for p in terrain.patches[:50]:
        if p.x is not None:
            points += [(p.x[0], float(rng.uniform(-5, 5))), (p.x[1], float(rng.uniform(-5, 5)))]
        if p.x is not None and p.y is not None:
            points += [(p.x[0], p.y[0]), (p.x[1], p.y[1])]
    points += [(50.0, -80.0), (-1e3, 0.0)]
    for px, py in points:
        px, py = float(px), float(py)
        mu, clear = index.mu_and_clearance(px, py)
        assert mu == terrain.mu_at(px, py) == index.mu_at(px, py), (px, py)
        assert 0.0 <= clear <= patch_clearance(terrain, px, py) + 1e-12, (px, py)
        # Within the clearance mu cannot change.
        angle, frac = rng.uniform(0, 2 * math.pi), rng.uniform(0, 0.999)
        qx, qy = px + frac * clear * math.cos(angle), py + frac * clear * math.sin(angle)
        if math.isfinite(clear):
            assert terrain.mu_at(qx, qy) == mu, (px, py, qx, qy)


def test_index_of_many_small_patches_keeps_the_clearance_useful() -> None:
    # 10,000 patches: the clearance is limited by the point's cell, not by the nearest of all.
    rng = np.random.default_rng(4)
    patches = tuple(
        Patch("circle", 0.3, center=(float(x), float(y)), radius=0.2)
        for x, y in rng.uniform(-50, 50, (10_000, 2))
    )
    index = TerrainIndex(Terrain(0.9, patches))
    clears = [
        index.mu_and_clearance(float(x), float(y))[1] for x, y in rng.uniform(-50, 50, (200, 2))
    ]
    assert np.median(clears) > 0.05  # cells of about 1 m: a resample every few centimetres at most
