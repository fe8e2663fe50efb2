"""``policy``: a saved policy driving the wheels from the measurement, as the env trained it.

The policy reads the environment's observation (:mod:`wmr_mj.control.policy_input`: the
measurement in the robot frame, the reference's feed-forward, its own previous action) and
returns the action: the wheel torques as fractions of the torque limit, in [-1, 1]. A
policy trained with ``residual=NAME`` in the environment corrects controller ``NAME``'s
torques; the file says so and carries that controller's parameters, so ``compare`` runs the
same law the policy was trained on.

Files:

- ``.npz``, a linear policy (:class:`LinearPolicy`): ``W`` (2, 14), the observation's
  ``mean`` and ``std`` (14,), ``residual`` (a controller name or ``""``), ``base_params``
  (that controller's parameters as JSON), ``names`` (the observation's terms). The action is
  ``clip(W (obs - mean) / std, -1, 1)``, each member's sum taken term by term in a fixed
  order, so a member's torques do not depend on the batch it runs in.
- ``.onnx`` through onnxruntime (the ``rl`` extra): one float32 input (N, 14), the first
  output (N, 2) the action (clipped to [-1, 1] here); metadata ``residual`` and
  ``base_params`` as in the ``.npz``. Each member is evaluated alone (a batch of one row).
"""

from __future__ import annotations

import json
from collections.abc import Sequence
from dataclasses import asdict, dataclass, fields
from pathlib import Path
from typing import Any

import numpy as np

from ..errors import InputError
from ..types import RobotParams
from . import registry
from .policy_input import NAMES, SIZE, observe


@dataclass(frozen=True)
class PolicyParams:
    """Parameters of ``policy``.

    Attributes:
        path: the saved policy, a ``.npz`` linear policy or an ``.onnx`` model; ``""`` (the
            default) is the zero policy, whose action is always 0: zero torques.
    """

    path: str = ""


@dataclass
class LinearPolicy:
    """``a = clip(W (obs - mean) / std, -1, 1)``; see the module's docstring.

    Attributes:
        W: (2, SIZE) gains.
        mean: (SIZE,) observation mean.
        std: (SIZE,) observation scale (> 0).
        residual: the controller the action corrects, or ``""`` (the action is the torque).
        base_params: that controller's parameters (field -> value).
    """

    W: np.ndarray
    mean: np.ndarray
    std: np.ndarray
    residual: str = ""
    base_params: dict[str, Any] | None = None

    @classmethod
    def zeros(cls, residual: str = "", base_params: dict[str, Any] | None = None) -> LinearPolicy:
        """The policy that always answers 0 (the base controller alone with ``residual``)."""
        return cls(np.zeros((2, SIZE)), np.zeros(SIZE), np.ones(SIZE), residual, base_params)

    def act(self, obs: np.ndarray) -> np.ndarray:
        """The actions of B observations, (B, SIZE) -> (B, 2)."""
        z = (np.asarray(obs, dtype=np.float64) - self.mean) / self.std
        out = np.zeros((z.shape[0], 2))
        for j in range(2):
            acc = out[:, j]
            for i in range(SIZE):
                acc += self.W[j, i] * z[:, i]  # term by term: the same bits in any batch
        return np.clip(out, -1.0, 1.0)

    def save(self, path: str | Path) -> None:
        """Write the policy to ``path`` (``.npz``)."""
        np.savez(
            path,
            W=self.W,
            mean=self.mean,
            std=self.std,
            residual=np.array(self.residual),
            base_params=np.array(json.dumps(self.base_params or {})),
            names=np.array(NAMES),
        )

    @classmethod
    def load(cls, path: str | Path) -> LinearPolicy:
        """Read a ``.npz`` policy; InputError naming the file and what is wrong."""
        try:
            with np.load(path, allow_pickle=False) as f:
                data = {k: f[k] for k in f.files}
        except (OSError, ValueError) as exc:
            raise InputError(
                f"{path}: controller.policy.path: cannot read a .npz policy ({exc})"
            ) from exc
        need = {"W", "mean", "std", "names"}
        if need - set(data):
            missing = sorted(need - set(data))
            raise InputError(f"{path}: expected arrays {sorted(need)}, missing {missing}")
        if tuple(data["names"].tolist()) != NAMES:
            raise InputError(f"{path}: names: expected the observation {list(NAMES)}")
        W, mean, std = (np.asarray(data[k], dtype=np.float64) for k in ("W", "mean", "std"))
        if W.shape != (2, SIZE) or mean.shape != (SIZE,) or std.shape != (SIZE,):
            raise InputError(f"{path}: expected W (2, {SIZE}), mean and std ({SIZE},)")
        if not (np.isfinite(W).all() and np.isfinite(mean).all() and (std > 0).all()):
            raise InputError(f"{path}: expected finite W and mean and a std > 0")
        residual = str(data.get("residual", np.array(""))) or ""
        base = json.loads(str(data.get("base_params", np.array("{}"))))
        return cls(W, mean, std, residual, base)


