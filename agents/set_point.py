"""The set-point action interface of the v1 tasks: the policy picks a speed, the truck's
speed-hold controller drives to it (issue 27 item 1).

A set-point policy outputs one number per episode, s in [-1, 1], read as the speed set point

    v_set = v_lo + (s + 1) / 2 (v_hi - v_lo)     (m/s; s clipped to [-1, 1] first)

with the task's range [v_lo, v_hi] (:data:`SET_POINT_RANGES`). The speed-hold controller of the
v1 references (:mod:`agents.oracle`: the requested acceleration a_req = (v_set - v) /
:data:`agents.oracle.HOLD_TIME`, turned into the env's action by its ``action_map.to_action``,
clipped to [-1, 1]) turns it into the env's action, with the speed v read from the observation
(its last entry, ``observation_layout.speed_index``, divided by ``SPEED_SCALE`` = 10 m/s in both
the ``full`` and the ``onboard`` layout): the policy and the controller together are a function
of the observation only (causal, no privileged ``info``). A set point equal to the current speed
gives the action 0, which holds the speed exactly on v1 (docs/model.md §9.1); a constant set
point is the benchmark's "constant speed" reference (:class:`agents.oracle.SpeedProfiles`),
up to the float32 rounding of the observed speed (tests/agents/test_set_point.py).

Why these ranges (m/s; the v1 envs' speed bounds are [2, 25]):

* ``speed-control`` [3, 20]: contains the reference grid and the oracle's knot bounds [6, 18]
  and the initial speeds [8, 16]; the speed limit is 13.9 m/s.
* ``braking`` [2, 16]: the target is 8 m/s at the target line and the initial speeds are
  [18, 24]; the range contains the grid and the oracle's bounds [3, 15]. A set point above
  16 m/s only delays braking (the policy can still ask for the top of the range while it
  brakes); the v1 failure mode "keep the initial speed" (score about -40) is out of reach.

Two ways in:

* training: :func:`set_point_vec_env` wraps an SB3 ``VecEnv`` of a v1 task (below any
  ``VecNormalize``: it reads the raw observation) so that its actions are set points
  (class :class:`SetPointVecEnv`, built on first use: stable-baselines3 is imported then);
* benchmark: :func:`set_point_policy` turns a set-point policy ``policy(obs) -> s (n, 1)`` into
  the action policy ``policy(obs) -> u (n, 1) in [-1, 1]`` the v1 suite scores.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from types import SimpleNamespace
from typing import Any

import gymnasium as gym
import numpy as np

from agents.experts import hold_action
from agents.suite_v1 import TASKS_V1, task_id

__all__ = [
    "SET_POINT_RANGES",
    "SetPointController",
    "SetPointPolicy",
    "action_of_set_point",
    "controller_of_task",
    "set_point_of_action",
    "set_point_policy",
    "set_point_range",
    "set_point_vec_env",
]

#: the set-point range (m/s) of each v1 task (see the module docstring)
SET_POINT_RANGES: dict[str, tuple[float, float]] = {
    "speed-control": (3.0, 20.0),
    "braking": (2.0, 16.0),
}

_WRAPPER: type | None = None


def _task_name(task: str) -> str:
    """The short name of a v1 task name or id (ValueError naming the allowed ones)."""
    env_id = task_id(task)
    return next(name for name, i in TASKS_V1.items() if i == env_id)


def set_point_range(task: str, bounds: tuple[float, float] | None = None) -> tuple[float, float]:
    """The set-point range (m/s) of a v1 task: ``bounds`` if given, else :data:`SET_POINT_RANGES`.

    Raises ValueError where the task is not a v1 task or ``bounds`` is not 0 < low < high.
    """
    lo, hi = SET_POINT_RANGES[_task_name(task)] if bounds is None else bounds
    lo, hi = float(lo), float(hi)
    if not (np.isfinite(lo) and np.isfinite(hi) and 0.0 < lo < hi):
        raise ValueError(
            f"bounds = {bounds!r} is not allowed: must be (low, high) speeds in m/s, 0 < low < high"
        )
    return lo, hi


def set_point_of_action(action: Any, bounds: tuple[float, float]) -> np.ndarray:
    """The set points (m/s) of set-point actions in [-1, 1] (clipped), linear onto ``bounds``."""
    lo, hi = bounds
    s = np.clip(np.asarray(action, dtype=float), -1.0, 1.0)
    return lo + 0.5 * (s + 1.0) * (hi - lo)


def action_of_set_point(speed: Any, bounds: tuple[float, float]) -> np.ndarray:
    """The set-point actions in [-1, 1] of set points (m/s) within ``bounds`` (the inverse of
    :func:`set_point_of_action`); ValueError for a set point outside ``bounds``."""
    lo, hi = bounds
    v = np.asarray(speed, dtype=float)
    if np.any(v < lo) or np.any(v > hi) or not np.all(np.isfinite(v)):
        raise ValueError(
            f"speed = {speed!r} is not allowed: set points must be in [{lo}, {hi}] m/s"
        )
    return 2.0 * (v - lo) / (hi - lo) - 1.0


class SetPointController:
    """Set-point actions and observations -> env actions, for one v1 env's layout and actions.

    Parameters
    ----------
    action_map : vbi_env.envs.actions.ActionMap
        The env's action map (``env.action_map``).
    speed_index : int
        Index of the speed in an observation row (``observation_layout.speed_index``).
    speed_scale : float
        Its divisor (m/s): speed = obs[:, speed_index] * speed_scale.
    bounds : (float, float)
        The set-point range (m/s).
    """

    def __init__(
        self, action_map: Any, speed_index: int, speed_scale: float, bounds: tuple[float, float]
    ):
        self.action_map = action_map
        self.speed_index = int(speed_index)
        self.speed_scale = float(speed_scale)
        self.bounds = (float(bounds[0]), float(bounds[1]))

    @classmethod
    def of_env(cls, env: Any, bounds: tuple[float, float]) -> SetPointController:
        """The controller of an env (single or vector) exposing ``action_map`` and
        ``observation_layout``."""
        layout = env.observation_layout
        i = layout.speed_index
        if layout.names[i] != "speed":
            raise ValueError(
                f"observation entry {i} is {layout.names[i]!r}: the set-point controller needs "
                "the speed as the last observation entry (a v1 layout)"
            )
        return cls(env.action_map, i, layout.scale[i], bounds)

    def speed(self, obs: np.ndarray) -> np.ndarray:
        """The speeds (m/s) in an observation batch (n, n_obs)."""
        return np.asarray(obs, dtype=float)[:, self.speed_index] * self.speed_scale

    def __call__(self, set_point_actions: Any, obs: np.ndarray) -> np.ndarray:
        """The env actions (n, 1) float32 in [-1, 1] of set-point actions (n, 1) or (n,)."""
        obs = np.asarray(obs)
        s = np.asarray(set_point_actions, dtype=float)
        n = obs.shape[0]
        if s.shape not in ((n, 1), (n,)):
            raise ValueError(
                f"set-point actions of shape {s.shape} for observations of shape {obs.shape} "
                f"are not allowed: must be ({n}, 1)"
            )
        v_set = set_point_of_action(s.reshape(n), self.bounds)
        return (
            hold_action(v_set, self.speed(obs), self.action_map).reshape(-1, 1).astype(np.float32)
        )


def controller_of_task(
    task: str,
    observation: str,
    config: Mapping[str, Any] | None,
    bounds: tuple[float, float] | None,
) -> SetPointController:
    """The set-point controller of a v1 task's episodes in an observation mode (built from a
    one-episode vector env of the task with ``config``); ``bounds`` as :func:`set_point_range`."""
    cfg = {**dict(config or {}), "observation": observation}
    env = gym.make_vec(task_id(task), num_envs=1, vectorization_mode="vector_entry_point", **cfg)
    try:
        return SetPointController.of_env(env, set_point_range(task, bounds))
    finally:
        env.close()


def _check_hold(hold: Any) -> int:
    if isinstance(hold, bool) or not isinstance(hold, int | np.integer) or hold < 1:
        raise ValueError(f"hold = {hold!r} is not allowed: must be an integer >= 1 (decisions)")
    return int(hold)


class SetPointPolicy:
    """An action policy ``policy(obs) -> u (n, 1)`` from a set-point policy and a controller
    (:func:`set_point_policy`); forwards ``record`` of the set-point policy.

    The set-point policy is asked every ``hold`` calls (decisions), the controller acts on
    every call: ``reset(n)`` (which :func:`agents.rollout_v1.run_batch` calls after each batch
    reset; it forwards the set-point policy's own ``reset``) starts a new block, as does a
    batch of another size.
    """

    def __init__(
        self,
        policy: Callable[[np.ndarray], Any],
        controller: SetPointController,
        hold: int = 1,
    ):
        self.set_point_policy = policy
        self.controller = controller
        self.hold = _check_hold(hold)
        self.record = getattr(policy, "record", {})
        self._calls = 0
        self._held: np.ndarray | None = None

    def reset(self, n: int) -> None:
        """Start new episodes (of ``n`` rows): the next call asks the set-point policy."""
        self._calls, self._held = 0, None
        if callable(getattr(self.set_point_policy, "reset", None)):
            self.set_point_policy.reset(n)

    def __call__(self, obs: np.ndarray) -> np.ndarray:
        n = np.asarray(obs).shape[0]
        if self._held is None or self._held.shape[0] != n or self._calls % self.hold == 0:
            self._held = np.asarray(self.set_point_policy(obs), dtype=float).reshape(n, -1)
            self._calls = 0
        self._calls += 1
        return self.controller(self._held, obs)


def set_point_policy(
    policy: Callable[[np.ndarray], Any],
    task: str,
    observation: str = "full",
    *,
    config: Mapping[str, Any] | None = None,
    bounds: tuple[float, float] | None = None,
    hold: int = 1,
) -> SetPointPolicy:
    """The action policy of a set-point policy, for the v1 suite.

    Parameters
    ----------
    policy : callable
        ``policy(obs (n, n_obs) float32) -> set-point actions (n, 1) in [-1, 1]``.
    task : str
        A v1 task name or id (its action map and set-point range).
    observation : str
        The observation mode the policy sees (``full``, ``onboard``): where the speed is.
    config : mapping, optional
        Other env config keys of the episodes (e.g. the actuator's accelerations).
    bounds : (float, float), optional
        The set-point range (m/s); default :data:`SET_POINT_RANGES` of the task.
    hold : int
        Decisions per set point (the policy is asked every ``hold`` decisions).

    Returns
    -------
    SetPointPolicy
        ``policy(obs) -> actions (n, 1) float32 in [-1, 1]``.
    """
    return SetPointPolicy(policy, controller_of_task(task, observation, config, bounds), hold)


def _wrapper_class() -> type:
    global _WRAPPER
    if _WRAPPER is not None:
        return _WRAPPER
    from stable_baselines3.common.vec_env import VecEnvWrapper

    class SetPointVecEnv(VecEnvWrapper):
        """An SB3 ``VecEnv`` whose actions are set points (see :mod:`agents.set_point`).

        Wraps a ``VecEnv`` of a v1 task that returns raw observations (below ``VecNormalize``);
        the action space stays Box([-1, 1]^1). One step of this env holds the set points for
        ``hold`` decisions of the inner env, the controller acting on each decision's
        observation (the first: the last observation returned); its reward is the sum of
        theirs. A sub-env whose episode ends within the block returns ``done`` with that
        episode's reward, ``info`` and ``terminal_observation``; the next episode (autoreset)
        gets the action 0 (hold its initial speed) for the rest of the block, its rewards
        not counted, and its observation after the block is returned as its first.
        """

        def __init__(self, venv: Any, controller: SetPointController, hold: int = 1):
            super().__init__(venv)
            self.controller = controller
            self.hold = _check_hold(hold)
            self._obs: np.ndarray | None = None
            self._set_points: np.ndarray | None = None

        def reset(self) -> np.ndarray:
            self._obs = self.venv.reset()
            return self._obs

        def step_async(self, actions: np.ndarray) -> None:
            if self._obs is None:
                raise RuntimeError("SetPointVecEnv.step_async before reset")
            self._set_points = np.asarray(actions)
            self.venv.step_async(self.controller(actions, self._obs))

        def step_wait(self):
            n = self.num_envs
            total = np.zeros(n, dtype=np.float32)
            ended = np.zeros(n, dtype=bool)
            out: list[dict[str, Any]] = [{} for _ in range(n)]
            obs = self._obs
            for j in range(self.hold):
                if j:
                    u = self.controller(self._set_points, obs)
                    u[ended] = 0.0
                    self.venv.step_async(u)
                obs, reward, done, infos = self.venv.step_wait()
                live = ~ended
                total[live] += reward[live]
                for i in np.flatnonzero(live):
                    out[i] = infos[i]
                ended |= done & live
            self._obs = obs
            return obs, total, ended, out

    SetPointVecEnv.__module__ = __name__
    SetPointVecEnv.__qualname__ = "SetPointVecEnv"
    _WRAPPER = SetPointVecEnv
    return _WRAPPER


def set_point_vec_env(
    venv: Any, task: str, *, bounds: tuple[float, float] | None = None, hold: int = 1
) -> Any:
    """Wrap an SB3 ``VecEnv`` of a v1 task (raw observations) so its actions are set points.

    ``venv`` is e.g. :func:`vbi_env.envs.sb3.make_sb3_vec_env` of the task (with or without
    ``VecMonitor``); the action map and the observation layout are read from its vector env.
    ``bounds``: the set-point range (m/s), default :data:`SET_POINT_RANGES` of the task;
    ``hold``: decisions per set point (:class:`SetPointVecEnv`).
    """
    action_map = venv.get_attr("action_map", 0)[0]
    layout = venv.get_attr("observation_layout", 0)[0]

    env = SimpleNamespace(action_map=action_map, observation_layout=layout)
    controller = SetPointController.of_env(env, set_point_range(task, bounds))
    return _wrapper_class()(venv, controller, hold)


def __getattr__(name: str) -> Any:
    if name == "SetPointVecEnv":
        return _wrapper_class()
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
