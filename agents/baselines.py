"""Baseline speed-control policies: constant speed, rule-based, constant deceleration.

Policy API
----------
Every policy is a callable ``policy(obs) -> action`` over the observation of a ``vbi_env`` id:

- ``obs`` of shape ``(n_obs,)`` (one env) gives an action of shape ``(1,)``; ``obs`` of shape
  ``(B, n_obs)`` (a vector env) gives ``(B, 1)`` (float32, in [-1, 1]). For
  ``vbi/Crossing-v0`` (fixed speed, ``Discrete(1)``) the action is the no-op 0 (shape ``()``
  or ``(B,)``, int64).
- Policies read only the last two observation entries, the front-axle position (divided by
  the deck length L, 0 at the deck entrance) and the speed (divided by 10 m/s), and are
  stateless: the same observation always gives the same action, whatever came before, so one
  policy object serves any number of envs and episodes.
- A policy is bound to a :class:`TaskSpec`, the numbers of the env it drives (deck length,
  decision interval, action mapping, speed limit, braking target, ...), read from the env or
  its id and config: ``ConstantSpeed(TaskSpec.from_env("vbi/Braking-v0"), 8.0)``.

Each baseline first chooses a desired longitudinal acceleration a (m/s^2, the method
:meth:`Policy.acceleration`) and then maps it onto the env's action:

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

import vbi_env  # noqa: F401  (registers the env ids)
from vbi_env.envs.base import SPEED_SCALE

__all__ = [
    "ConstantDeceleration",
    "ConstantSpeed",
    "Policy",
    "RuleBased",
    "TaskSpec",
]

#: control kind of each env id
_CONTROL = {
    "vbi/Crossing-v0": "none",
    "vbi/SpeedControl-v0": "acceleration",
    "vbi/Braking-v0": "braking",
}


@dataclass(frozen=True)
class TaskSpec:
    """The numbers of an env that a policy needs (SI units).

    ``control`` is ``"acceleration"`` (SpeedControl-v0: u -> a in [-max_deceleration,
    max_acceleration]), ``"braking"`` (Braking-v0: u -> effort (u + 1) / 2 -> a = -effort x
    max_deceleration) or ``"none"`` (Crossing-v0: the no-op action 0).
    """

    env_id: str
    control: str
    decision_interval: float  # s
    deck_length: float  # m, L; also the position scale of the observation
    vehicle_length: float  # m, front to rear axle
    start_position: float  # m, front axle at reset (-approach length)
    exit_position: float  # m, front axle when the last axle leaves the deck (L + truck length)
    min_speed: float  # m/s
    max_speed: float  # m/s (inf for Braking-v0)
    max_acceleration: float  # m/s^2 (0 for Braking-v0 and Crossing-v0)
    max_deceleration: float  # m/s^2, positive (0 for Crossing-v0)
    speed_limit: float | None = None  # m/s, SpeedControl-v0
    target_speed: float | None = None  # m/s, Braking-v0
    target_position: float | None = None  # m from the deck entrance, Braking-v0
    speed_scale: float = SPEED_SCALE  # m/s, divisor of the speed observation

    @classmethod
    def from_env(cls, env: Any, config: Mapping[str, Any] | None = None) -> TaskSpec:
        """The spec of an env id (with its ``config`` keys) or of an env object.

        ``env``: an id such as ``"vbi/SpeedControl-v0"``, a ``gymnasium`` env or vector env of
        ``vbi_env`` (wrappers are looked through), an SB3 VecEnv from
        :func:`vbi_env.envs.sb3.make_sb3_vec_env` (also under ``VecNormalize``), or a
        :class:`TaskSpec` (returned as is).
        """
        if isinstance(env, TaskSpec):
            return env
        if isinstance(env, str):
            if env not in _CONTROL:
                raise ValueError(
                    f"env id {env!r} is not a vbi_env id: valid ids are {', '.join(_CONTROL)}"
                )
            made = gym.make(env, **dict(config or {}))
            try:
                return cls.from_task(made.unwrapped.task)
            finally:
                made.close()
        if config:
            raise ValueError("config is only used with an env id, not with an env object")
        return cls.from_task(_find_task(env))

    @classmethod
    def from_task(cls, task: Any) -> TaskSpec:
        """The spec of a :class:`vbi_env.envs.base.BatchedTask`."""
        c = task.config
        env_id = c.env_id
        control = _CONTROL[env_id]
        kw: dict[str, Any] = {}
        if control == "acceleration":
            kw = {
                "min_speed": c.min_speed,
                "max_speed": c.max_speed,
                "max_acceleration": c.max_acceleration,
                "max_deceleration": c.max_deceleration,
                "speed_limit": c.speed_limit,
            }
        elif control == "braking":
            kw = {
                "min_speed": c.min_speed,
                "max_speed": math.inf,
                "max_acceleration": 0.0,
                "max_deceleration": c.max_deceleration,
                "target_speed": c.target_speed,
                "target_position": task.target_position,
            }
        else:
            kw = {
                "min_speed": c.speed,
                "max_speed": c.speed,
                "max_acceleration": 0.0,
                "max_deceleration": 0.0,
            }
        return cls(
            env_id=env_id,
            control=control,
            decision_interval=float(c.decision_interval),
            deck_length=float(task.deck_length),
            vehicle_length=float(task.exit_position - task.deck_length),
            start_position=float(task.start_position),
            exit_position=float(task.exit_position),
            **kw,
        )

    # ------------------------------------------------------------------ observation
    def position(self, obs: np.ndarray) -> np.ndarray:
        """Front-axle position (m, 0 at the deck entrance) from observations (..., n_obs)."""
        return np.asarray(obs, dtype=np.float64)[..., -2] * self.deck_length

    def speed(self, obs: np.ndarray) -> np.ndarray:
        """Speed (m/s) from observations (..., n_obs)."""
        return np.asarray(obs, dtype=np.float64)[..., -1] * self.speed_scale

    # ------------------------------------------------------------------ action
    def action_from_acceleration(self, accel: np.ndarray) -> np.ndarray:
        """Env action values (same shape as ``accel``) for desired accelerations (m/s^2)."""
        a = np.asarray(accel, dtype=np.float64)
        if self.control == "acceleration":
            lo, hi = -self.max_deceleration, self.max_acceleration
            u = -1.0 + 2.0 * (a - lo) / (hi - lo)
        elif self.control == "braking":
            effort = np.clip(-a / self.max_deceleration, 0.0, 1.0)
            u = 2.0 * effort - 1.0
        else:
            return np.zeros(a.shape, dtype=np.int64)
        return np.clip(u, -1.0, 1.0).astype(np.float32)


def _find_task(env: Any) -> Any:
    """The BatchedTask behind a gymnasium env, vector env, wrapper or SB3 VecEnv."""
    seen = 0
    obj = env
    while obj is not None and seen < 32:
        seen += 1
        task = getattr(obj, "__dict__", {}).get("task")
        if task is not None and hasattr(task, "config"):
            return task
        for attr in ("vector_env", "venv", "env"):
            inner = getattr(obj, "__dict__", {}).get(attr)
            if inner is not None:
                obj = inner
                break
        else:
            unwrapped = getattr(obj, "unwrapped", None)
            obj = unwrapped if unwrapped is not None and unwrapped is not obj else None
    raise ValueError(
        f"env {env!r} is not a vbi_env environment (no task found); pass a vbi_env env, "
        "vector env, SB3 VecEnv or an env id"
    )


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
        if self.spec.control == "none":
            return np.zeros((), dtype=np.int64) if single else np.zeros(len(batch), np.int64)
        a = self.acceleration(self.spec.position(batch), self.spec.speed(batch))
        action = self.spec.action_from_acceleration(a).reshape(-1, 1)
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
        if s.control != "none" and not s.min_speed <= speed <= s.max_speed:
            raise ValueError(
                f"speed = {speed:g} m/s is not allowed for {s.env_id}: must lie within "
                f"[min_speed, max_speed] = [{s.min_speed:g}, {s.max_speed:g}] m/s"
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
            deceleration = s.max_deceleration if deceleration is None else deceleration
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
