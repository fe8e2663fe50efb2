"""The ground's geometry (plants/ground.py): the flat ground's queries and MJCF are the plane's."""

from __future__ import annotations

import math

import mujoco
import numpy as np
import pytest

from wmr_mj.plants.ground import FLAT, FlatGround, ground_of
from wmr_mj.plants.mujoco import asset_xml, build_model, build_spec
from wmr_mj.plants.mujoco.params import MujocoParams
from wmr_mj.plants.mujoco.state import EACH_SIDE, SIDES, body_state
from wmr_mj.plants.terrain import Patch, Terrain
from wmr_mj.types import RobotParams

RNG = np.random.default_rng(3)


def _bits(a: object, b: object) -> bool:
    a, b = np.asarray(a, dtype=float), np.asarray(b, dtype=float)
    return bool(np.array_equal(a, b) and np.array_equal(np.signbit(a), np.signbit(b)))


def test_every_terrain_lies_on_the_flat_ground() -> None:
    patchy = Terrain(0.4, (Patch("circle", 0.1, center=(1.0, 0.0), radius=0.5),))
    assert ground_of(Terrain()) is FLAT and ground_of(patchy) is FLAT
    assert FlatGround() == FLAT


def test_flat_height_and_normal_on_floats_and_arrays() -> None:
    xy = RNG.normal(scale=50.0, size=(2, 7, 2))
    assert FLAT.height(3.0, -2.0) == 0.0
    assert FLAT.normal(3.0, -2.0) == (0.0, 0.0, 1.0)
    h = FLAT.height(xy[0], xy[1])
    assert isinstance(h, np.ndarray) and h.shape == (7, 2) and not h.any()
    nx, ny, nz = FLAT.normal(xy[0], xy[1])
    assert [np.shape(n) for n in (nx, ny, nz)] == [(7, 2)] * 3
    assert not np.any(nx) and not np.any(ny) and np.all(nz == 1.0)


def test_flat_emit_is_the_xml_floor() -> None:
    # The flat ground's MJCF is the bundled model's: its emit changes nothing there.
    spec = mujoco.MjSpec.from_string(asset_xml())
    before = spec.to_xml()
    FLAT.emit(spec)
    assert spec.to_xml() == before
    floor = build_model().geom("floor")
    assert floor.type == mujoco.mjtGeom.mjGEOM_PLANE
    assert floor.pos.tolist() == [0.0, 0.0, 0.0] and floor.quat.tolist() == [1.0, 0.0, 0.0, 0.0]


def test_build_spec_keeps_the_chassis_at_wheel_height() -> None:
    robot = RobotParams(r=0.13)
    spec = build_spec(robot, Terrain(), MujocoParams(), 1e-3)
    assert spec.body("chassis").pos.tolist() == [0.0, 0.0, 0.13]


@pytest.mark.parametrize("theta", [0.0, 1.3, -2.9, math.pi])
def test_flat_place_puts_the_axle_r_above_the_floor_level(theta: float) -> None:
    q = FLAT.place(1.5, -0.25, theta, 0.2)
    assert q == [1.5, -0.25, 0.2, math.cos(0.5 * theta), 0.0, 0.0, math.sin(0.5 * theta)]


def _bodies() -> tuple[object, list[object]]:
    """A (B,) chassis state and the same members one at a time on floats."""
    B = 5
    quat = RNG.normal(size=(4, B))
    quat /= np.linalg.norm(quat, axis=0)
    pos, vel, rate = RNG.normal(size=(3, B)), RNG.normal(size=(2, B)), RNG.normal(size=(3, B))
    b = np.full(B, 0.45)
    batch = body_state(pos, quat, vel, rate, b)
    ones = [
        body_state(
            pos[:, i].tolist(), quat[:, i].tolist(), vel[:, i].tolist(), rate[:, i].tolist(), 0.45
        )
        for i in range(B)
    ]
    return batch, ones


def test_flat_contact_frame_and_hub_velocities_are_the_bodys() -> None:
    batch, ones = _bodies()
    frame = FLAT.contact_frame(batch)
    assert _bits(frame, batch.floor_heading())  # type: ignore[attr-defined]
    ((vx, vy),) = FLAT.hub_velocities(batch, frame, (SIDES,))
    ((wx, wy),) = batch.hub_velocities(*frame, (SIDES,))  # type: ignore[attr-defined]
    assert _bits(vx, wx) and _bits(vy, wy)
    for i, one in enumerate(ones):
        f1 = FLAT.contact_frame(one)
        assert all(type(c) is float for c in f1)
        v1 = FLAT.hub_velocities(one, f1, EACH_SIDE)
        assert _bits([v1[0][0], v1[1][0]], vx[i]) and _bits([v1[0][1], v1[1][1]], vy[i])


def test_flat_wrench_is_a_horizontal_force_at_the_floor_below_the_hub() -> None:
    batch, _ = _bodies()
    fx, fy = FLAT.contact_frame(batch)
    lined = (fx[:, None], fy[:, None])
    F_x, F_y = RNG.normal(size=(2, 5, 2))
    row = np.full((6, 5, 2), 7.0)
    FLAT.wrench(row, lined, F_x, F_y, batch, SIDES)
    force = (
        F_x[..., None] * np.stack([fx, fy, 0 * fx], -1)[:, None]
        + F_y[..., None] * np.stack([-fy, fx, 0 * fx], -1)[:, None]
    )
    hub_z = batch.hub_height(SIDES)  # type: ignore[attr-defined]
    offset = np.zeros_like(force)
    offset[..., 2] = -hub_z  # the floor point below the hub, from the hub
    np.testing.assert_allclose(np.moveaxis(row[[0, 1]], 0, -1), force[..., :2], rtol=1e-14)
    np.testing.assert_allclose(
        np.moveaxis(row[[3, 4]], 0, -1), np.cross(offset, force)[..., :2], rtol=1e-14
    )
    assert np.all(row[[2, 5]] == 7.0)  # no vertical force, no moment about z: left alone
