"""Tyre contact: the tangential force of a tyre model at both wheels of a batch, each step.

Under ``tire = "fiala"`` or ``"magic_formula"`` the wheel-floor pairs keep only MuJoCo's
normal force (``condim`` 1) and :class:`TireContact` supplies the rest: per wheel the
relaxation-length deformation (:func:`wmr_mj.plants.tire.relax`), the law's force at the
transient slip, a hold of the deformation at the law's peak once the patch slides, and a
damper on the deformation rate below the peak. See ``docs/physics.md``.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np

from .. import tire
from .params import SLIP_GUARD, MujocoParams
from .state import SIDES, BodyState


class TireContact:
    """The tyre model of B members (one kind; each member its own parameters).

    Args:
        kind: ``"fiala"`` or ``"magic_formula"``.
        params: each member's settings.
        spin_mass: each member's wheel spin inertia at its rim, ``J / r^2``, (B,) kg.
        mass: each member's total mass, (B,) kg.

    Attributes:
        ux, uy: the contact patches' longitudinal and lateral deformation, (B, 2) m.
    """

    def __init__(
        self,
        kind: str,
        params: Sequence[MujocoParams],
        spin_mass: np.ndarray,
        mass: np.ndarray,
    ) -> None:
        self.kind = kind

        def col(key: str) -> np.ndarray:
            return np.array([[getattr(p, key)] for p in params], dtype=float)

        self.c_k, self.c_a = col("tire_slip_stiffness"), col("tire_cornering_stiffness")
        self.sig_x, self.sig_y = col("tire_relaxation_x"), col("tire_relaxation_y")
        zeta = col("tire_damping_ratio")
        # Critical damping 2 sqrt(k m_eff) with k = c F_z / sigma: the sqrt(F_z)-free part.
        self.damp_x = 2.0 * zeta * np.sqrt(self.c_k / self.sig_x * spin_mass[:, None])
        self.damp_y = 2.0 * zeta * np.sqrt(self.c_a / self.sig_y * 0.5 * mass[:, None])
        self.C_x, self.E_x = col("mf_C_x"), col("mf_E_x")
        self.C_y, self.E_y = col("mf_C_y"), col("mf_E_y")
        self.peak_args = tire.mf_peak_args(self.C_x, self.E_x, self.C_y, self.E_y)
        n = len(params)
        self.ux = np.zeros((n, 2))
        self.uy = np.zeros((n, 2))

    def force(
        self, kappa: np.ndarray, alpha: np.ndarray, fz: np.ndarray, mu: np.ndarray
    ) -> tuple[np.ndarray, np.ndarray]:
        """The law's ``(F_x, F_y)``, N, at slip ratio ``kappa`` and slip angle ``alpha`` (rad)."""
        if self.kind == "fiala":
            return tire.fiala(kappa, alpha, fz, mu, self.c_k, self.c_a)
        return tire.magic_formula(
            kappa, alpha, fz, mu, self.c_k, self.c_a, self.C_x, self.E_x, self.C_y, self.E_y,
            self.peak_args,
        )  # fmt: skip

    def utilisation(self, kappa: np.ndarray, alpha: np.ndarray, mu: np.ndarray) -> np.ndarray:
        """The law's normalised combined slip, 1 at its peak."""
        if self.kind == "fiala":
            return tire.fiala_utilisation(kappa, alpha, mu, self.c_k, self.c_a)
        return tire.mf_utilisation(
            kappa, alpha, mu, self.c_k, self.c_a, self.C_x, self.E_x, self.C_y, self.E_y,
            self.peak_args,
        )  # fmt: skip

    def hold(
        self, kappa: np.ndarray, alpha: np.ndarray, rho: np.ndarray
    ) -> tuple[np.ndarray, np.ndarray]:
        """The slip along ``(kappa, alpha)`` where the law peaks (its utilisation is 1)."""
        if self.kind == "fiala":
            return tire.fiala_hold(kappa, alpha, rho)
        return tire.mf_hold(kappa, alpha, rho)

    def step(
        self,
        body: BodyState,
        psi: np.ndarray,
        r: np.ndarray,
        fz: np.ndarray,
        mu: np.ndarray,
        dt: float,
        members: np.ndarray,
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Advance the deformations one physics step; the forces to apply during it.

        Args:
            body: the chassis state now.
            psi: wheel speeds relative to the chassis, (B, 2) rad/s.
            r: wheel radii, (B,) m.
            fz: normal loads (previous step's), (B, 2) N.
            mu: friction below each hub, (B, 2).
            dt: physics step, s.
            members: (B,) bool, the members that step (the others keep their deformation).

        Returns:
            ``(F_x, F_y, wrench)``: the forces along and across each wheel's heading (B, 2) N,
            and the world wrench ``(B, 2, 6)`` for ``xfrc_applied`` of each wheel body (force
            at the floor point below the hub, and the moment of its offset from the hub).
        """
        fx, fy = body.floor_heading()
        V_x, V_y = body.hub_velocity(fx, fy, SIDES)
        V_r = r[:, None] * (psi + body.spin[:, None])
        ux, uy = self.ux, self.uy
        with np.errstate(all="ignore"):  # members that diverged carry NaN; they stop anyway
            ux_new = tire.relax(ux, V_r - V_x, np.maximum(np.abs(V_x), np.abs(V_r)), self.sig_x, dt)
            uy_new = tire.relax(uy, V_y, V_x, self.sig_y, dt)
            kappa, alpha = ux_new / self.sig_x, np.arctan(uy_new / self.sig_y)
            rho = self.utilisation(kappa, alpha, mu)
            slide = rho > 1.0
            if slide.any():  # (where no wheel slides, every np.where below keeps the left side)
                # Past the peak the patch slides: its elastic deformation is held at the
                # peak's (no slip memory to spring back from once sliding stops), and the
                # force follows the kinematic slip if that is past the peak too.
                k_hold, a_hold = self.hold(kappa, alpha, np.where(slide, rho, 1.0))
                ux_new = np.where(slide, k_hold * self.sig_x, ux_new)
                uy_new = np.where(slide, np.tan(a_hold) * self.sig_y, uy_new)
                k_kin = tire.slip_ratio(V_r, V_x, SLIP_GUARD)
                a_kin = tire.slip_angle(V_y, V_x, SLIP_GUARD)
                kin = slide & (self.utilisation(k_kin, a_kin, mu) > 1.0)
                kappa = np.where(kin, k_kin, np.where(slide, k_hold, kappa))
                alpha = np.where(kin, a_kin, np.where(slide, a_hold, alpha))
            F_x, F_y = self.force(kappa, alpha, fz, mu)
            # The damper acts on the elastic deformation only, fading with the slope of the
            # force curve (Fiala's is (1 - rho)^2 of the initial one); off once sliding.
            damped = (fz > 0.0) & (rho < 1.0)
            root = (1.0 - rho) * np.sqrt(np.maximum(fz, 0.0))
            Fd_x = F_x + self.damp_x * root * (ux_new - ux) / dt
            Fd_y = F_y - self.damp_y * root * (uy_new - uy) / dt
            total = np.hypot(Fd_x, Fd_y)
            cap = np.where(total > mu * fz, mu * fz / np.where(total > 0.0, total, 1.0), 1.0)
            F_x = np.where(damped, Fd_x * cap, F_x)
            F_y = np.where(damped, Fd_y * cap, F_y)
        if members.all():
            self.ux, self.uy = ux_new, uy_new
        else:
            keep = members[:, None]
            self.ux = np.where(keep, ux_new, ux)
            self.uy = np.where(keep, uy_new, uy)
        wrench = np.zeros((*F_x.shape, 6))
        wx = wrench[:, :, 0] = F_x * fx[:, None] - F_y * fy[:, None]
        wy = wrench[:, :, 1] = F_x * fy[:, None] + F_y * fx[:, None]
        h = body.hub_height(SIDES)
        wrench[:, :, 3] = h * wy
        wrench[:, :, 4] = -h * wx
        return F_x, F_y, wrench

    def reset(self) -> None:
        """Relax every patch (after settling)."""
        self.ux[:] = 0.0
        self.uy[:] = 0.0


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
