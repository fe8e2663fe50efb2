"""Tyre contact: the tangential force of a tyre model at the robots' wheels, each step.

Under ``tire = "fiala"`` or ``"magic_formula"`` the wheel-floor pairs keep only MuJoCo's
normal force (``condim`` 1) and :func:`patch_step` supplies the rest: per wheel the
relaxation-length deformation (:func:`wmr_mj.plants.tire.relax`), the law's force at the
transient slip, a hold of the deformation at the law's peak once the patch slides, and a
damper on the deformation rate below the peak. :class:`TireContact` runs it over lanes
(:mod:`.lanes`): a batch's (B, 2) arrays, or a lone robot's wheels one float each, with the
same bits. See ``docs/physics.md``.
"""

from __future__ import annotations

import copy
import math
from collections.abc import Sequence
from typing import Any

import numpy as np

from ... import ops
from ...ops import Value
from .. import tire
from ..ground import Ground
from .lanes import col
from .params import SLIP_GUARD, MujocoParams
from .state import BodyState


class ContactLaw:
    """A tyre model's law and its contact patch, for B members ((B, 1) arrays) or one (floats).

    Args:
        law: the force law (:data:`wmr_mj.plants.tire.TIRE_MODELS`: ``"fiala"``,
            ``"magic_formula"``).
        params: each member's settings.
        spin_mass: each member's wheel spin inertia at its rim, ``J / r^2``, (B,) kg.
        mass: each member's total mass, (B,) kg.

    Attributes:
        law: the :class:`~wmr_mj.plants.tire.TireLaw` on the members' parameters.
        force, utilisation, hold: its methods.
        sig_x, sig_y: relaxation lengths, m.
        damp_x, damp_y: the patch's damping without its ``sqrt(F_z)`` factor.
    """

    def __init__(
        self,
        law: str,
        params: Sequence[MujocoParams],
        spin_mass: np.ndarray,
        mass: np.ndarray,
    ) -> None:
        def column(key: str) -> np.ndarray:
            return np.array([[getattr(p, key)] for p in params], dtype=float)

        cls = tire.TIRE_MODELS[law]
        if cls is None:
            raise ValueError(f"{law!r} is MuJoCo's own contact, not a tyre law")
        self._bind(cls(*map(column, cls.PARAMS)))
        c_k, c_a = column("tire_slip_stiffness"), column("tire_cornering_stiffness")
        self.sig_x, self.sig_y = column("tire_relaxation_x"), column("tire_relaxation_y")
        zeta = column("tire_damping_ratio")
        # Critical damping 2 sqrt(k m_eff) with k = c F_z / sigma: the sqrt(F_z)-free part.
        self.damp_x: Any = 2.0 * zeta * np.sqrt(c_k / self.sig_x * spin_mass[:, None])
        self.damp_y: Any = 2.0 * zeta * np.sqrt(c_a / self.sig_y * 0.5 * mass[:, None])

    def _bind(self, law: tire.TireLaw) -> None:
        # Bound methods as attributes: the patch step calls them without a further frame.
        self.law = law
        self.force, self.utilisation, self.hold = law.force, law.utilisation, law.hold

    def member(self, i: int) -> ContactLaw:
        """Member ``i``'s law on floats (a lone run's wheels), the same numbers as its row."""
        one = copy.copy(self)
        for key in ("sig_x", "sig_y", "damp_x", "damp_y"):
            setattr(one, key, float(getattr(self, key)[i, 0]))
        one._bind(self.law.member(i))
        return one


def patch_step(
    law: ContactLaw,
    ux: Value,
    uy: Value,
    V_x: Value,
    V_y: Value,
    V_r: Value,
    fz: Value,
    mu: Value,
    dt: float,
) -> tuple[Value, Value, Value, Value]:
    """One physics step of a wheel's contact patch: its new deformation and its force.

    Floats for one wheel, or (B, 2) arrays for a batch's wheels (``law`` alike).

    Args:
        law: the tyre model.
        ux: the patch's longitudinal deformation, m.
        uy: its lateral deformation, m.
        V_x: the hub's ground velocity along the wheel's heading, m/s.
        V_y: and across it (left positive), m/s.
        V_r: the rolling speed of the wheel's surface, m/s.
        fz: normal load (previous step's), N.
        mu: friction below the hub.
        dt: physics step, s.

    Returns:
        ``(ux, uy, F_x, F_y)``: the deformations at the step's end (m) and the force along
        and across the heading during it (N).
    """
    ux_new = tire.relax(
        ux, V_r - V_x, ops.maximum(ops.absolute(V_x), ops.absolute(V_r)), law.sig_x, dt
    )
    uy_new = tire.relax(uy, V_y, V_x, law.sig_y, dt)
    kappa, alpha = ux_new / law.sig_x, ops.arctan(uy_new / law.sig_y)
    rho = law.utilisation(kappa, alpha, mu)
    slide = rho > 1.0
    if ops.any_true(slide):  # (where no wheel slides, every selection below keeps its left side)
        # Past the peak the patch slides: its elastic deformation is held at the peak's (no
        # slip memory to spring back from once sliding stops), and the force follows the
        # kinematic slip if that is past the peak too.
        k_hold, a_hold = law.hold(kappa, alpha, ops.where(slide, rho, 1.0))
        ux_new = ops.where(slide, k_hold * law.sig_x, ux_new)
        uy_new = ops.where(slide, ops.tan(a_hold) * law.sig_y, uy_new)
        k_kin = tire.slip_ratio(V_r, V_x, SLIP_GUARD)
        a_kin = tire.slip_angle(V_y, V_x, SLIP_GUARD)
        kin = slide & (law.utilisation(k_kin, a_kin, mu) > 1.0)
        kappa = ops.where(kin, k_kin, ops.where(slide, k_hold, kappa))
        alpha = ops.where(kin, a_kin, ops.where(slide, a_hold, alpha))
    F_x, F_y = law.force(kappa, alpha, fz, mu)
    # The damper acts on the elastic deformation only, fading with the slope of the force
    # curve (Fiala's is (1 - rho)^2 of the initial one); off once sliding.
    damped = (fz > 0.0) & (rho < 1.0)
    root = (1.0 - rho) * ops.sqrt(ops.maximum(fz, 0.0))
    Fd_x = F_x + law.damp_x * root * (ux_new - ux) / dt
    Fd_y = F_y - law.damp_y * root * (uy_new - uy) / dt
    total = ops.hypot(Fd_x, Fd_y)
    cap = ops.where(total > mu * fz, mu * fz / ops.where(total > 0.0, total, 1.0), 1.0)
    F_x = ops.where(damped, Fd_x * cap, F_x)
    F_y = ops.where(damped, Fd_y * cap, F_y)
    return ux_new, uy_new, F_x, F_y


