"""The envs' actions: what an action means as a longitudinal acceleration, and its checks.

Every env id has one :class:`ActionMap` (``env.action_map`` on the single env and the native
vector env, ``venv.get_attr("action_map")[0]`` through the SB3 adapter). It maps the action u
of the env onto the requested acceleration a (m/s², > 0 speeds up) and back, so a policy that
decides in accelerations needs no knowledge of the env's internals (docs/model.md §9):

- ``"acceleration"`` (``vbi/SpeedControl-v0``): ``Box(-1, 1, (1,))``,
  a = -a_dec + (u + 1) / 2 (a_acc + a_dec), a_dec = ``max_deceleration``,
  a_acc = ``max_acceleration``;
- ``"braking"`` (``vbi/Braking-v0``): ``Box(-1, 1, (1,))``, braking effort e = (u + 1) / 2 in
  [0, 1], a = -e a_dec (u = -1 coasts, u = +1 brakes fully);
- ``"actuator"`` (the v1 ids): ``Box(-1, 1, (1,))``, a = u a_acc for u >= 0 and a = u a_dec
  for u < 0: u = 0 requests no acceleration (the actuator holds the speed), u = +1 the full
  drive, u = -1 the full brake; the truck's actuator (docs/model.md §6) turns the request into
  the achieved acceleration;
- ``"none"`` (``vbi/Crossing-v0``): ``Discrete(1)``, the only action 0 is a no-op.

The env then reduces the requested acceleration so that the speed stays within
[``min_speed``, ``max_speed``] over the decision interval (:meth:`ActionMap.limit_to_speeds`).

>>> import gymnasium as gym, vbi_env
>>> env = gym.make("vbi/SpeedControl-v0").unwrapped
>>> round(float(env.action_map.to_acceleration(env.action_map.to_action(0.0))[()]), 6)  # coast
0.0
>>> float(gym.make("vbi/SpeedControl-v1").unwrapped.action_map.to_acceleration(0.0))  # v1: u = 0
0.0
"""

from __future__ import annotations

import dataclasses
import math
from typing import Any

import numpy as np
from gymnasium import spaces

__all__ = [
    "CONTROL_KINDS",
    "ActionMap",
    "parse_box",
    "parse_discrete",
]

#: The kinds of control an env id offers.
CONTROL_KINDS: tuple[str, ...] = ("none", "acceleration", "braking", "actuator")


