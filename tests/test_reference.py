"""References obey eq. (8) exactly and carry their analytic derivatives."""

from __future__ import annotations

import itertools
import math

import numpy as np
import pytest

from wmr_mj.errors import ParamError
from wmr_mj.reference import ReferenceParams, make_reference

CASES = {
    "paper_circle": ReferenceParams(kind="circle", x0=2, y0=1, theta0=0.2 * math.pi, v=4, omega=3),
    "ramped_circle": ReferenceParams(kind="circle", v=1.0, omega=0.5, ramp_time=2.0, theta0=-1.0),
    "line": ReferenceParams(kind="line", v=1.5, theta0=0.7, ramp_time=1.0),
    "reverse_arc": ReferenceParams(kind="circle", v=-0.8, omega=0.3),
    "straight_circle_limit": ReferenceParams(kind="circle", v=1.0, omega=1e-9),
    "figure_eight": ReferenceParams(kind="figure_eight", eight_size=2.0, eight_period=12.0),
    "ramped_eight": ReferenceParams(
        kind="figure_eight", x0=1, y0=-2, theta0=2.5, eight_size=1.5, eight_period=8.0,
        ramp_time=1.5,
    ),
    "profile_steps": ReferenceParams(
        kind="profile", segments=((0.0, 1.0, 0.0), (2.0, 1.0, 0.5), (4.0, 0.5, -0.5))
    ),
    "profile_blends": ReferenceParams(
        kind="profile", ramp_time=0.7, theta0=0.4,
        segments=((0.5, 1.0, 0.0), (2.0, 1.2, 0.8), (3.0, 0.3, -0.6), (5.0, 0.0, 0.0)),
    ),
}  # fmt: skip

# Central differences with h = 1e-5 s: truncation ~ h^2 |x'''| / 6 < 1e-9 for these paths
# (|x'''| < 100), rounding ~ 1e-16 |x| / h < 1e-10. 1e-6 is loose against both and still
# a thousand times smaller than any wrong term (velocities and accelerations are O(1)).
FD_STEP = 1e-5
FD_TOL = 1e-6


def _knots(params: ReferenceParams) -> list[float]:
    """Where the reference is only C1 (the smoothstep's second derivative jumps) or steps."""
    T = params.ramp_time
    if params.kind == "profile":
        return [e for s in params.segments for e in (s[0], s[0] + T)]
    return [0.0, T]


def _times(params: ReferenceParams) -> np.ndarray:
    # Keep the difference stencil off the knots: there v (resp. v'') jumps by design, and a
    # stencil across a jump of v'' measures h |jump| / 4 ~ 1e-5, not a bug.
    ts = np.linspace(0.0, 8.0, 1601)[1:]
    knots = _knots(params)
    return np.array([t for t in ts if min(abs(t - k) for k in knots) > 10 * FD_STEP])


SLOW_CASES = (
    "line", "ramped_circle", "ramped_eight", "profile_steps", "profile_blends",
    "straight_circle_limit",
)  # fmt: skip
"""Cases whose derivative check takes over a second: the full run checks them."""


@pytest.mark.parametrize(
    "name", [pytest.param(n, marks=pytest.mark.slow) if n in SLOW_CASES else n for n in CASES]
)
def test_pose_obeys_eq_8_and_derivatives_are_analytic(name: str) -> None:
    params = CASES[name]
    ref = make_reference(params)
    h = FD_STEP
    worst = {}
    for t in _times(params):
        a, c, b = ref.at(t - h), ref.at(t), ref.at(t + h)
        checks = {
            "xdot": (b.x_r - a.x_r) / (2 * h) - c.v_r * math.cos(c.theta_r),
            "ydot": (b.y_r - a.y_r) / (2 * h) - c.v_r * math.sin(c.theta_r),
            "thetadot": (b.theta_r - a.theta_r) / (2 * h) - c.omega_r,
            "dv_r": (b.v_r - a.v_r) / (2 * h) - c.dv_r,
            "domega_r": (b.omega_r - a.omega_r) / (2 * h) - c.domega_r,
        }
        for key, value in checks.items():
            worst[key] = max(worst.get(key, 0.0), abs(value))
    bad = {k: v for k, v in worst.items() if v > FD_TOL}
    assert not bad, f"{name}: finite differences disagree: {bad}"


@pytest.mark.parametrize("name", list(CASES))
def test_starts_at_the_initial_pose(name: str) -> None:
    params = CASES[name]
    s = make_reference(params).at(0.0)
    assert (s.x_r, s.y_r, s.theta_r) == pytest.approx((params.x0, params.y0, params.theta0),
                                                      abs=1e-12)  # fmt: skip


def test_paper_step_has_full_speed_at_zero() -> None:
    s = make_reference(CASES["paper_circle"]).at(0.0)
    assert (s.v_r, s.omega_r, s.dv_r, s.domega_r) == (4.0, 3.0, 0.0, 0.0)


