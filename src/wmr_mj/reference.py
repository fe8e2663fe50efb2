"""Reference trajectories of eq. (8): circle, line, figure-eight and piecewise profiles.

Every reference is a unicycle path: its pose obeys ``xdot_r = v_r cos(theta_r)``,
``ydot_r = v_r sin(theta_r)``, ``thetadot_r = omega_r`` exactly, and :meth:`Reference.at`
returns the analytic derivatives ``dv_r``, ``domega_r`` the torque law needs.

Smooth start. ``ramp_time = T > 0`` scales ``v`` and ``omega`` together by the C1
smoothstep ``sigma(t) = 3 tau^2 - 2 tau^3``, ``tau = t / T`` (0 before the start, 1 after
``T``). For circle, line and figure-eight this is a time warp of the un-ramped path: the
pose is the un-ramped pose at progress ``phi(t) = int_0^t sigma``, which has a closed form,
so the ramped reference stays exactly on the same geometric path and ``.at()`` is closed
form throughout. ``ramp_time = 0`` is the paper's velocity step at ``t = 0``.

Profiles (``kind = "profile"``) are piecewise-constant ``(v, omega)`` commands; each
segment's values are reached by a smoothstep blend of length ``ramp_time`` that starts at
the segment's ``t_start`` (a profile starts from rest). Constant parts are closed-form
arcs; the blends have no closed-form position, so their pose is integrated once at
construction (composite Simpson on a grid of at most 2 ms) and interpolated with cubic
Hermite polynomials whose end slopes are the exact ``(v cos, v sin)``, which is 4th-order
accurate and keeps ``.at()`` cheap (a bisection and a cubic).

``theta_r`` is continuous (not wrapped): it is the integral of ``omega_r``, like the
plants' heading; the tracking error (13) wraps the difference.

Every formula is evaluated over an array of times at once (:meth:`Reference.table`): the
loop computes a run's whole reference on its time grid before the first period.
"""

from __future__ import annotations

import itertools
import math
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from . import ops
from .errors import require
from .types import RefSample

KINDS = ("circle", "line", "figure_eight", "profile")

Segment = tuple[float, float, float]

_MAX_TABLE_STEP = 2e-3  # s, grid of the integrated pose table of profile blends


@dataclass(frozen=True)
class ReferenceParams:
    """A reference trajectory (the ``[reference]`` scenario table).

    Attributes:
        kind: ``"circle"`` (constant ``v``, ``omega``), ``"line"`` (constant ``v``; ``omega``
            is not used), ``"figure_eight"`` (a lemniscate of Gerono of half-width
            ``eight_size`` and lap time ``eight_period``; ``v``, ``omega`` are not used) or
            ``"profile"`` (``segments``; ``v``, ``omega`` are not used).
        x0, y0: start position, m.
        theta0: start heading, rad.
        v: forward velocity of circle and line, m/s.
        omega: yaw rate of the circle, rad/s (radius ``v / omega``).
        ramp_time: smooth-start (and profile blend) duration, s; 0 is a velocity step.
        eight_size: half the figure-eight's extent along its long axis, m (the short axis
            is half as long).
        eight_period: time of one figure-eight lap after the ramp, s.
        segments: profile commands ``(t_start, v, omega)`` in s, m/s, rad/s, with
            ``t_start`` increasing from >= 0 and at least ``ramp_time`` apart.

    """

    kind: str = "circle"
    x0: float = 0.0
    y0: float = 0.0
    theta0: float = 0.0
    v: float = 1.0
    omega: float = 0.5
    ramp_time: float = 0.0
    eight_size: float = 2.0
    eight_period: float = 20.0
    segments: tuple[Segment, ...] = ((0.0, 1.0, 0.0),)

    def __post_init__(self) -> None:
        require(self.kind in KINDS, "kind", f"one of {', '.join(KINDS)}", self.kind)
        for key in ("x0", "y0", "theta0", "v", "omega"):
            value = getattr(self, key)
            require(_finite(value), key, "a finite number", value)
        require(
            _finite(self.ramp_time) and self.ramp_time >= 0,
            "ramp_time",
            "a number >= 0 (s)",
            self.ramp_time,
        )
        for key in ("eight_size", "eight_period"):
            value = getattr(self, key)
            require(_finite(value) and value > 0, key, "a number > 0", value)
        segments = self._normalised_segments()
        object.__setattr__(self, "segments", segments)

    def ignored(self) -> dict[str, str]:
        """The keys this kind of reference does not use, each with the setting that says so."""
        used = {
            "circle": ("v", "omega"),
            "line": ("v",),
            "figure_eight": ("eight_size", "eight_period"),
            "profile": ("segments",),
        }[self.kind]
        own = ("v", "omega", "eight_size", "eight_period", "segments")
        return {k: f"reference.kind = {self.kind!r}" for k in own if k not in used}

    def _normalised_segments(self) -> tuple[Segment, ...]:
        expected = "a non-empty list of [t_start, v, omega] with finite numbers"
        raw = self.segments
        ok = isinstance(raw, (list, tuple)) and len(raw) > 0
        ok = ok and all(isinstance(seg, (list, tuple)) and len(seg) == 3 for seg in raw)
        ok = ok and all(_finite(value) for seg in raw for value in seg)
        require(ok, "segments", expected, raw)
        segments = tuple((float(s[0]), float(s[1]), float(s[2])) for s in raw)
        require(segments[0][0] >= 0, "segments", "a first t_start >= 0 (s)", list(raw))
        for prev, nxt in itertools.pairwise(segments):
            require(
                nxt[0] - prev[0] >= max(self.ramp_time, 1e-9),
                "segments",
                f"t_start increasing by at least ramp_time = {self.ramp_time} s",
                [list(s) for s in segments],
            )
        return segments