class TireContact:
    """The tyre model of a member set (one kind; each member its own parameters), over lanes.

    Args:
        law: the members' :class:`ContactLaw` (on (B, 1) arrays, or floats for a lone member).
        lanes: how the members' per-wheel quantities are held (:mod:`.lanes`).
        ground: the surface the members' wheels roll on (its contact frame and wrench).

    Attributes:
        law, ground: as given.
        ux, uy: the contact patches' longitudinal and lateral deformation, per wheel, m.
    """

    def __init__(self, law: ContactLaw, lanes: Any, ground: Ground) -> None:
        self.law, self.ground = law, ground
        self._lanes = lanes
        self.sides = lanes.sides
        self.ux = lanes.zeros()
        self.uy = lanes.zeros()

    def step(
        self,
        body: BodyState,
        psi: list[Value],
        r: Value,
        fz: list[Value],
        mu: list[Value],
        dt: float,
        on: Value,
        rows: list[Any],
    ) -> tuple[list[Value], list[Value]]:
        """Advance the deformations one physics step; the forces to apply during it.

        Per-wheel arguments and results are lanes (:mod:`.lanes`).

        Args:
            body: the chassis state now.
            psi: wheel speeds relative to the chassis, rad/s.
            r: wheel radii lined up with a lane (``col``), m.
            fz: normal loads (previous step's), N.
            mu: friction below each hub.
            dt: physics step, s.
            on: the members that step (the others keep their deformation): True for all,
                else (B, 1) bool.
            rows: each lane's world wrench to fill for ``xfrc_applied`` of its wheel bodies,
                ``row[c]`` component ``c`` (:meth:`wmr_mj.plants.ground.Ground.wrench`).

        Returns:
            ``(F_x, F_y)``: the forces along and across each wheel's heading, N.
        """
        ground = self.ground
        frame = ground.contact_frame(body)
        lined, spin = tuple(map(col, frame)), col(body.spin)
        law, ux, uy = self.law, self.ux, self.uy
        F_x, F_y = [], []
        velocities = ground.hub_velocities(body, frame, self.sides)
        for j, side in enumerate(self.sides):
            V_x, V_y = velocities[j]
            V_r = r * (psi[j] + spin)
            u_x, u_y, f_x, f_y = patch_step(law, ux[j], uy[j], V_x, V_y, V_r, fz[j], mu[j], dt)
            ux[j], uy[j] = ops.where(on, u_x, ux[j]), ops.where(on, u_y, uy[j])
            ground.wrench(rows[j], lined, f_x, f_y, body, side)
            F_x.append(f_x)
            F_y.append(f_y)
        return F_x, F_y

    def relax(self, i: int) -> None:
        """Relax member ``i``'s patches (after settling)."""
        self._lanes.clear(self.ux, i)
        self._lanes.clear(self.uy, i)


def check_stiffness(params: MujocoParams, spin_mass: float, mass: float, physics_dt: float) -> str:
    """Why a tyre's contact spring is too stiff for the physics step, or ``""``.

    The spring is integrated explicitly: its natural frequency against the wheel's spin
    inertia at twice the static load must stay under ``0.7 / physics_dt``.
    """
    load = mass * 9.81
    omega_n = math.sqrt(params.tire_slip_stiffness * load / params.tire_relaxation_x / spin_mass)
    if omega_n * physics_dt <= 0.7:
        return ""
    shortest = params.tire_relaxation_x * (omega_n * physics_dt / 0.7) ** 2
    return (
        f"a relaxation length >= {shortest:.4g} m at physics_dt = {physics_dt} s "
        "(a stiffer contact needs a shorter step)"
    )
