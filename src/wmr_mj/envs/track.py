"""``wmr_mj/Track-v0``: track a scenario's reference, one control period a step.

The observation is :func:`wmr_mj.control.policy_input.observe` of the measurement (never
truth), the action the two wheel torques as fractions of the torque limit (or, with
``residual``, a correction added to that controller's torques), the reward
:class:`~wmr_mj.envs.fleet.RewardWeights`. An episode runs one member of the scenario's
ensemble: ``reset(options={"member": K})`` picks member K, otherwise the reset's generator
draws one from ``members``. It ends ``terminated`` where the closed loop would call the run
diverged and ``truncated`` at the scenario's duration. ``info`` carries the step's truth.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

import gymnasium as gym
import numpy as np
from gymnasium import spaces

from ..control.policy_input import SIZE, bounds
from ..errors import ArgumentError, InputError
from ..gl import no_display
from ..reference import make_reference
from ..scenario import Scenario, load_scenario
from .fleet import Fleet, RewardWeights

RENDER_MODES = ("rgb_array", "human")


def load(scenario: str | Scenario | None, overrides: Mapping[str, Any] | None) -> Scenario:
    """The scenario by name, path or object, with ``overrides`` (dotted keys) applied."""
    if isinstance(scenario, Scenario):
        return scenario.with_overrides(overrides) if overrides else scenario
    return load_scenario("wet_patch" if scenario is None else scenario, overrides)


class Draws:
    """A family's draws for resets: training draws in order, or the one a reset names.

    Each reset without ``options["member"]`` takes the next training draw
    (``TUNING_OFFSET + j``, ``j = 0, 1, ...``: never a judging draw), so passing ``family=``
    is domain randomization over the family's distributions.
    """

    def __init__(self, family: Any, overrides: Mapping[str, Any] | None) -> None:
        from ..experiments.family import load_family
        from ..experiments.training import TUNING_OFFSET

        self.family = load_family(family, overrides)
        self.next = TUNING_OFFSET

    def scenario(self, k: int) -> Scenario:
        """Draw ``k``'s scenario."""
        return self.family.draw(k).scenario

    def take(self) -> int:
        """The next training draw's index."""
        k, self.next = self.next, self.next + 1
        return k


def load_source(
    scenario: str | Scenario | None, overrides: Mapping[str, Any] | None, family: Any
) -> tuple[Scenario, Draws | None]:
    """The nominal scenario and, with ``family``, its draws (``scenario`` must then be None)."""
    if family is None:
        return load(scenario, overrides), None
    if scenario is not None:
        raise InputError("Track-v0: scenario and family: expected one of them")
    draws = Draws(family, overrides)
    return draws.scenario(0), draws


def member_range(scenario: Scenario, members: Any) -> tuple[int, int]:
    """``[lo, hi)`` of the members resets draw from (default: the scenario's ensemble)."""
    if members is None:
        return 0, scenario.ensemble.members
    if isinstance(members, range) and members.step == 1:
        lo, hi = members.start, members.stop
    elif isinstance(members, tuple | list) and len(members) == 2:
        lo, hi = members
    else:
        raise InputError(f"Track-v0: members: expected (lo, hi) or range(lo, hi), got {members!r}")
    ok = all(isinstance(v, int) and not isinstance(v, bool) for v in (lo, hi))
    if not (ok and 0 <= lo < hi):
        raise InputError(f"Track-v0: members: expected integers 0 <= lo < hi, got {members!r}")
    return int(lo), int(hi)


