"""Tire force laws: the Fiala brush model and Pacejka's Magic Formula, with combined slip.

The Magic Formula's laws are written in :mod:`.magic_formula` and are part of this namespace.

Plain functions of slip, normal load and friction coefficient, so they can be tested as
mathematics; the MuJoCo plant evaluates them every physics step over a whole batch.
Every law takes
scalars or numpy arrays (broadcast together) and returns numpy values of their shape; given
Python floats only, it computes on floats (one wheel of a lone run, a few microseconds instead
of one a numpy operation) and returns floats, with the bits an array's element would have
(``wmr_mj.ops`` picks libm or numpy where they agree, ``tests/test_tire.py`` checks).

Conventions (one wheel, its own ground frame: ``x`` forward along the wheel's heading, ``y`` to
its left, ``z`` up):

* Slip ratio ``kappa = (V_r - V_x) / max(|V_r|, |V_x|)`` with ``V_r = r Omega`` the rolling
  speed and ``V_x`` the hub's ground speed along the heading; 0 when both vanish. It lies in
  [-1, 1], is positive when driving (and equals the paper's slip degree (9), ``(r psi - v') /
  (r psi)``, there) and negative when braking.
* Slip angle ``alpha = atan(V_y / |V_x|)``, ``V_y`` the hub's lateral ground speed (left
  positive): positive when the wheel slides to its left. The lateral force opposes it:
  ``F_y = -C_alpha alpha`` for small angles.
* Stiffnesses are *normalised by the normal load*: the longitudinal slip stiffness is
  ``C_kappa = c_kappa F_z`` (N per unit slip) and the cornering stiffness
  ``C_alpha = c_alpha F_z`` (N/rad), as a tire's are, roughly, at moderate load. They do not
  depend on ``mu``: the tread is as stiff on ice as on tarmac, the peak comes at a smaller slip.
* Both models peak at exactly ``mu F_z`` and never leave the friction circle of that radius.

Sources: H. B. Pacejka, *Tire and Vehicle Dynamics*, 3rd ed., Butterworth-Heinemann 2012:
the brush model with a parabolic pressure distribution (Section 3.2; E. Fiala, "Seitenkraefte am
rollenden Luftreifen", VDI-Z 96, 1954), the Magic Formula (Chapter 4; Bakker, Nyborg & Pacejka,
"Tyre modelling for use in vehicle dynamics studies", SAE 870421, 1987, which also gives the
normalised-slip combination used in :func:`magic_formula`), and the relaxation-length transient
model (Chapter 7) that :func:`relax` discretises.
"""

from __future__ import annotations

import copy
import math
from abc import ABC, abstractmethod
from typing import Any, ClassVar

import numpy as np

from .. import ops

# The Magic Formula lives in its own module; its laws are part of this one's namespace, where
# the plant and the tests look for every tyre law.
from .magic_formula import (
    magic_formula,
    mf_hold,
    mf_peak_args,
    mf_peak_argument,
    mf_peak_slips,
    mf_pure,
    mf_pure_inverse,
    mf_utilisation,
)

Array = np.ndarray | float


# --------------------------------------------------------------------------- slips


def slip_ratio(v_roll: Array, v_x: Array, guard: float = 0.0) -> np.ndarray:
    """Longitudinal slip ratio ``(V_r - V_x) / max(|V_r|, |V_x|, guard)``, in [-1, 1].

    Args:
        v_roll: rolling speed ``r Omega`` of the wheel surface, m/s.
        v_x: ground speed of the hub along the wheel's heading, m/s.
        guard: smallest denominator, m/s (0: none).

    Returns:
        The slip ratio; 0 where the denominator is 0.

    """
    if not ops.all_floats(v_roll, v_x):
        v_roll, v_x = np.asarray(v_roll, dtype=float), np.asarray(v_x, dtype=float)
    den = ops.maximum(ops.maximum(ops.absolute(v_roll), ops.absolute(v_x)), float(guard))
    ok = den != 0.0
    return ops.scalar(ops.where(ok, (v_roll - v_x) / ops.denominator(den, ok), 0.0))


