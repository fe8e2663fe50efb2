"""The MuJoCo plant: the robot of ``assets/wmr.xml`` driving over a friction field.

Modules by concern: :mod:`.params` (settings), :mod:`.model` (the MjSpec), :mod:`.state`
(rotation, hubs and their velocities from ``qpos`` / ``qvel``), :mod:`.friction` (friction
sampled below the hubs), :mod:`.contact` (tyre forces), :mod:`.motor` (saturation and the
torque-speed line), :mod:`.worlds` (the members' models and data), :mod:`.lanes` (their
state as arrays, or as floats for one), :mod:`.stepping` (a control period of physics
steps), :mod:`.robots` (members built, settled and stepped, on either), :mod:`.batch` (the
batch's interface) and :mod:`.plant` (the lone robot's). The physics behind them is in
``docs/physics.md``.
"""

from ..terrain import patch_clearance
from .batch import BatchMujocoPlant
from .model import asset_xml, build_model, build_spec, mu_rgba, yaw_inertia_about_com
from .params import INTEGRATORS, MAX_PHYSICS_DT, SLIP_GUARD, MujocoParams
from .plant import MujocoPlant
from .worlds import Member

__all__ = [
    "INTEGRATORS",
    "MAX_PHYSICS_DT",
    "SLIP_GUARD",
    "BatchMujocoPlant",
    "Member",
    "MujocoParams",
    "MujocoPlant",
    "asset_xml",
    "build_model",
    "build_spec",
    "mu_rgba",
    "patch_clearance",
    "yaw_inertia_about_com",
]