def actions_of(action: Any, n: int, used: np.ndarray | None = None) -> np.ndarray:
    """``action`` as (n, 2) torque fractions, checked finite where ``used`` (default: all).

    Values outside [-1, 1] are kept (the fleet clips them); a NaN or an infinity would run
    the plant on NaN torques and return NaN observations and rewards.

    Raises:
        InputError: the action is not ``n`` pairs of numbers, or a used one is not finite.
    """
    shape = "(2,)" if n == 1 else f"({n}, 2)"
    try:
        a = np.asarray(action, dtype=np.float64).reshape(n, 2)
    except (TypeError, ValueError):
        raise InputError(
            f"Track-v0: step: action: expected {shape} numbers, got {action!r}"
        ) from None
    bad = ~np.isfinite(a).all(axis=1) & (True if used is None else used)
    if bad.any():
        rows = np.flatnonzero(bad)
        where = "action" if n == 1 else f"actions of sub-environments {rows.tolist()}"
        raise InputError(
            f"Track-v0: step: {where}: expected finite numbers (outside [-1, 1] they are "
            f"clipped), got {a[rows].tolist() if n > 1 else a[0].tolist()}"
        )
    return a


def spaces_of() -> tuple[spaces.Box, spaces.Box]:
    """``(observation_space, action_space)`` of one environment."""
    low, high = bounds()
    obs = spaces.Box(low, high, shape=(SIZE,), dtype=np.float64)
    act = spaces.Box(-1.0, 1.0, shape=(2,), dtype=np.float64)
    return obs, act


def reset_member(
    options: Mapping[str, Any] | None,
    rng: np.random.Generator,
    lo: int,
    hi: int,
    draws: Draws | None = None,
) -> int:
    """The member a reset runs.

    ``options["member"]`` if given, else a family's next training draw, else one drawn from
    ``rng`` in ``[lo, hi)``.
    """
    if options and options.get("member") is not None:
        k = options["member"]
        if isinstance(k, bool) or not isinstance(k, int | np.integer) or k < 0:
            raise InputError(f"Track-v0: options['member']: expected an integer >= 0, got {k!r}")
        return int(k)
    if draws is not None:
        return draws.take()
    return int(rng.integers(lo, hi))


