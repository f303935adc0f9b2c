"""``vbi/Braking-v1`` and ``-v2``: brake a fast rigid-body truck to a target speed, by actuator.

Version history (CHANGELOG.md, its versioning policy):

- ``vbi/Braking-v1``: at ``min_speed`` (2 m/s) the achieved acceleration is clipped
  (``speed_floor = "clip"``): a truck that brakes fully holds 2 m/s exactly while its brakes
  stay applied (the observation shows the brake force) and its command stays wound down.
- ``vbi/Braking-v2``: the speed-floor governor (``speed_floor = "release"``): at the floor the
  brakes are released and the drive holds the resistance, the actuator state is the forces
  that realise the speed (m a = F_drive - F_brake - R in every sub-interval; docs/model.md
  §9.1). Everything else, defaults included, as v1.
"""

from __future__ import annotations

from typing import ClassVar

import gymnasium as gym
import numpy as np
from gymnasium.vector import VectorEnv

from vbi_env.envs.actuator_task import ActuatorControlTask
from vbi_env.envs.config_v1 import BrakingV1Config, BrakingV2Config
from vbi_env.envs.rewards import speed_at_position
from vbi_env.envs.single import VBIEnv
from vbi_env.envs.vector import VBIVectorEnv
from vbi_env.errors import ConfigError

__all__ = [
    "BrakingV1Env",
    "BrakingV1Task",
    "BrakingV1VectorEnv",
    "BrakingV2Env",
    "BrakingV2Task",
    "BrakingV2VectorEnv",
]


class BrakingV1Task(ActuatorControlTask):
    """The v1 scheduler plus the target-speed penalty."""

    config_class = BrakingV1Config
    reward_names: ClassVar[tuple[str, ...]] = (*ActuatorControlTask.reward_names, "target")

    def __init__(self, config, batch):
        super().__init__(config, batch)
        self.target_passed = np.zeros(self.batch, dtype=bool)
        self.speed_at_target = np.zeros(self.batch)

    def check_model(self, model):
        """Resolve ``target_position`` (None: the deck end) and refuse one past the exit."""
        c = self.config
        tp = self.deck_length if c.target_position is None else c.target_position
        if tp > self.exit_position:
            raise ConfigError(
                f"{c.env_id}.target_position = {tp!r} is not allowed: must be <= "
                f"{self.exit_position:g} m (deck length + truck length), where the episode ends"
            )
        self.target_position = float(tp)

    def reset_rows(self, rows):
        """Reset the target of the episodes ``rows``."""
        self.target_passed[rows] = False
        self.speed_at_target[rows] = 0.0

    def observe_sub_interval(self, record, moved, x0, x1, v0, v1, a, duration):
        """Find the speed where the front axle passes the target, within the sub-interval."""
        c = self.config
        xt = self.target_position
        new = moved & ~self.target_passed & (x1 >= xt)
        if new.any():
            vt = speed_at_position(x0[new], v0[new], v1[new], a[new], xt)
            self.speed_at_target[new] = vt
            self.target_passed |= new
            excess = np.zeros(self.batch)
            excess[new] = np.maximum(vt - c.target_speed, 0.0) / c.target_speed
            record.accumulate("target_excess", new, excess)

    def task_terms(self, record):
        """Return ``target`` = -w_target · max(v_t - v_target, 0) / v_target, once."""
        excess = record.extra.get("target_excess", 0.0 * record.acceleration_change)
        return {"target": -self.config.target_weight * excess}

    def extra_info(self, out):
        """Add the target entries to ``out``."""
        c = self.config
        passed = self.target_passed
        v_at = np.where(passed, self.speed_at_target, out["speed"])
        excess = np.where(passed, np.maximum(v_at - c.target_speed, 0.0), 0.0)
        out["target_passed"] = passed.copy()
        out["target_met"] = passed & (excess == 0.0)
        out["speed_at_target"] = v_at
        out["target_speed_excess"] = excess

    def render_state(self, row):
        """Return the frame's state with the target line and speed."""
        state = super().render_state(row)
        state["target_position"] = self.target_position
        state["note"] += f"\ntarget: <= {self.config.target_speed:g} m/s at the dashed line"
        return state


class BrakingV1Env(VBIEnv, gym.Env):
    """Brake a fast rigid-body truck to a target speed by a point on the bridge.

    Every key's default, unit and range: the generated tables of ``docs/envs.md``; the model:
    docs/model.md §9 (v1). The numbers below are those of the defaults.

    **Scenario.** As ``vbi/SpeedControl-v1`` (rigid-body ``foton-dumper-rigid``, the road class,
    payload and initial speed drawn per episode and pinnable through ``reset(options=...)``),
    with ``approach_length`` = 30 m and ``initial_speed_range`` = [18, 24] m/s: the truck must be
    at or below ``target_speed`` = 8 m/s when its front axle reaches ``target_position`` (None:
    the deck end). Through the actuator the brake force builds up with a 0.45 s lag and at most
    5 m/s^3, so braking must start earlier than with an instantaneous one.

    **Action**: ``Box(-1, 1, (1,))``, the same map as ``vbi/SpeedControl-v1``: u < 0 brakes
    (u = -1: ``max_deceleration`` = 5 m/s^2 requested), u = 0 requests no acceleration (speed
    held), u > 0 drives (u = +1: ``max_acceleration`` = 1 m/s^2 requested). Out-of-range
    actions are clipped; NaN/inf or a wrong shape raise ``ValueError``. The achieved
    acceleration keeps the speed in [``min_speed``, ``max_speed``] = [2, 25] m/s (v1: clipped
    at the floor, the brakes stay applied; v2: the speed-floor governor releases them).

    **Observation**: as ``vbi/SpeedControl-v1`` (``"full"``, ``"onboard"`` or ``"preview"``).

    **Reward**: ``time``, ``daf``, ``comfort``, ``jerk`` as ``vbi/SpeedControl-v1`` (T_ref = D
    / ``target_speed``) plus ``target`` = -``target_weight`` · max(v_t - v_target, 0) /
    v_target once, on the step in which the front axle passes the target at speed v_t.

    **Episode end**: as ``vbi/SpeedControl-v1``.

    **info**: the ``vbi/SpeedControl-v1`` entries plus ``target_passed``, ``target_met``,
    ``speed_at_target`` (m/s; the current speed until the target is passed) and
    ``target_speed_excess`` (m/s).
    """

    task_class = BrakingV1Task


class BrakingV1VectorEnv(VBIVectorEnv, VectorEnv):
    """Native vector env of ``vbi/Braking-v1``."""

    task_class = BrakingV1Task


class BrakingV2Task(BrakingV1Task):
    """``vbi/Braking-v2``: the v1 task with the speed-floor governor."""

    config_class = BrakingV2Config


class BrakingV2Env(BrakingV1Env):
    """``vbi/Braking-v2``: ``vbi/Braking-v1`` with the speed-floor governor.

    Everything as :class:`BrakingV1Env` (keys, defaults, spaces, reward, ``info``) but
    ``speed_floor = "release"``: a truck braking into ``min_speed`` (2 m/s) lands on it with
    the actuator set to the forces that do it (net N = m a + R, drive max(N, 0), brake
    max(-N, 0), command a); at the floor the brakes are released (none on a level road), the
    drive holds the resistance and ``info["brake_force"]`` is 0 (docs/model.md §9.1).
    """

    task_class = BrakingV2Task


class BrakingV2VectorEnv(BrakingV1VectorEnv):
    """Native vector env of ``vbi/Braking-v2``."""

    task_class = BrakingV2Task