def _finite(value: object) -> bool:
    return isinstance(value, (int, float)) and not isinstance(value, bool) and math.isfinite(value)


# ---------------------------------------------------------------------------- helpers
#
# Every helper maps a float64 array of times (or progress) to arrays of the same shape.

Columns = tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray]
"""``(x_r, y_r, theta_r, v_r, omega_r, dv_r, domega_r)``, each shaped like the times."""

REF_FIELDS = ("x_r", "y_r", "theta_r", "v_r", "omega_r", "dv_r", "domega_r")


def _smoothstep(t: np.ndarray, T: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Smoothstep ramp over [0, T]: ``(sigma, dsigma/dt, int_0^t sigma)``."""
    tau = t / T
    tau2 = tau * tau
    before, after = t <= 0.0, t >= T
    sig = np.where(before, 0.0, np.where(after, 1.0, tau2 * (3.0 - 2.0 * tau)))
    dsig = np.where(before | after, 0.0, 6.0 * tau * (1.0 - tau) / T)
    integral = np.where(
        before, 0.0, np.where(after, t - 0.5 * T, T * tau2 * tau * (1.0 - 0.5 * tau))
    )
    return sig, dsig, integral


def _sinc(a: np.ndarray) -> np.ndarray:
    with np.errstate(invalid="ignore", divide="ignore"):
        return np.where(np.abs(a) < 1e-4, 1.0 - a * a / 6.0, np.sin(a) / a)


def _arc(
    x0: ops.Value, y0: ops.Value, th0: ops.Value, v: ops.Value, w: ops.Value, s: np.ndarray
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Closed-form unicycle pose after time ``s`` at constant ``(v, w)``, stable at ``w = 0``."""
    half = 0.5 * w * s
    dist = v * s * _sinc(half)
    mid = th0 + half
    return x0 + dist * np.cos(mid), y0 + dist * np.sin(mid), th0 + w * s


# (x, y, theta, V, W, dV/dphi, dW/dphi) of an un-ramped path at progress phi
PathFn = Callable[[np.ndarray], Columns]


def _circle_path(p: ReferenceParams) -> PathFn:
    v = p.v
    w = 0.0 if p.kind == "line" else p.omega
    x0, y0, th0 = p.x0, p.y0, p.theta0

    def path(phi: np.ndarray) -> Columns:
        x, y, th = _arc(x0, y0, th0, v, w, phi)
        const = np.full_like(phi, 1.0)
        return x, y, th, v * const, w * const, 0.0 * const, 0.0 * const

    return path


def _figure_eight_path(p: ReferenceParams) -> PathFn:
    # Local curve P(phi) = (a sin(W phi), a/2 sin(2 W phi)); its tangent starts at pi/4 and
    # its continuous tangent angle stays in [-5 pi/4, pi/4], so unwrapping about -pi/2 is exact.
    a = p.eight_size
    W = 2.0 * math.pi / p.eight_period
    alpha = p.theta0 - 0.25 * math.pi
    ca, sa = math.cos(alpha), math.sin(alpha)
    x0, y0 = p.x0, p.y0

    def path(phi: np.ndarray) -> Columns:
        s1, c1 = np.sin(W * phi), np.cos(W * phi)
        s2, c2 = np.sin(2.0 * W * phi), np.cos(2.0 * W * phi)
        px, py = a * s1, 0.5 * a * s2
        d1x, d1y = a * W * c1, a * W * c2
        d2x, d2y = -a * W * W * s1, -2.0 * a * W * W * s2
        d3x, d3y = -a * W**3 * c1, -4.0 * a * W**3 * c2
        V2 = d1x * d1x + d1y * d1y
        V = np.sqrt(V2)
        cross = d1x * d2y - d1y * d2x
        dot = d1x * d2x + d1y * d2y
        Wr = cross / V2
        dV = dot / V
        dcross = d1x * d3y - d1y * d3x  # d/dphi of cross (the d2 x d2 term vanishes)
        dW = (dcross * V2 - cross * 2.0 * dot) / (V2 * V2)
        # libm's atan2, element by element: numpy's differs from it in the last bit for ~8 %
        # of arguments, and the references must be the ones math.atan2 gives, bit for bit
        angle = np.fromiter(map(math.atan2, d1y.tolist(), d1x.tolist()), np.float64, d1y.size)
        heading = -0.5 * math.pi + ops.remainder_2pi(angle.reshape(d1y.shape) + 0.5 * math.pi)
        x = x0 + ca * px - sa * py
        y = y0 + sa * px + ca * py
        return x, y, alpha + heading, V, Wr, dV, dW

    return path


class Reference:
    """A reference trajectory; build it with :func:`make_reference`.

    Attributes:
        params: the parameters it was built from.

    """

    def __init__(self, params: ReferenceParams) -> None:
        self.params = params
        if params.kind == "profile":
            self._table: Callable[[np.ndarray], Columns] = _Profile(params).table
        else:
            if params.kind == "figure_eight":
                path = _figure_eight_path(params)
            else:
                path = _circle_path(params)
            self._table = _warped(path, params.ramp_time)

    def table(self, t: np.ndarray) -> Columns:
        """The reference at every time of ``t`` (s, a float64 array).

        Returns:
            ``(x_r, y_r, theta_r, v_r, omega_r, dv_r, domega_r)``, each shaped like ``t``:
            pose (m, rad), velocities (m/s, rad/s) and their derivatives (m/s^2, rad/s^2).
        """
        t = np.asarray(t, dtype=np.float64)
        return self._table(t)

    def at(self, t: float) -> RefSample:
        """Return the reference at time ``t`` (s): pose, velocities and their derivatives."""
        cols = self._table(np.array([float(t)]))
        return RefSample(float(t), *(float(c[0]) for c in cols))


def make_reference(params: ReferenceParams) -> Reference:
    """Build the reference trajectory described by ``params``."""
    return Reference(params)


def _warped(path: PathFn, T: float) -> Callable[[np.ndarray], Columns]:
    if T == 0.0:

        def table_step(t: np.ndarray) -> Columns:
            # at rest before the paper's step at t = 0
            x, y, th, V, W, dV, dW = path(np.where(t < 0.0, 0.0, t))
            moving = t >= 0.0
            zero = np.zeros_like(t)
            return (
                x,
                y,
                th,
                np.where(moving, V, zero),
                np.where(moving, W, zero),
                np.where(moving, dV, zero),
                np.where(moving, dW, zero),
            )

        return table_step

    def table_ramp(t: np.ndarray) -> Columns:
        sig, dsig, phi = _smoothstep(t, T)
        x, y, th, V, W, dV, dW = path(phi)
        sig2 = sig * sig
        return x, y, th, sig * V, sig * W, dsig * V + sig2 * dV, dsig * W + sig2 * dW

    return table_ramp


class _Profile:
    """Piecewise-constant ``(v, omega)`` with smoothstep blends, starting from rest."""

    def __init__(self, p: ReferenceParams) -> None:
        T = p.ramp_time
        self._T = T
        # Pieces: (kind, data); kind "hold" = constant (v, w) from pose, "blend" = table.
        self._starts: list[float] = []
        self._pieces: list[tuple[str, tuple]] = []
        x, y, th = p.x0, p.y0, p.theta0
        v_prev, w_prev = 0.0, 0.0
        t_prev = -math.inf
        for i, (t0, v_new, w_new) in enumerate(p.segments):
            if i == 0:
                self._starts.append(-math.inf)
                self._pieces.append(("hold", (-math.inf, x, y, th, 0.0, 0.0)))
            else:
                hold = self._pieces[-1][1]
                pose = _arc(hold[1], hold[2], hold[3], v_prev, w_prev, np.array([t0 - t_prev]))
                x, y, th = (float(c[0]) for c in pose)
            if T > 0.0:
                table = _blend_table(t0, T, x, y, th, v_prev, w_prev, v_new, w_new)
                self._starts.append(t0)
                self._pieces.append(("blend", table))
                rows = table[-1]
                x, y, th = float(rows[-1, 1]), float(rows[-1, 2]), float(rows[-1, 3])
                t_hold = t0 + T
            else:
                t_hold = t0
            self._starts.append(t_hold)
            self._pieces.append(("hold", (t_hold, x, y, th, v_new, w_new)))
            v_prev, w_prev, t_prev = v_new, w_new, t_hold

    def table(self, t: np.ndarray) -> Columns:
        piece = np.maximum(np.searchsorted(self._starts, t, side="right") - 1, 0)
        out = [np.zeros_like(t) for _ in REF_FIELDS]
        for i, (kind, data) in enumerate(self._pieces):
            mask = piece == i
            if not mask.any():
                continue
            ti = t[mask]
            if kind == "blend":
                cols: tuple[np.ndarray, ...] = _blend_at(data, ti)
            else:
                t0, x0, y0, th0, v, w = data
                if t0 == -math.inf:
                    one = np.ones_like(ti)
                    cols = (x0 * one, y0 * one, th0 * one, 0 * one, 0 * one, 0 * one, 0 * one)
                else:
                    x, y, th = _arc(x0, y0, th0, v, w, ti - t0)
                    one = np.ones_like(ti)
                    cols = (x, y, th, v * one, w * one, 0.0 * one, 0.0 * one)
            for o, c in zip(out, cols, strict=True):
                o[mask] = c
        return tuple(out)  # type: ignore[return-value]


# A blend table: (t0, T, v_a, w_a, dv, dw, th0, h, rows) with rows[k] = (t, x, y, th, v).
def _blend_cmd(
    t: np.ndarray, t0: float, T: float, va: float, wa: float, dv: float, dw: float, th0: float
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Blend commands at ``t``: ``(v, w, theta, dv/dt, dw/dt)``."""
    tau = ops.clip((t - t0) / T, 0.0, 1.0)
    tau2 = tau * tau
    sig = tau2 * (3.0 - 2.0 * tau)
    dsig = 6.0 * tau * (1.0 - tau) / T
    integral = T * tau2 * tau * (1.0 - 0.5 * tau)
    th = th0 + wa * tau * T + dw * integral
    return va + dv * sig, wa + dw * sig, th, dv * dsig, dw * dsig


def _blend_table(
    t0: float, T: float, x: float, y: float, th: float, va: float, wa: float, vb: float, wb: float
) -> tuple:
    n = max(1, math.ceil(T / _MAX_TABLE_STEP))
    h = T / n
    dv, dw = vb - va, wb - wa
    ta = t0 + np.arange(n) * h
    fa = _blend_cmd(ta, t0, T, va, wa, dv, dw, th)
    fm = _blend_cmd(ta + 0.5 * h, t0, T, va, wa, dv, dw, th)
    fb = _blend_cmd(ta + h, t0, T, va, wa, dv, dw, th)
    # composite Simpson, accumulated in order (a running sum, as the pose integrates)
    dx = h / 6.0 * (fa[0] * np.cos(fa[2]) + 4.0 * fm[0] * np.cos(fm[2]) + fb[0] * np.cos(fb[2]))
    dy = h / 6.0 * (fa[0] * np.sin(fa[2]) + 4.0 * fm[0] * np.sin(fm[2]) + fb[0] * np.sin(fb[2]))
    xs = np.empty(n + 1)
    ys = np.empty(n + 1)
    xs[0], ys[0] = x, y
    xs[1:] = dx
    ys[1:] = dy
    xs = np.cumsum(xs)
    ys = np.cumsum(ys)
    rows = np.empty((n + 1, 5))
    rows[:, 0] = np.concatenate(([t0], ta + h))
    rows[:, 1], rows[:, 2] = xs, ys
    rows[:, 3] = np.concatenate(([th], fb[2]))
    rows[:, 4] = np.concatenate(([va], fb[0]))
    return (t0, T, va, wa, dv, dw, th, h, rows)


def _blend_at(table: tuple, t: np.ndarray) -> Columns:
    t0, T, va, wa, dv, dw, th0, h, rows = table
    v, w, th, dvdt, dwdt = _blend_cmd(t, t0, T, va, wa, dv, dw, th0)
    k = np.minimum(((t - t0) / h).astype(np.int64), len(rows) - 2)
    ta, xa, ya, tha, vaa = rows[k].T
    _, xb, yb, thb, vbb = rows[k + 1].T
    s = (t - ta) / h
    # cubic Hermite basis on [0, 1]
    s2 = s * s
    s3 = s2 * s
    h00 = 2 * s3 - 3 * s2 + 1
    h10 = s3 - 2 * s2 + s
    h01 = -2 * s3 + 3 * s2
    h11 = s3 - s2
    x = h00 * xa + h10 * h * vaa * np.cos(tha) + h01 * xb + h11 * h * vbb * np.cos(thb)
    y = h00 * ya + h10 * h * vaa * np.sin(tha) + h01 * yb + h11 * h * vbb * np.sin(thb)
    return x, y, th, v, w, dvdt, dwdt
