"""Parameters of the paper's controller as ``paper``, ``uncompensated`` and ``no_dob``.

Each dataclass checks its own fields (``__post_init__``, the rules of ``docs/checks.md``) and
declares its tunable keys and their natural ranges (``TUNABLE``, for ``wmr-mj tune``);
:meth:`PaperParams.check` is the check that needs the robot and the control period too.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass
from typing import ClassVar

from ..errors import require
from ..types import RobotParams
from .adaptive import ADAPTATION_ERRORS, outer_bounds
from .slip import SLIP_ESTIMATORS
from .torque import SWITCHING


def _is_number(value: object) -> bool:
    return isinstance(value, (int, float)) and not isinstance(value, bool) and math.isfinite(value)


def _bounds(value: object, key: str) -> tuple[float, float]:
    expected = "[lo, hi] with 0 < lo < hi (multiples of the nominal value)"
    ok = isinstance(value, (list, tuple)) and len(value) == 2
    ok = ok and all(_is_number(v) for v in value)  # type: ignore[attr-defined]
    require(ok, key, expected, value)
    lo, hi = float(value[0]), float(value[1])  # type: ignore[index]
    require(0 < lo < hi, key, expected, value)
    return lo, hi


@dataclass(frozen=True)
class PaperParams:
    """Parameters of the paper's controller (the ``[controller.paper]`` table).

    Defaults are the paper's Section 5 gains; the estimate and safeguard choices the paper
    leaves open are documented in ``docs/paper-reproduction.md``.

    Attributes:
        kx: kinematic gain on ``e_x`` in (15), 1/s.
        ky: kinematic gain on ``sin(e_theta/2)`` in (15), rad/s.
        k1: linear velocity-error gain of (23), N/(m/s) and N m/(rad/s).
        k2: switching gain of (23), N and N m.
        gamma: adaptation gain of (20).
        l1, l2: observer gains ``L = diag(l1, l2)`` of (22), kg/s and kg m^2/s.
        m_hat0_rel, I_hat0_rel: initial ``m_hat``, ``I_hat`` as multiples of the nominal
            robot's ``m`` and ``I``.
        m_bounds_rel, I_bounds_rel: projection bounds ``(Phi_min, Phi_max)`` of (20) as
            multiples of the nominal ``m`` and ``I``.
        use_adaptation: run the adaptive law (otherwise ``Phi_hat`` stays at its start).
        adaptation_error: ``"e_v"`` (default; the error the Lyapunov step (26) needs) or
            ``"e_c"`` (``A(s_hat)^-1 e_v``, as printed in (20)).
        use_observer: run the disturbance observer and cancel its estimate.
        compensate_slip: feed back ``A(s_hat)`` velocities (16)-(17) instead of ``A(0)``.
        slip_estimator: ``"robust"`` (heading-projected) or ``"printed"`` (eq. (11)).
        slip_min_speed: hold the slip estimate while the wheel speed is below this, m/s.
        slip_bound: clip slip estimates to ``[-slip_bound, slip_bound]``, in [0, 1).
        slip_filter_tau: slip low-pass time constant, s (0: none).
        slip_rate_limit: maximum change of a slip estimate, 1/s (0: none).
        switching: ``"sign"`` (literal sgn), ``"sat"`` or ``"tanh"`` boundary layer.
        boundary_layer: width of the layer, m/s and rad/s (unused by ``"sign"``).

    """

    kx: float = 5.0
    ky: float = 5.0
    k1: float = 5.0
    k2: float = 5.0
    gamma: float = 0.5
    l1: float = 30.0
    l2: float = 30.0
    m_hat0_rel: float = 1.0
    I_hat0_rel: float = 1.0
    m_bounds_rel: tuple[float, float] = (0.5, 2.0)
    I_bounds_rel: tuple[float, float] = (0.5, 2.0)
    use_adaptation: bool = True
    adaptation_error: str = "e_v"
    use_observer: bool = True
    compensate_slip: bool = True
    slip_estimator: str = "robust"
    slip_min_speed: float = 0.05
    slip_bound: float = 0.5
    slip_filter_tau: float = 0.0
    slip_rate_limit: float = 0.0
    switching: str = "sat"
    boundary_layer: float = 0.05

    TUNABLE: ClassVar[dict[str, str]] = {
        "kx": "log:0.5:50",
        "ky": "log:0.5:50",
        "k1": "log:0.5:50",
        "k2": "0:20",
        "gamma": "log:0.01:10",
        "l1": "log:3:250",
        "l2": "log:3:250",
    }
    """What ``wmr-mj tune`` searches by default: the gains of (15), (20), (22) and (23), a
    decade either side of the defaults (``wmr_mj.experiments.space`` SPECs)."""

    def __post_init__(self) -> None:
        for key in ("kx", "ky", "k1", "l1", "l2", "m_hat0_rel", "I_hat0_rel"):
            value = getattr(self, key)
            require(_is_number(value) and value > 0, key, "a number > 0", value)
        for key in ("k2", "gamma", "slip_filter_tau", "slip_rate_limit"):
            value = getattr(self, key)
            require(_is_number(value) and value >= 0, key, "a number >= 0", value)
        for f in dataclasses.fields(self):  # every switch, this class's and a subclass's
            if f.type in ("bool", bool):
                value = getattr(self, f.name)
                require(isinstance(value, bool), f.name, "true or false", value)
        m_b = _bounds(self.m_bounds_rel, "m_bounds_rel")
        I_b = _bounds(self.I_bounds_rel, "I_bounds_rel")
        object.__setattr__(self, "m_bounds_rel", m_b)
        object.__setattr__(self, "I_bounds_rel", I_b)
        require(
            m_b[0] <= self.m_hat0_rel <= m_b[1],
            "m_hat0_rel",
            f"a number inside m_bounds_rel {list(m_b)}",
            self.m_hat0_rel,
        )
        require(
            I_b[0] <= self.I_hat0_rel <= I_b[1],
            "I_hat0_rel",
            f"a number inside I_bounds_rel {list(I_b)}",
            self.I_hat0_rel,
        )
        require(
            self.adaptation_error in ADAPTATION_ERRORS,
            "adaptation_error",
            f"one of {', '.join(ADAPTATION_ERRORS)}",
            self.adaptation_error,
        )
        require(
            self.slip_estimator in SLIP_ESTIMATORS,
            "slip_estimator",
            f"one of {', '.join(SLIP_ESTIMATORS)}",
            self.slip_estimator,
        )
        require(
            _is_number(self.slip_min_speed) and self.slip_min_speed > 0,
            "slip_min_speed",
            "a number > 0 (m/s)",
            self.slip_min_speed,
        )
        require(
            _is_number(self.slip_bound) and 0 <= self.slip_bound < 1,
            "slip_bound",
            "a number in [0, 1)",
            self.slip_bound,
        )
        require(
            self.switching in SWITCHING,
            "switching",
            f"one of {', '.join(SWITCHING)}",
            self.switching,
        )
        require(
            _is_number(self.boundary_layer) and self.boundary_layer > 0,
            "boundary_layer",
            "a number > 0",
            self.boundary_layer,
        )

    def check(self, robot: RobotParams, control_dt: float) -> None:
        """Raise ParamError ``l1`` or ``l2`` for an observer gain the control period cannot take.

        The discrete observer's pole ``1 - l dt / m_hat`` must stay in (0, 1) for every
        estimate ``m_hat`` (``I_hat``) the adaptive law's projection can reach from the
        nominal ``robot``. Nothing to check with ``use_observer = false``. The scenario
        loader calls it (the registry's parameter-class hook), the controller when built.

        Args:
            robot: the nominal robot the controller is built for.
            control_dt: the control period, s.
        """
        p, dt = self, control_dt
        if not p.use_observer:
            return
        m_floor = outer_bounds(p.m_bounds_rel[0] * robot.m, p.m_bounds_rel[1] * robot.m)[0]
        I_floor = outer_bounds(p.I_bounds_rel[0] * robot.I, p.I_bounds_rel[1] * robot.I)[0]
        for key, gain, floor in (("l1", p.l1, m_floor), ("l2", p.l2, I_floor)):
            require(
                gain * dt < floor,
                key,
                f"l * control_dt < {floor:.4g} (the smallest reachable estimate), so {key} < "
                f"{floor / dt:.4g} at control_dt {dt:g} s, for the discrete observer to converge",
                gain,
            )


@dataclass(frozen=True)
class UncompensatedParams(PaperParams):
    """``paper`` without slip compensation: the velocity loop feeds back ``A(0)``."""

    compensate_slip: bool = False


@dataclass(frozen=True)
class NoDobParams(PaperParams):
    """``paper`` without the disturbance observer."""

    use_observer: bool = False

    TUNABLE: ClassVar[dict[str, str]] = {
        k: v for k, v in PaperParams.TUNABLE.items() if k not in ("l1", "l2")
    }
    """The paper's gains without the observer's (it does not run)."""