class TrackEnv(gym.Env[np.ndarray, np.ndarray]):
    """One robot tracking a scenario's reference (see the module's docstring).

    Args:
        scenario: a bundled scenario's name, a path, or a :class:`~wmr_mj.Scenario`
            (default ``"wet_patch"``; none with ``family``).
        overrides: dotted scenario keys (as ``--set``), e.g. ``{"duration": 4.0}``.
        residual: a registered controller; the action then corrects its torques.
        render_mode: None, ``"rgb_array"`` (camera frames) or ``"human"`` (MuJoCo's viewer).
        members: ``(lo, hi)``: resets without ``options["member"]`` draw a member in
            ``[lo, hi)``; default ``(0, ensemble.members)`` of the scenario.
        family: a family (name or path) instead of a scenario: each reset without
            ``options["member"]`` takes its next training draw (:class:`Draws`), and
            ``options={"member": K}`` runs its draw K.
        position_weight: reward weight of the squared position error, 1/m^2.
        heading_weight: reward weight of the squared heading error, 1/rad^2.
        effort_weight: reward weight of the squared torque fractions.
        camera: ``"chase"``, ``"top"`` or a camera of the model (``rgb_array``).
        width: frame width, px.
        height: frame height, px.
    """

    metadata: dict[str, Any] = {  # noqa: RUF012  (Gymnasium's convention)
        "render_modes": list(RENDER_MODES),
        "render_fps": 30,
    }

    def __init__(
        self,
        scenario: str | Scenario | None = None,
        overrides: Mapping[str, Any] | None = None,
        residual: str | None = None,
        render_mode: str | None = None,
        members: Any = None,
        family: Any = None,
        position_weight: float = 1.0,
        heading_weight: float = 0.1,
        effort_weight: float = 0.001,
        camera: str = "chase",
        width: int = 480,
        height: int = 320,
    ) -> None:
        self.scenario, self.draws = load_source(scenario, overrides, family)
        if family is not None and members is not None:
            raise InputError("Track-v0: members: a family's resets take its training draws")
        s = self.scenario
        mujoco = s.plant.kind == "mujoco"
        self.metadata = {
            "render_modes": list(RENDER_MODES) if mujoco else [],
            "render_fps": max(1, round(1.0 / s.plant.control_dt)),
        }
        if render_mode is not None and render_mode not in self.metadata["render_modes"]:
            raise InputError(
                f"Track-v0: render_mode {render_mode!r}: expected one of "
                f"{self.metadata['render_modes'] or 'none (an ideal-model scenario)'}"
            )
        self.render_mode = render_mode
        self.members = member_range(s, members)
        weights = RewardWeights(float(position_weight), float(heading_weight), float(effort_weight))
        self.fleet = Fleet(
            s, 1, residual, weights, None if self.draws is None else self.draws.scenario
        )
        self.observation_space, self.action_space = spaces_of()
        self._running = False
        self._plant: Any = None
        self._k = 0
        self._camera_args = (camera, width, height)
        self._camera: Any = None
        self._viewer: Any = None
        if render_mode == "rgb_array":
            from ..viz.camera import check_camera

            try:
                check_camera(camera, s, width, height, 30.0)
            except ArgumentError as exc:  # named by the env's parameters (camera, width, height)
                if exc.param == "camera_size":
                    raise InputError(
                        f"Track-v0: width, height {width}, {height}: {exc.detail}"
                    ) from None
                raise InputError(f"Track-v0: {exc}") from None
        if render_mode == "human" and no_display():
            raise InputError(
                "Track-v0: render_mode 'human': no display to open MuJoCo's viewer on "
                "(DISPLAY is not set); render_mode='rgb_array' renders offscreen"
            )

    def reset(
        self, *, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[np.ndarray, dict[str, Any]]:
        """Start an episode: member ``options["member"]``, or one drawn from the seed."""
        super().reset(seed=seed)
        k = reset_member(options, self.np_random, *self.members, self.draws)
        obs, info = self.fleet.start([0], [k])
        self._running = True
        self._plant, self._k = self.fleet.render_target(0), 0
        if self.render_mode == "human":
            self.render()
        return obs[0], {key: v[0].item() for key, v in info.items()}

    def step(self, action: np.ndarray) -> tuple[np.ndarray, float, bool, bool, dict[str, Any]]:
        """One control period under ``action`` (clipped to [-1, 1]; NaN or inf refused)."""
        if not self._running:
            raise InputError("Track-v0: step: the episode has ended (or not begun); call reset()")
        a = actions_of(action, 1)
        obs, reward, term, trunc, info, reasons = self.fleet.step(a)
        out = {key: v[0].item() for key, v in info.items()}
        if 0 in reasons:
            out["reason"] = reasons[0]
        terminated, truncated = bool(term[0]), bool(trunc[0])
        self._running = not (terminated or truncated)
        self._k += 1
        if self.render_mode == "human":
            self.render()
        return obs[0], float(reward[0]), terminated, truncated, out

    def render(self) -> np.ndarray | None:
        """A camera frame (``rgb_array``: (height, width, 3) uint8), or sync the viewer."""
        plant = self._plant
        if self.render_mode is None or plant is None:
            return None
        if self.render_mode == "rgb_array":
            if self._camera is None:
                from ..viz.camera import CameraObserver

                name, width, height = self._camera_args
                f = self.fleet
                t = np.arange(f.periods + 1) * f.dt
                x_r, y_r, *_ = make_reference(self.scenario.reference).table(t)
                margin = 1.0  # m around the reference path
                box = (
                    float(x_r.min()) - margin,
                    float(x_r.max()) + margin,
                    float(y_r.min()) - margin,
                    float(y_r.max()) + margin,
                )
                self._camera = CameraObserver(
                    self.scenario, name, width=width, height=height, video=False, extent=box
                )
            return self._camera.frame(plant.model, plant.data)
        if self._viewer is None:
            from ..viz.viewer import ViewerObserver

            self._viewer = ViewerObserver(self.scenario)
        self._viewer(self._k, plant, {})
        return None

    def close(self) -> None:
        """Free the plant, the renderer and the viewer (safe to call twice)."""
        if self._camera is not None:
            self._camera.close()
            self._camera = None
        if self._viewer is not None:
            self._viewer.close()
            self._viewer = None
        self.fleet.close()
        self._plant = None
        self._running = False