@dataclasses.dataclass(frozen=True)
class ActionMap:
    """Action u of an env <-> requested longitudinal acceleration a (m/s²).

    Parameters
    ----------
    control : str
        ``"none"``, ``"acceleration"`` or ``"braking"`` (see the module docstring).
    max_acceleration : float
        Acceleration at u = +1 (m/s², >= 0); 0 for ``"braking"`` and ``"none"``.
    max_deceleration : float
        Deceleration at full braking (m/s², >= 0, a positive number); 0 for ``"none"``.
    min_speed, max_speed : float
        The speed range the env keeps the truck in (m/s); ``max_speed`` is inf where the env
        has no upper bound (``"braking"``); both are the fixed speed for ``"none"``.
    """

    control: str
    max_acceleration: float
    max_deceleration: float
    min_speed: float
    max_speed: float

    def __post_init__(self) -> None:
        """Refuse an unknown control kind."""
        if self.control not in CONTROL_KINDS:
            raise ValueError(
                f"control = {self.control!r} is not allowed: must be one of "
                f"{', '.join(map(repr, CONTROL_KINDS))}"
            )

    @classmethod
    def of_config(cls, control: str, config: Any) -> ActionMap:
        """Build the map of an env id's control kind, with the bounds of its ``config``.

        ``"acceleration"``: ``max_acceleration``, ``max_deceleration``, ``min_speed``,
        ``max_speed``; ``"braking"``: ``max_deceleration``, ``min_speed`` (no acceleration, no
        upper speed); ``"none"``: the fixed ``speed``.
        """
        if control in ("acceleration", "actuator"):
            c = config
            return cls(control, c.max_acceleration, c.max_deceleration, c.min_speed, c.max_speed)
        if control == "braking":
            return cls(control, 0.0, config.max_deceleration, config.min_speed, math.inf)
        speed = float(config.speed)
        return cls(control, 0.0, 0.0, speed, speed)

    # ------------------------------------------------------------------ properties
    @property
    def controlled(self) -> bool:
        """True where the action changes the truck's speed."""
        return self.control != "none"

    @property
    def acceleration_range(self) -> tuple[float, float]:
        """(lowest, highest) requested acceleration (m/s²) the actions reach."""
        if self.control in ("acceleration", "actuator"):
            return -self.max_deceleration, self.max_acceleration
        if self.control == "braking":
            return -self.max_deceleration, 0.0
        return 0.0, 0.0

    def space(self) -> spaces.Space:
        """Return the single env's action space: ``Box(-1, 1, (1,))``, "none" ``Discrete(1)``."""
        if self.controlled:
            return spaces.Box(-1.0, 1.0, shape=(1,), dtype=np.float32)
        return spaces.Discrete(1)

    # ------------------------------------------------------------------ the map and its inverse
    def to_acceleration(self, action: Any) -> np.ndarray:
        """Map action values u onto requested accelerations (m/s², same shape as ``action``).

        Parameters
        ----------
        action : array_like
            Action values u in [-1, 1] (any shape; values outside are NOT clipped here, the
            env clips them when it parses an action).

        Returns
        -------
        numpy.ndarray
            a (m/s², float64), before the env's speed limits; zeros for ``"none"``.
        """
        u = np.asarray(action, dtype=np.float64)
        if self.control == "acceleration":
            lo, hi = -self.max_deceleration, self.max_acceleration
            return lo + 0.5 * (u + 1.0) * (hi - lo)
        if self.control == "braking":
            return -0.5 * (u + 1.0) * self.max_deceleration
        if self.control == "actuator":
            return np.where(u >= 0.0, u * self.max_acceleration, u * self.max_deceleration)
        return np.zeros(u.shape)

    def to_action(self, acceleration: Any) -> np.ndarray:
        """Map desired accelerations onto env action values (same shape as ``acceleration``).

        Parameters
        ----------
        acceleration : array_like
            Desired longitudinal accelerations a (m/s², > 0 speeds up).

        Returns
        -------
        numpy.ndarray
            u in [-1, 1] as float32 (accelerations out of reach give the nearest action;
            ``"braking"`` cannot speed up: a > 0 gives u = -1, coasting), or int64 zeros for
            ``"none"``. For a batch of B accelerations, ``reshape(B, 1)`` gives the vector
            env's actions.
        """
        a = np.asarray(acceleration, dtype=np.float64)
        if self.control == "acceleration":
            lo, hi = -self.max_deceleration, self.max_acceleration
            u = -1.0 + 2.0 * (a - lo) / (hi - lo)
        elif self.control == "braking":
            effort = np.clip(-a / self.max_deceleration, 0.0, 1.0)
            u = 2.0 * effort - 1.0
        elif self.control == "actuator":
            u = np.where(a >= 0.0, a / self.max_acceleration, a / self.max_deceleration)
        else:
            return np.zeros(a.shape, dtype=np.int64)
        return np.clip(u, -1.0, 1.0).astype(np.float32)

    def limit_to_speeds(
        self, acceleration: np.ndarray, speed: np.ndarray, duration: float
    ) -> np.ndarray:
        """Reduce the acceleration so that the speed stays in [min_speed, max_speed].

        Parameters
        ----------
        acceleration : numpy.ndarray
            Requested accelerations (m/s²), shape (B,).
        speed : numpy.ndarray
            Speeds at the start of the decision interval (m/s), shape (B,).
        duration : float
            The decision interval (s) over which the acceleration is held.

        Returns
        -------
        numpy.ndarray
            The applied accelerations (m/s²), shape (B,).
        """
        lo, hi = self.min_speed, self.max_speed
        return np.minimum(
            np.maximum(acceleration, (lo - speed) / duration), (hi - speed) / duration
        )

    # ------------------------------------------------------------------ checks
    def parse(self, action: Any, batch: int, name: str = "action") -> np.ndarray | None:
        """Validate an action (``batch`` = 1, ``name`` "action") or a batch of them.

        Parameters
        ----------
        action : Any
            One action (shape (1,) or ()) or a batch of ``batch`` (shape (B, 1) or (B,)) of
            dimensionless values u; for ``"none"`` the no-op 0 (or None).
        batch : int
            Number of actions expected.
        name : str
            Name of the argument, for the messages.

        Returns
        -------
        numpy.ndarray or None
            The (batch,) action values in [-1, 1] (finite values outside are clipped), or None
            for ``"none"``.

        Raises
        ------
        ValueError
            A wrong shape, NaN/inf or a non-number.
        """
        if self.controlled:
            return parse_box(action, batch, name)
        return parse_discrete(action, batch, name)


def _as_float_array(action: Any, name: str, expected: str) -> np.ndarray:
    if isinstance(action, str | bytes) or np.iscomplexobj(action):
        raise ValueError(f"{name} = {action!r} is not allowed: must be {expected}")
    try:
        return np.asarray(action, dtype=np.float64)
    except (TypeError, ValueError):
        raise ValueError(f"{name} = {action!r} is not allowed: must be {expected}") from None


def parse_box(action: Any, batch: int, name: str) -> np.ndarray:
    """(batch,) values in [-1, 1] from a Box(-1, 1, (1,)) action (or a batch of them).

    Accepted shapes: (1,) or () for one env (``batch`` 1 and ``name`` "action"), (B, 1) or
    (B,) for a batch. NaN/inf or another shape raise ValueError; finite values outside
    [-1, 1] are clipped.
    """
    if batch == 1 and name == "action":
        expected = "a finite number or an array of shape (1,), in [-1, 1]"
        shapes = ((1,), ())
    else:
        expected = f"a finite array of shape ({batch}, 1) or ({batch},), in [-1, 1]"
        shapes = ((batch, 1), (batch,))
    a = _as_float_array(action, name, expected)
    if a.shape not in shapes:
        raise ValueError(f"{name} of shape {a.shape} is not allowed: must be {expected}")
    if not np.isfinite(a).all():
        raise ValueError(f"{name} = {a.tolist()!r} is not allowed: must be {expected}")
    return np.clip(a.reshape(batch), -1.0, 1.0)


def parse_discrete(action: Any, batch: int, name: str) -> None:
    """Crossing-v0's no-op: 0 (or None); a batch of zeros for the vector env."""
    if action is None:
        return None
    if batch == 1 and name == "action":
        expected = "0 (the only action of Discrete(1)) or None"
        shapes = ((), (1,))
    else:
        expected = f"an integer array of zeros, shape ({batch},), or None"
        shapes = ((batch,), (batch, 1))
    a = _as_float_array(action, name, expected)
    if a.shape not in shapes:
        raise ValueError(f"{name} of shape {a.shape} is not allowed: must be {expected}")
    if not np.all(a == 0):
        raise ValueError(f"{name} = {a.tolist()!r} is not allowed: must be {expected}")
    return None
