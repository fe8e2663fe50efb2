"""Controllers: the paper's method and its parts, variants and baselines, by name.

The built-in controllers are registered here (the registry imports none of them); others
register through :func:`wmr_mj.register_controller`.
"""

from .baselines import KanayamaPI, KanayamaPIParams
from .open_loop import OpenLoop, OpenLoopParams
from .paper_params import NoDobParams, PaperParams, UncompensatedParams
from .policy import PolicyController, PolicyParams
from .registry import ControllerSpec, build, controllers, get, register
from .traction import PaperTCParams, paper_family

register(
    "kanayama_pi",
    "Kanayama's kinematic law on per-wheel PI speed loops (encoder rates), with anti-windup",
    KanayamaPIParams,
    KanayamaPI,
)
register(
    "open_loop",
    "constant wheel torques torque_L, torque_R (N m); for identification and physics tests",
    OpenLoopParams,
    OpenLoop,
)
register(
    "paper",
    "Wang & Zhai: slip-compensated kinematic law (15), adaptive law (20), observer (22), "
    "torque law (23)",
    PaperParams,
    paper_family,
)
register(
    "uncompensated",
    "the paper's controller feeding back encoder velocity A(0): no slip compensation",
    UncompensatedParams,
    paper_family,
)
register(
    "no_dob",
    "the paper's controller without the disturbance observer",
    NoDobParams,
    paper_family,
)
register(
    "paper_tc",
    "our extension: the paper's controller with a bounded, rate-limited slip estimate, a "
    "spin-aware trust gate and traction control",
    PaperTCParams,
    paper_family,
)
register(
    "policy",
    "a saved policy (.npz linear, or .onnx) on the measurement, as trained in the Gymnasium "
    "environment; set controller.policy.path",
    PolicyParams,
    PolicyController,
)

__all__ = ["ControllerSpec", "build", "controllers", "get", "register"]