def slip_angle(v_y: Array, v_x: Array, guard: float = 1e-2) -> ops.Value:
    """Slip angle ``atan(V_y / max(|V_x|, guard))``, rad.

    Args:
        v_y: lateral ground speed of the hub, left positive, m/s.
        v_x: ground speed of the hub along the heading, m/s.
        guard: smallest ``|V_x|`` used as the denominator, m/s (at rest the angle is
            undefined; the guard keeps it finite and small).

    Returns:
        The slip angle in (-pi/2, pi/2).

    """
    if type(v_y) is not float or type(v_x) is not float:  # floats: the lone plant, at once
        if isinstance(v_y, np.ndarray) or isinstance(v_x, np.ndarray):
            return np.arctan(np.asarray(v_y, dtype=float) / np.maximum(np.abs(v_x), guard))
        v_y, v_x = float(v_y), float(v_x)
    # one wheel on floats: the same bits as an element of an array (ops.arctan)
    return ops.arctan(ops.div(v_y, max(abs(v_x), guard)))


def relax(u: Array, v_slip: Array, v_ref: Array, sigma: Array, dt: float) -> np.ndarray:
    """One implicit-Euler step of the relaxation-length model ``du/dt = V_s - |V_ref| u / sigma``.

    ``u`` is the contact patch's deformation (m); the transient slip is ``u / sigma``. In a
    steady state it equals ``V_s / |V_ref|``, the slip itself; at a standstill (``V_ref = 0``)
    ``u`` integrates the slip velocity, so the tire acts as a spring (static friction) instead
    of dividing by zero. Implicit in the relaxation term: stable for any ``dt``.

    Args:
        u: deformation at the start of the step, m.
        v_slip: slip velocity over the step (``V_r - V_x`` or ``V_y``), m/s.
        v_ref: reference speed of the slip's denominator, m/s.
        sigma: relaxation length, m (> 0).
        dt: time step, s.

    Returns:
        The deformation at the end of the step, m.

    """
    if type(v_slip) is not float:
        v_slip = np.asarray(v_slip, dtype=float)
    return (u + dt * v_slip) / (1.0 + dt * ops.absolute(v_ref) / sigma)


# --------------------------------------------------------------------------- Fiala


def fiala_pure(stiffness_slip: Array, f_max: Array) -> np.ndarray:
    """The brush model's force for one slip direction, N (odd in the slip).

    ``F = s - s^2 / (3 F_max) + s^3 / (27 F_max^2)`` below full sliding ``|s| < 3 F_max``, and
    ``F_max`` beyond, where ``s`` is the stiffness times the slip (the force a tire that never
    slid would give). The curve starts with slope 1 and reaches ``F_max`` with zero slope.

    Args:
        stiffness_slip: ``C kappa`` or ``C_alpha tan(alpha)``, N.
        f_max: ``mu F_z``, N (>= 0).

    Returns:
        The force, N, with the sign of ``stiffness_slip``.

    """
    s = stiffness_slip
    if not ops.all_floats(s, f_max):
        s, f_max = np.asarray(s, dtype=float), np.asarray(f_max, dtype=float)
    ok = f_max > 0.0
    x = ops.absolute(s) / (3.0 * ops.denominator(f_max, ok))
    t = 1.0 - ops.minimum(x, 1.0)
    # t t t, not t ** 3: numpy's power on arrays need not round as libm's pow does on floats
    mag = ops.where(x >= 1.0, f_max, f_max * (1.0 - t * t * t))
    return ops.scalar(ops.where(ok, ops.copysign(mag, s), 0.0))


def fiala_pure_inverse(force: float, f_max: float) -> float:
    """Stiffness times slip giving ``force`` in :func:`fiala_pure`, N; needs ``|force| < f_max``.

    Args:
        force: the force, N.
        f_max: ``mu F_z``, N (> 0).

    Returns:
        ``s`` with ``fiala_pure(s, f_max) == force``.

    Raises:
        ValueError: for ``|force| >= f_max`` (the force is reached by every larger slip).

    """
    if not abs(force) < f_max:
        raise ValueError(f"|force| = {abs(force)} N must be below the peak {f_max} N")
    return math.copysign(3.0 * f_max * (1.0 - (1.0 - abs(force) / f_max) ** (1.0 / 3.0)), force)


