"""The chassis state laws (plants/mujoco/state.py) as mathematics, on floats and on arrays.

A lone member evaluates them on Python floats, a batch on (B,) arrays: both forms must give
the same bits, and each must be the rotation and the rigid-body velocities they claim.
"""

from __future__ import annotations

import math

import mujoco
import numpy as np

from wmr_mj.plants.mujoco.state import SIDES, body_state, rotation, wheel_slip, world_rate

RNG = np.random.default_rng(5)
Q = RNG.normal(size=(200, 4))
Q /= np.linalg.norm(Q, axis=1, keepdims=True)
Q[:4] = [[1, 0, 0, 0], [0, 1, 0, 0], [0, 0, 0, 1], [math.cos(1.5), 0, 0, math.sin(1.5)]]
W = RNG.normal(size=(200, 3))


def _bits(a: object, b: object) -> bool:
    a, b = np.asarray(a, dtype=float), np.asarray(b, dtype=float)
    return bool(np.array_equal(a, b) and np.array_equal(np.signbit(a), np.signbit(b)))


def test_rotation_on_floats_has_the_bits_of_the_table_on_arrays() -> None:
    batch = rotation(Q.T.copy())  # (9, B)
    for i, q in enumerate(Q.tolist()):
        assert _bits(rotation(tuple(q)), batch[:, i]), i
    rates = world_rate(batch, W.T.copy())
    for i, (q, w) in enumerate(zip(Q.tolist(), W.tolist(), strict=True)):
        assert _bits(world_rate(rotation(tuple(q)), tuple(w)), rates[:, i]), i


def test_rotation_is_mujocos_and_orthonormal() -> None:
    for q in Q:
        R = np.array(rotation(tuple(q.tolist()))).reshape(3, 3)
        ref = np.empty(9)
        mujoco.mju_quat2Mat(ref, q)
        assert np.allclose(R, ref.reshape(3, 3), atol=1e-15)
        assert np.allclose(R @ R.T, np.eye(3), atol=1e-14)
        assert math.isclose(np.linalg.det(R), 1.0, abs_tol=1e-14)


def test_hub_velocity_is_the_rigid_body_velocity_and_hubs_move_with_it() -> None:
    # Hubs of a body turning at omega (world) about its axle centre, by finite difference.
    b, dt = 0.2, 1e-7
    for q, w in zip(Q[:20], W[:20], strict=True):
        R = np.array(rotation(tuple(q.tolist()))).reshape(3, 3)
        vel = RNG.normal(size=3)
        state = body_state((0.3, -0.2, 0.1), tuple(q.tolist()), (vel[0], vel[1]), tuple(w), b)
        omega = np.array([state.ox, state.oy, state.oz])
        assert np.allclose(omega, R @ w)
        # advance the pose by dt: position + v dt, rotation exp([omega] dt) R
        quat = np.empty(4)
        mujoco.mju_copy(quat, q)
        mujoco.mju_quatIntegrate(quat, w, dt)  # body-frame rate, as MuJoCo's free joint
        later = body_state(
            (0.3 + vel[0] * dt, -0.2 + vel[1] * dt, 0.1), tuple(quat.tolist()), (0, 0), (0, 0, 0), b
        )
        c, s = 0.6, 0.8
        for side in (1.0, -1.0):
            hx0, hy0 = state.hubs(side)
            hx1, hy1 = later.hubs(side)
            ((v_along, v_across),) = state.hub_velocities(c, s, (side,))
            fd_x, fd_y = (hx1 - hx0) / dt, (hy1 - hy0) / dt
            assert math.isclose(v_along, fd_x * c + fd_y * s, abs_tol=1e-6)
            assert math.isclose(v_across, -fd_x * s + fd_y * c, abs_tol=1e-6)


def test_per_wheel_laws_on_floats_match_the_batch_columns() -> None:
    n = 50
    q, w = Q[:n].T.copy(), W[:n].T.copy()
    vel = RNG.normal(size=(2, n))
    batch = body_state(RNG.normal(size=(3, n)), q, vel, w, 0.2)
    c, s = np.cos(np.arange(n)), np.sin(np.arange(n))
    ((along, across),) = batch.hub_velocities(c, s, (SIDES,))
    hx, hy = batch.hubs(SIDES)
    for i in range(n):
        one = body_state(
            (float(batch.x[i]), float(batch.y[i]), float(batch.z[i])),
            tuple(q[:, i].tolist()),
            tuple(vel[:, i].tolist()),
            tuple(w[:, i].tolist()),
            0.2,
        )
        for col, side in enumerate((1.0, -1.0)):
            (v,) = one.hub_velocities(float(c[i]), float(s[i]), (side,))
            assert _bits(v, (along[i, col], across[i, col]))
            assert _bits(one.hubs(side), (hx[i, col], hy[i, col]))
        assert _bits(one.yaw, batch.yaw[i]) and _bits(one.spin, batch.spin[i])


def test_wheel_slip_is_the_slip_degree_with_its_guard() -> None:
    assert wheel_slip(1.0, 0.8, 0.01) == (1.0 - 0.8) / 1.0
    assert wheel_slip(0.001, 0.0, 0.01) == 0.001 / 0.01  # the guard holds the denominator
    assert wheel_slip(-0.001, 0.0, 0.01) == 0.001 / 0.01  # with the surface speed's sign
    assert wheel_slip(0.1, 5.0, 0.01) == -1.0  # clipped
    surface = np.array([1.0, 0.001, -0.001, 0.1])
    ground = np.array([0.8, 0.0, 0.0, 5.0])
    floats = [
        wheel_slip(a, b, 0.01) for a, b in zip(surface.tolist(), ground.tolist(), strict=True)
    ]
    assert _bits(wheel_slip(surface, ground, 0.01), floats)