class OnnxPolicy:
    """An ONNX model evaluated one row at a time (see the module's docstring)."""

    def __init__(self, path: str) -> None:
        try:
            import onnxruntime as ort
        except ImportError as exc:
            raise InputError(
                f"{path}: an .onnx policy needs onnxruntime: pip install 'wmr_mj[rl]'"
            ) from exc
        try:
            self.session = ort.InferenceSession(path, providers=["CPUExecutionProvider"])
        except Exception as exc:  # onnxruntime raises its own exception types
            raise InputError(
                f"{path}: controller.policy.path: cannot load the ONNX model ({exc})"
            ) from exc
        self.input = self.session.get_inputs()[0].name
        meta = self.session.get_modelmeta().custom_metadata_map
        self.residual = meta.get("residual", "")
        self.base_params = json.loads(meta.get("base_params", "{}"))

    def act(self, obs: np.ndarray) -> np.ndarray:
        """The actions of B observations, (B, SIZE) -> (B, 2)."""
        rows = np.asarray(obs, dtype=np.float32)
        out = np.empty((rows.shape[0], 2))
        for b in range(rows.shape[0]):
            got = self.session.run(None, {self.input: rows[b : b + 1]})[0]
            out[b] = np.asarray(got, dtype=np.float64).reshape(2)
        return np.clip(out, -1.0, 1.0)


def load_policy(path: str) -> LinearPolicy | OnnxPolicy:
    """The policy saved at ``path`` (``.npz`` or ``.onnx``); ``""``: the zero policy."""
    if not path:
        return LinearPolicy.zeros()
    if not Path(path).is_file():
        raise InputError(f"{path}: controller.policy.path: no such file")
    if path.endswith(".onnx"):
        return OnnxPolicy(path)
    if path.endswith(".npz"):
        return LinearPolicy.load(path)
    raise InputError(f"{path}: controller.policy.path: expected a .npz or .onnx file")


def base_params_of(params: Any) -> dict[str, Any]:
    """A controller's parameter dataclass as the JSON-able mapping a policy file keeps."""
    return asdict(params)


def _base_params(cls: type, values: dict[str, Any], path: str) -> Any:
    known = {f.name for f in fields(cls)}
    extra = set(values) - known
    if extra:
        raise InputError(f"{path}: base_params: unknown keys {sorted(extra)} of {cls.__name__}")
    return cls(**{k: tuple(v) if isinstance(v, list) else v for k, v in values.items()})


class PolicyController:
    """The ``policy`` controller: a saved policy on the measurement (module docstring)."""

    def __init__(
        self, params: Sequence[PolicyParams], robots: Sequence[RobotParams], control_dt: float
    ) -> None:
        paths = {p.path for p in params}
        if len(paths) != 1:
            raise InputError(
                f"controller.policy.path: expected one policy a batch, got {sorted(paths)}"
            )
        path = paths.pop()
        self.policy = load_policy(path)
        self.lone = len(robots) == 1
        self.limit = np.array([rb.torque_limit for rb in robots])
        self.prev = np.zeros((len(robots), 2))
        self.base: Any = None
        if self.policy.residual:
            spec = registry.get(self.policy.residual)
            base = _base_params(spec.params_cls, self.policy.base_params or {}, path)
            self.base = spec.factory([base] * len(robots), robots, control_dt)
        self.internals: dict[str, Any] = {}

    def reset(self, meas: Any, ref: Any) -> None:
        """Start with a previous action of 0 (and reset the base controller)."""
        self.prev[:] = 0.0
        if self.base is not None:
            self.base.reset(meas, ref)

    def step(self, meas: Any, ref: Any) -> tuple[Any, Any]:
        """Return ``(tau_L, tau_R)``, N m: the policy's action on the observation."""
        obs = observe(meas, ref, self.prev[:, 0], self.prev[:, 1])
        a = self.policy.act(obs)
        lim = self.limit
        if self.base is not None:
            b_L, b_R = self.base.step(meas, ref)
            tau_L = np.clip(b_L + a[:, 0] * lim, -lim, lim)
            tau_R = np.clip(b_R + a[:, 1] * lim, -lim, lim)
        else:
            tau_L, tau_R = a[:, 0] * lim, a[:, 1] * lim
        self.prev = a
        if self.lone:
            return float(tau_L[0]), float(tau_R[0])
        return tau_L, tau_R