def fiala(
    kappa: Array,
    alpha: Array,
    fz: Array,
    mu: Array,
    c_kappa: Array,
    c_alpha: Array,
) -> tuple[np.ndarray, np.ndarray]:
    """Fiala brush model with combined slip: ``(F_x, F_y)``, N.

    The two stiffness-weighted slips ``s_x = c_kappa F_z kappa`` and ``s_y = c_alpha F_z
    tan(alpha)`` form one slip vector; its length goes through :func:`fiala_pure` and the
    force points along it (lateral opposing the slide). So the force never exceeds ``mu F_z``
    in any direction, and each pure-slip curve is Fiala's.

    Args:
        kappa: slip ratio (see the module's conventions).
        alpha: slip angle, rad, in (-pi/2, pi/2).
        fz: normal load, N (<= 0 gives no force).
        mu: friction coefficient (>= 0).
        c_kappa: longitudinal slip stiffness per unit load, 1 (N per N per unit slip).
        c_alpha: cornering stiffness per unit load, 1/rad.

    Returns:
        ``(F_x, F_y)`` in the wheel's ground frame, N.

    """
    if not ops.all_floats(kappa, alpha, fz, mu, c_kappa, c_alpha):
        fz = np.asarray(fz, dtype=float)
    f_max = mu * fz
    s_x = c_kappa * fz * kappa
    s_y = c_alpha * fz * ops.tan(alpha)
    s = ops.hypot(s_x, s_y)
    ok = (f_max > 0.0) & (s != 0.0)
    scale = ops.where(ok, fiala_pure(s, f_max) / ops.denominator(s, ok), 0.0)
    return ops.scalar(scale * s_x), ops.scalar(-scale * s_y)


def fiala_utilisation(
    kappa: Array, alpha: Array, mu: Array, c_kappa: Array, c_alpha: Array
) -> np.ndarray:
    """Combined slip of :func:`fiala` relative to full sliding: 1 where the force peaks.

    ``hypot(c_kappa kappa, c_alpha tan(alpha)) / (3 mu)``; the local slope of the force curve
    is ``(1 - rho)^2`` of the initial one below 1, and 0 beyond.

    Args:
        kappa: slip ratio.
        alpha: slip angle, rad.
        mu: friction coefficient.
        c_kappa: longitudinal slip stiffness per unit load, 1.
        c_alpha: cornering stiffness per unit load, 1/rad.

    Returns:
        ``rho >= 0`` (``inf`` on a frictionless floor with any slip).

    """
    if not ops.all_floats(kappa, alpha, mu, c_kappa, c_alpha):
        mu, kappa = np.asarray(mu, dtype=float), np.asarray(kappa, dtype=float)
    s = ops.hypot(c_kappa * kappa, c_alpha * ops.tan(alpha))
    ok = mu > 0.0
    return ops.scalar(
        ops.where(s == 0.0, 0.0, ops.where(ok, s / (3.0 * ops.denominator(mu, ok)), math.inf))
    )


def fiala_hold(kappa: Array, alpha: Array, rho: Array) -> tuple[Array, Array]:
    """The slip ``(kappa', alpha')`` in the direction of ``(kappa, alpha)`` where Fiala peaks.

    :func:`fiala_utilisation` is proportional to the length of ``(kappa, tan alpha)``, so
    both divided by ``rho`` have a utilisation of exactly 1 (rounding aside).

    Args:
        kappa: slip ratio.
        alpha: slip angle, rad.
        rho: their :func:`fiala_utilisation` (> 0).

    Returns:
        ``(kappa / rho, atan(tan(alpha) / rho))``.

    """
    if not ops.all_floats(kappa, alpha, rho):
        kappa = np.asarray(kappa, dtype=float)
    return kappa / rho, ops.arctan(ops.tan(alpha) / rho)


# --------------------------------------------------------------------------- laws as classes


