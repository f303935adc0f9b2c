"""Speed-control policies: the policy API, the task numbers a policy needs, the baselines.

Policy API
----------
Every policy is a callable ``policy(obs) -> action`` over the observation of a ``vbi_env`` id:

- ``obs`` of shape ``(n_obs,)`` (one env) gives an action of shape ``(1,)``; ``obs`` of shape
  ``(B, n_obs)`` (a vector env) gives ``(B, 1)`` (float32, in [-1, 1]). For
  ``vbi/Crossing-v0`` (fixed speed, ``Discrete(1)``) the action is the no-op 0 (shape ``()``
  or ``(B,)``, int64).
- The baselines read only the front-axle position (m, 0 at the deck entrance) and the speed
  (m/s), through the env's :class:`~vbi_env.envs.ObservationLayout`, and are stateless: the
  same observation always gives the same action, whatever came before, so one policy object
  serves any number of envs and episodes.
- A policy is bound to a :class:`TaskSpec`, what the env it drives publishes (its action map,
  observation layout, crossing geometry, decision interval, speed limit, braking target),
  read from the env or its id and config: ``ConstantSpeed(TaskSpec.from_env("vbi/Braking-v0"),
  8.0)``.

Each baseline first chooses a desired longitudinal acceleration a (m/s^2, the method
:meth:`Policy.acceleration`) and then turns it into the env's action with the env's own
:meth:`ActionMap.to_action <vbi_env.envs.ActionMap.to_action>` (docs/model.md §9):

- ``vbi/SpeedControl-v0``: u = -1 + 2 (a + a_dec) / (a_acc + a_dec) (the inverse of the env's
  linear map onto [-a_dec, a_acc] = [-3, 1.5] m/s^2), clipped to [-1, 1];
- ``vbi/Braking-v0``: braking effort e = clip(-a / a_dec, 0, 1) (a_dec = 5 m/s^2), u = 2 e - 1:
  the env cannot accelerate, so a positive a means "release the brake" (coast).

Speed set points are tracked dead-beat: a = (v_set - v) / dt_d with dt_d the decision interval,
clipped by the action range, so the speed lands exactly on the set point at the end of the
step that can reach it (the env integrates a constant acceleration over each step) and is held
there with a = 0 afterwards.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

import gymnasium as gym
import numpy as np

from vbi_env.envs import V0_IDS, ActionMap, CrossingGeometry, ObservationLayout

__all__ = [
    "ConstantDeceleration",
    "ConstantSpeed",
    "Policy",
    "RuleBased",
    "TaskSpec",
]


@dataclass(frozen=True)
class TaskSpec:
    """What a policy needs to know of the env it drives, as the env publishes it (SI units).

    Parameters
    ----------
    env_id : str
        The env id, e.g. ``"vbi/Braking-v0"``.
    action_map : vbi_env.envs.ActionMap
        Action <-> requested acceleration (m/s^2) and the speed bounds (m/s).
    observation_layout : vbi_env.envs.ObservationLayout
        Where the position and the speed sit in an observation, and their scales.
    geometry : vbi_env.envs.CrossingGeometry
        Deck length, start, exit and target positions of the front axle (m).
    decision_interval : float
        Time between two actions (s).
    speed_limit : float or None
        Speed limit (m/s; ``vbi/SpeedControl-v0``), else None.
    target_speed : float or None
        Speed to be reached at ``geometry.target_position`` (m/s; ``vbi/Braking-v0``), else None.
    """

    env_id: str
    action_map: ActionMap
    observation_layout: ObservationLayout
    geometry: CrossingGeometry
    decision_interval: float
    speed_limit: float | None = None
    target_speed: float | None = None

    @property
    def control(self) -> str:
        """``"acceleration"``, ``"braking"`` or ``"none"``: what the action commands."""
        return self.action_map.control

    @property
    def deck_length(self) -> float:
        """Deck length L (m)."""
        return self.geometry.deck_length

    @property
    def target_position(self) -> float | None:
        """Front-axle position of the braking target (m from the deck entrance), else None."""
        return self.geometry.target_position

    @classmethod
    def from_env(cls, env: Any, config: Mapping[str, Any] | None = None) -> TaskSpec:
        """The spec of an env id (with its ``config`` keys) or of an env object.

        Parameters
        ----------
        env : str, env object or TaskSpec
            An id such as ``"vbi/SpeedControl-v0"``; a ``gymnasium`` env of ``vbi_env`` (also
            wrapped); its native vector env (also wrapped); an SB3 VecEnv from
            :func:`vbi_env.envs.sb3.make_sb3_vec_env` (also under ``VecNormalize``); or a
            :class:`TaskSpec` (returned as is).
        config : mapping, optional
            Env config keys; only with an env id.

        Returns
        -------
        TaskSpec
            What the env publishes: ``action_map``, ``observation_layout``, ``geometry`` and
            ``config``.
        """
        if isinstance(env, TaskSpec):
            return env
        if isinstance(env, str):
            if env not in V0_IDS:
                raise ValueError(
                    f"env id {env!r} is not a vbi_env id: valid ids are {', '.join(V0_IDS)}"
                )
            made = gym.make(env, **dict(config or {}))
            try:
                return cls.from_env(made)
            finally:
                made.close()
        if config:
            raise ValueError("config is only used with an env id, not with an env object")
        try:
            read = _attribute_reader(env)
            c = read("config")
            return cls(
                env_id=c.env_id,
                action_map=read("action_map"),
                observation_layout=read("observation_layout"),
                geometry=read("geometry"),
                decision_interval=float(c.decision_interval),
                speed_limit=getattr(c, "speed_limit", None),
                target_speed=getattr(c, "target_speed", None),
            )
        except AttributeError:
            raise ValueError(
                f"env {env!r} is not a vbi_env environment (it has no action_map, "
                "observation_layout, geometry and config); pass a vbi_env env, vector env, "
                "SB3 VecEnv or an env id"
            ) from None


def _attribute_reader(env: Any) -> Any:
    """``read(name)``: an attribute that a single, vector or SB3 vector env publishes."""
    if isinstance(env, gym.Env):  # a single env, through its wrappers
        return env.get_wrapper_attr
    if isinstance(env, gym.vector.VectorEnv):  # the native vector env, under gymnasium wrappers
        return lambda name: getattr(env.unwrapped, name)
    get_attr = getattr(env, "get_attr", None)  # an SB3 VecEnv (the same value for every env)
    if callable(get_attr):
        return lambda name: get_attr(name)[0]
    raise AttributeError("get_attr")


class Policy:
    """Base of the baselines: ``policy(obs) -> action`` from a desired acceleration.

    Subclasses implement :meth:`acceleration` (m/s^2) from the front-axle position x (m) and
    the speed v (m/s), both arrays of shape (B,).
    """

    #: registry name (set by :func:`agents.registry.make_policy`)
    name: str = "policy"

    def __init__(self, spec: TaskSpec | Any):
        self.spec = TaskSpec.from_env(spec)

    def acceleration(self, x: np.ndarray, v: np.ndarray) -> np.ndarray:
        """Desired longitudinal acceleration (m/s^2, > 0 speeds up), shape (B,)."""
        raise NotImplementedError

    def __call__(self, obs: Any) -> np.ndarray:
        obs = np.asarray(obs)
        if obs.ndim not in (1, 2) or obs.shape[-1] < 2:
            raise ValueError(
                f"observation of shape {obs.shape} is not allowed: must be (n_obs,) or "
                "(B, n_obs) with the position and speed as the last two entries"
            )
        single = obs.ndim == 1
        batch = obs.reshape(1, -1) if single else obs
        spec = self.spec
        if spec.control == "none":
            return np.zeros((), dtype=np.int64) if single else np.zeros(len(batch), np.int64)
        layout = spec.observation_layout
        if batch.shape[-1] != layout.size:
            raise ValueError(
                f"observation of {batch.shape[-1]} entries is not allowed: {spec.env_id} with "
                f"this policy's config has {layout.size}-entry observations"
            )
        a = self.acceleration(layout.position(batch), layout.speed(batch))
        action = spec.action_map.to_action(a).reshape(-1, 1)
        return action[0] if single else action

    def reset(self) -> None:
        """No-op: the baselines are stateless (kept for callers that reset policies)."""

    def _track(self, v_set: np.ndarray, v: np.ndarray) -> np.ndarray:
        """Dead-beat acceleration (m/s^2) that brings v to v_set in one decision interval."""
        return (v_set - v) / self.spec.decision_interval

    def __repr__(self) -> str:
        return f"<{type(self).__name__} {self.name!r} on {self.spec.env_id}>"


class ConstantSpeed(Policy):
    """Drive to ``speed`` (m/s) as fast as the action range allows, then hold it.

    SpeedControl-v0: full acceleration (1.5 m/s^2) or full braking (3 m/s^2) until the set
    point is reached (dead-beat on the last step), then a = 0 (u = 1/3, coasting).
    Braking-v0: the env can only brake, so the truck brakes at full effort (5 m/s^2) from its
    arrival speed down to the set point and then coasts (effort 0), which holds it; a set point
    above the arrival speed means coasting throughout. Crossing-v0: the no-op.
    """

    def __init__(self, spec: TaskSpec | Any, speed: float):
        super().__init__(spec)
        s = self.spec
        speed = float(speed)
        if not (math.isfinite(speed) and speed > 0):
            raise ValueError(f"speed = {speed!r} m/s is not allowed: must be a positive number")
        lo, hi = s.action_map.min_speed, s.action_map.max_speed
        if s.control != "none" and not lo <= speed <= hi:
            raise ValueError(
                f"speed = {speed:g} m/s is not allowed for {s.env_id}: must lie within "
                f"[min_speed, max_speed] = [{lo:g}, {hi:g}] m/s"
            )
        self.set_speed = speed

    def acceleration(self, x, v):
        return self._track(np.full_like(v, self.set_speed), v)


class RuleBased(Policy):
    """Slow to ``bridge_speed`` before the bridge, hold it on the deck, resume after.

    The desired speed at front-axle position x (m) is

    - before the deck: min(``cruise_speed``, sqrt(v_b^2 + 2 a_b (x_b - x))), the cruise speed
      until the braking curve of deceleration a_b = ``deceleration`` (m/s^2) that ends at
      v_b = ``bridge_speed`` at x_b = -``margin`` (m, just before the entrance);
    - on the deck (x_b <= x < ``resume_position``): v_b;
    - from ``resume_position`` (m; default L, the front axle leaving the deck): the cruise speed.

    The speed follows the desired speed of the position one decision interval ahead,
    dead-beat within the action range. Defaults, SpeedControl-v0: v_b = 10 m/s (the paper's
    speed), cruise = the speed limit (13.89 m/s), a_b = 1 m/s^2. Braking-v0 (which cannot
    accelerate): v_b = the target speed (8 m/s), cruise = infinite (coast at the arrival speed
    until the braking curve), a_b = the full 5 m/s^2, i.e. brake as late as possible to be at
    v_b on entering the deck (fast arrivals cannot make it and keep braking on the deck), and
    resuming means coasting. Crossing-v0: the no-op.
    """

    def __init__(
        self,
        spec: TaskSpec | Any,
        bridge_speed: float | None = None,
        cruise_speed: float | None = None,
        deceleration: float | None = None,
        resume_position: float | None = None,
        margin: float = 1.0,
    ):
        super().__init__(spec)
        s = self.spec
        if s.control == "braking":
            bridge_speed = s.target_speed if bridge_speed is None else bridge_speed
            cruise_speed = math.inf if cruise_speed is None else cruise_speed
            deceleration = s.action_map.max_deceleration if deceleration is None else deceleration
        else:
            bridge_speed = 10.0 if bridge_speed is None else bridge_speed
            cruise_speed = (s.speed_limit or bridge_speed) if cruise_speed is None else cruise_speed
            deceleration = 1.0 if deceleration is None else deceleration
        for key, value in (
            ("bridge_speed", bridge_speed),
            ("cruise_speed", cruise_speed),
            ("deceleration", deceleration),
        ):
            if not float(value) > 0:
                raise ValueError(f"{key} = {value!r} is not allowed: must be > 0")
        self.bridge_speed = float(bridge_speed)
        self.cruise_speed = float(cruise_speed)
        self.deceleration = float(deceleration)
        self.resume_position = float(s.deck_length if resume_position is None else resume_position)
        self.margin = float(margin)

    def desired_speed(self, x: np.ndarray) -> np.ndarray:
        """Desired speed (m/s) at front-axle positions x (m)."""
        x = np.asarray(x, dtype=np.float64)
        xb = -self.margin
        vb = self.bridge_speed
        curve = np.sqrt(vb * vb + 2.0 * self.deceleration * np.maximum(xb - x, 0.0))
        before = np.minimum(self.cruise_speed, curve)
        return np.where(x < xb, before, np.where(x < self.resume_position, vb, self.cruise_speed))

    def acceleration(self, x, v):
        ahead = x + v * self.spec.decision_interval
        v_des = self.desired_speed(ahead)
        if self.spec.control == "braking":
            v_des = np.minimum(v_des, v)  # never asks to speed up: coast instead
        return self._track(np.where(np.isfinite(v_des), v_des, v), v)


class ConstantDeceleration(Policy):
    """Brake uniformly so as to reach ``target_speed`` at ``target_position``, then hold.

    At every step the deceleration that takes the speed v (m/s) at x (m) to v_t at the aim
    point x_t - ``margin`` is a = (v^2 - v_t^2) / (2 (x_t - margin - x)); under it the speed
    profile is one uniform deceleration (the env integrates the kinematics exactly, so the
    recomputed a stays the same). The step that passes the aim point ends slightly below v_t;
    once v <= v_t the policy holds v_t (coasts on Braking-v0); past the aim point with
    v > v_t it brakes at full effort. Defaults: Braking-v0's ``target_speed``
    (8 m/s) and ``target_position`` (the deck end, 46.1 m), margin 0.5 m; SpeedControl-v0
    (no target): 10 m/s at the deck entrance, then hold (the paper's speed over the deck).
    Crossing-v0: the no-op.
    """

    def __init__(
        self,
        spec: TaskSpec | Any,
        target_speed: float | None = None,
        target_position: float | None = None,
        margin: float = 0.5,
    ):
        super().__init__(spec)
        s = self.spec
        if target_speed is None:
            target_speed = s.target_speed if s.target_speed is not None else 10.0
        if target_position is None:
            target_position = s.target_position if s.target_position is not None else 0.0
        if not float(target_speed) > 0:
            raise ValueError(f"target_speed = {target_speed!r} m/s is not allowed: must be > 0")
        self.target_speed = float(target_speed)
        self.target_position = float(target_position)
        self.margin = float(margin)

    def acceleration(self, x, v):
        vt = self.target_speed
        dist = self.target_position - self.margin - x
        need = np.divide(
            v * v - vt * vt, 2.0 * dist, out=np.full_like(v, np.inf), where=dist > 1e-9
        )
        # once v <= v_t: hold v_t (dead-beat; may mean speeding up again on SpeedControl-v0)
        hold = self._track(np.full_like(v, vt), v)
        return np.where(v > vt, -need, hold)