def test_smooth_start_is_c1_and_monotone() -> None:
    ref = make_reference(CASES["ramped_circle"])
    T = 2.0
    start, end = ref.at(0.0), ref.at(T)
    assert (start.v_r, start.omega_r, start.dv_r, start.domega_r) == (0.0, 0.0, 0.0, 0.0)
    assert (end.v_r, end.omega_r) == pytest.approx((1.0, 0.5), abs=1e-12)
    assert (end.dv_r, end.domega_r) == pytest.approx((0.0, 0.0), abs=1e-12)
    # the acceleration is continuous at both ends (C1) and the speed never decreases
    eps = 1e-6
    assert abs(ref.at(eps).dv_r) < 1e-5 and abs(ref.at(T - eps).dv_r) < 1e-5
    speeds = [ref.at(t).v_r for t in np.linspace(0, T, 201)]
    assert all(b >= a for a, b in itertools.pairwise(speeds))
    # ratio omega / v is the circle's curvature throughout: the ramp keeps the same path
    mid = ref.at(0.7 * T)
    assert mid.omega_r / mid.v_r == pytest.approx(0.5, rel=1e-12)


def test_ramped_circle_stays_on_its_circle() -> None:
    p = CASES["ramped_circle"]
    radius = p.v / p.omega
    cx = p.x0 - radius * math.sin(p.theta0)
    cy = p.y0 + radius * math.cos(p.theta0)
    ref = make_reference(p)
    for t in np.linspace(0.0, 15.0, 301):
        s = ref.at(t)
        assert math.hypot(s.x_r - cx, s.y_r - cy) == pytest.approx(radius, abs=1e-12)


@pytest.mark.slow
def test_figure_eight_closes_and_heading_is_continuous() -> None:
    p = CASES["figure_eight"]
    ref = make_reference(p)
    start, lap = ref.at(0.0), ref.at(p.eight_period)
    assert (lap.x_r, lap.y_r, lap.theta_r) == pytest.approx((start.x_r, start.y_r,
                                                             start.theta_r), abs=1e-9)  # fmt: skip
    ts = np.linspace(0.0, 2 * p.eight_period, 4001)
    th = np.array([ref.at(t).theta_r for t in ts])
    # at most |omega_r| dt per sample; a 2 pi branch jump would be far larger
    max_omega = max(abs(ref.at(t).omega_r) for t in ts)
    assert np.max(np.abs(np.diff(th))) <= max_omega * (ts[1] - ts[0]) * 1.01
    # the start is the crossing point; the lobes' tips are eight_size away from it
    far = max(math.hypot(ref.at(t).x_r - start.x_r, ref.at(t).y_r - start.y_r) for t in ts)
    assert far == pytest.approx(p.eight_size, rel=1e-5)


def test_profile_reaches_each_segment_and_pose_is_continuous() -> None:
    p = CASES["profile_blends"]
    ref = make_reference(p)
    for t_start, v, w in p.segments:
        s = ref.at(t_start + p.ramp_time + 1e-9)
        assert (s.v_r, s.omega_r) == pytest.approx((v, w), abs=1e-6)
    before = ref.at(p.segments[0][0] - 1e-3)
    assert (before.v_r, before.omega_r) == (0.0, 0.0)  # a profile starts from rest
    # across every piece boundary the pose moves by at most |v| dt
    for t_start, _, _ in p.segments:
        for edge in (t_start, t_start + p.ramp_time):
            a, b = ref.at(edge - 1e-9), ref.at(edge + 1e-9)
            assert math.hypot(b.x_r - a.x_r, b.y_r - a.y_r) < 1e-8
            assert abs(b.theta_r - a.theta_r) < 1e-8


@pytest.mark.parametrize(
    ("kwargs", "key"),
    [
        ({"kind": "spiral"}, "kind"),
        ({"ramp_time": -1.0}, "ramp_time"),
        ({"v": math.nan}, "v"),
        ({"eight_period": 0.0}, "eight_period"),
        ({"segments": ()}, "segments"),
        ({"segments": ((0.0, 1.0),)}, "segments"),
        ({"segments": ((1.0, 1.0, 0.0), (0.5, 1.0, 0.0))}, "segments"),
        ({"segments": ((0.0, 1.0, 0.0), (0.5, 1.0, 0.0)), "ramp_time": 1.0}, "segments"),
        ({"segments": ((-1.0, 1.0, 0.0),)}, "segments"),
    ],
)
def test_bad_parameters_name_the_key(kwargs: dict, key: str) -> None:
    with pytest.raises(ParamError) as info:
        ReferenceParams(**kwargs)
    assert info.value.key == key


def test_segments_from_toml_lists_become_tuples() -> None:
    p = ReferenceParams(kind="profile", segments=[[0, 1, 0], [2, 1, 0.5]])  # type: ignore[arg-type]
    assert p.segments == ((0.0, 1.0, 0.0), (2.0, 1.0, 0.5))