class TireLaw(ABC):
    """A tyre law with its parameters: what the plant's contact patch asks of it.

    Parameters are floats (one wheel) or arrays broadcasting with the slips (a batch's (B, 1)
    columns against its (B, 2) wheels); the methods are the law's functions above on them.

    Attributes:
        name: the law's name in a scenario (``plant.mujoco.tire``).
        PARAMS: the ``[plant.mujoco]`` keys the constructor takes, in order.
    """

    name: ClassVar[str]
    PARAMS: ClassVar[tuple[str, ...]]

    @abstractmethod
    def force(self, kappa: Array, alpha: Array, fz: Array, mu: Array) -> tuple[Any, Any]:
        """``(F_x, F_y)``, N, at slip ratio ``kappa``, slip angle ``alpha`` (rad), load ``fz``."""

    @abstractmethod
    def utilisation(self, kappa: Array, alpha: Array, mu: Array) -> Any:
        """The normalised combined slip, 1 at the law's peak."""

    @abstractmethod
    def hold(self, kappa: Array, alpha: Array, rho: Array) -> tuple[Any, Any]:
        """The slip along ``(kappa, alpha)`` where the law peaks (its utilisation is 1)."""

    def member(self, i: int) -> TireLaw:
        """Row ``i`` of a law on (B, 1) columns, on floats: the same numbers as that row."""
        one = copy.copy(self)
        for key, value in vars(self).items():
            if isinstance(value, np.ndarray):
                setattr(one, key, float(value[i, 0]))
            elif isinstance(value, tuple):
                setattr(one, key, tuple(float(v[i, 0]) for v in value))
        return one


class Fiala(TireLaw):
    """:func:`fiala` with its stiffnesses per unit load ``c_kappa`` and ``c_alpha``."""

    name = "fiala"
    PARAMS = ("tire_slip_stiffness", "tire_cornering_stiffness")

    def __init__(self, c_kappa: Array, c_alpha: Array) -> None:
        self.c_k, self.c_a = c_kappa, c_alpha

    def force(self, kappa: Array, alpha: Array, fz: Array, mu: Array) -> tuple[Any, Any]:
        """:func:`fiala`."""
        return fiala(kappa, alpha, fz, mu, self.c_k, self.c_a)

    def utilisation(self, kappa: Array, alpha: Array, mu: Array) -> Any:
        """:func:`fiala_utilisation`."""
        return fiala_utilisation(kappa, alpha, mu, self.c_k, self.c_a)

    def hold(self, kappa: Array, alpha: Array, rho: Array) -> tuple[Any, Any]:
        """:func:`fiala_hold`."""
        return fiala_hold(kappa, alpha, rho)


class MagicFormula(TireLaw):
    """:func:`magic_formula` with its stiffnesses and shape and curvature factors."""

    name = "magic_formula"
    PARAMS = (*Fiala.PARAMS, "mf_C_x", "mf_E_x", "mf_C_y", "mf_E_y")

    def __init__(
        self, c_kappa: Array, c_alpha: Array, C_x: Array, E_x: Array, C_y: Array, E_y: Array
    ) -> None:
        self.c_k, self.c_a = c_kappa, c_alpha
        self.C_x, self.E_x, self.C_y, self.E_y = C_x, E_x, C_y, E_y
        self.peak_args: tuple[Any, Any] = mf_peak_args(C_x, E_x, C_y, E_y)

    def force(self, kappa: Array, alpha: Array, fz: Array, mu: Array) -> tuple[Any, Any]:
        """:func:`magic_formula`."""
        return magic_formula(
            kappa, alpha, fz, mu, self.c_k, self.c_a, self.C_x, self.E_x, self.C_y, self.E_y,
            self.peak_args,
        )  # fmt: skip

    def utilisation(self, kappa: Array, alpha: Array, mu: Array) -> Any:
        """:func:`mf_utilisation`."""
        return mf_utilisation(
            kappa, alpha, mu, self.c_k, self.c_a, self.C_x, self.E_x, self.C_y, self.E_y,
            self.peak_args,
        )  # fmt: skip

    def hold(self, kappa: Array, alpha: Array, rho: Array) -> tuple[Any, Any]:
        """:func:`mf_hold`."""
        return mf_hold(kappa, alpha, rho)


TIRE_MODELS: dict[str, type[TireLaw] | None] = {
    "coulomb": None,
    Fiala.name: Fiala,
    MagicFormula.name: MagicFormula,
}
"""Names a scenario may give ``plant.mujoco.tire``, each with its law; ``coulomb`` is
MuJoCo's own contact (no law of this module)."""


__all__ = [
    "TIRE_MODELS",
    "Fiala",
    "MagicFormula",
    "TireLaw",
    "fiala",
    "fiala_hold",
    "fiala_pure",
    "fiala_pure_inverse",
    "fiala_utilisation",
    "magic_formula",
    "mf_hold",
    "mf_peak_args",
    "mf_peak_argument",
    "mf_peak_slips",
    "mf_pure",
    "mf_pure_inverse",
    "mf_utilisation",
    "relax",
    "slip_angle",
    "slip_ratio",
]
