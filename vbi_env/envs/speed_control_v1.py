"""``vbi/SpeedControl-v1`` and ``-v2``: drive a rigid-body truck over the bridge by its actuator.

Version history (CHANGELOG.md, its versioning policy):

- ``vbi/SpeedControl-v1``: at ``min_speed`` (2 m/s) the achieved acceleration is clipped
  (``speed_floor = "clip"``): a truck braking into the floor holds 2 m/s exactly while its
  brakes stay applied and its command stays wound down (the observation shows the brake
  force; the request must climb back at the jerk limit before the truck drives on).
- ``vbi/SpeedControl-v2``: the speed-floor governor (``speed_floor = "release"``): at the
  floor the brakes are released and the drive holds the resistance, the actuator state is
  the forces that realise the speed (m a = F_drive - F_brake - R in every sub-interval;
  docs/model.md §9.1). Everything else, defaults included, as v1.
"""

from __future__ import annotations

from typing import ClassVar

import gymnasium as gym
from gymnasium.vector import VectorEnv

from vbi_env.envs.actuator_task import ActuatorControlTask
from vbi_env.envs.config_v1 import SpeedControlV1Config, SpeedControlV2Config
from vbi_env.envs.rewards import speed_excess_integral
from vbi_env.envs.single import VBIEnv
from vbi_env.envs.vector import VBIVectorEnv

__all__ = [
    "SpeedControlV1Env",
    "SpeedControlV1Task",
    "SpeedControlV1VectorEnv",
    "SpeedControlV2Env",
    "SpeedControlV2Task",
    "SpeedControlV2VectorEnv",
]


class SpeedControlV1Task(ActuatorControlTask):
    """The v1 scheduler plus the speed-limit penalty."""

    config_class = SpeedControlV1Config
    reward_names: ClassVar[tuple[str, ...]] = (*ActuatorControlTask.reward_names, "speed_limit")

    def observe_sub_interval(self, record, moved, x0, x1, v0, v1, a, duration):
        """Integrate the speed's excess over the limit (m) over the sub-interval."""
        excess = speed_excess_integral(v0, v1, self.config.speed_limit, duration)
        record.accumulate("speed_excess", moved, excess)

    def task_terms(self, record):
        """Return ``speed_limit`` = -w_s · ∫ max(v - v_lim, 0) dt / (v_lim T_ref)."""
        c = self.config
        excess = record.extra.get("speed_excess", 0.0 * record.acceleration_change)
        return {
            "speed_limit": -c.speed_limit_weight * excess / (c.speed_limit * self.reference_time)
        }


class SpeedControlV1Env(VBIEnv, gym.Env):
    """Drive a rigid-body truck over the bridge quickly, gently for bridge and load.

    Every key's default, unit and range: the generated tables of ``docs/envs.md``; the model:
    docs/model.md §9 (v1). The numbers below are those of the defaults.

    **Truck and episode.** The rigid-body ``foton-dumper-rigid`` (other rigid-body presets or
    tables through ``vehicle``) starts with its front axle ``approach_length`` = 50 m before the
    deck. Each episode draws, from the env's generator and in this order, the road class
    (uniform over ``road_classes`` = A-D), the payload fraction of the rated load (uniform over
    ``payload_levels`` = 0, 0.5, 1: the body's mass, centre of gravity and pitch inertia change
    as a rigid payload block is added, :mod:`vbi_env.config.payload`), the initial speed (uniform
    in ``initial_speed_range`` = [8, 16] m/s) and the road profile. ``reset(options=...)`` pins
    any of them: ``{"road": "C", "payload": 1.0, "initial_speed": 12.0}`` (``payload`` must be
    one of ``payload_levels``; in the vector env a value for every reset sub-env or one per
    sub-env).

    **Action**: ``Box(-1, 1, (1,))``, the requested longitudinal acceleration a = u · a_acc for
    u >= 0 and a = u · a_dec for u < 0 (a_acc = ``max_acceleration`` = 1.5 m/s^2, a_dec =
    ``max_deceleration`` = 3 m/s^2): u = 0 requests no acceleration (the drive force balances
    the rolling resistance, the speed holds), u = +1 full drive, u = -1 full brake.
    Out-of-range actions are clipped to [-1, 1]; NaN/inf or a wrong shape raise
    ``ValueError``. The request is held over the ``decision_interval`` (0.1 s) and passes the
    truck's actuator every ``actuator_interval`` (20 ms): jerk limit 5 m/s^3, drive lag 0.6 s,
    brake lag 0.45 s, rolling resistance (docs/model.md §6). The achieved acceleration is
    limited so that the speed stays in [``min_speed``, ``max_speed``] = [2, 25] m/s (v1: the
    acceleration is clipped at the floor, the brakes stay applied; v2: the speed-floor
    governor releases them, ``speed_floor``); it drives the body's pitch, whose suspension
    transfers load between the axles.

    **Observation**: ``observation="full"`` (deck deflections and rates at the monitored
    points, vehicle DOFs and velocities, the running amplification R_D / R_S,ref per point, the
    actuator's command, drive and brake force, the achieved acceleration, the payload
    fraction, position and speed), ``"onboard"`` (vertical body accelerations above the
    axles, pitch rate, longitudinal acceleration, position and speed) or ``"preview"``
    (onboard plus the road profile 0.5-8 m ahead of the front axle as a vehicle-mounted
    sensor measures it), each entry divided by a fixed scale
    (:mod:`vbi_env.envs.observation_v1`; names in ``env.observation_layout``);
    ``sensor_noise`` adds Gaussian noise (in scale units) from the env's generator.

    **Reward** (dimensionless, each term in ``info["reward_<name>"]``; T_ref = D /
    ``speed_limit``, D the distance from the start to the exit): ``time``, ``daf``, ``comfort``,
    ``jerk`` (:mod:`vbi_env.envs.rewards_v1`) and ``speed_limit`` = -``speed_limit_weight`` ·
    ∫ max(v - v_lim, 0) dt / (v_lim T_ref).

    **Episode end**: terminates when the last axle has left the deck plus ``tail_time``;
    truncates at ``max_episode_time`` or on a numerical failure (``info["numerical_error"]``).

    **info**: as ``vbi/SpeedControl-v0`` (time, position, speed, daf, im, maxima, lift-off)
    plus ``im_reference``, ``acceleration`` (achieved, m/s^2), ``acceleration_command``
    (requested), ``drive_force``, ``brake_force`` (N), ``payload``, ``vehicle_mass`` (kg) and
    ``road_class``.
    """

    task_class = SpeedControlV1Task


class SpeedControlV1VectorEnv(VBIVectorEnv, VectorEnv):
    """Native vector env of ``vbi/SpeedControl-v1``."""

    task_class = SpeedControlV1Task


class SpeedControlV2Task(SpeedControlV1Task):
    """``vbi/SpeedControl-v2``: the v1 task with the speed-floor governor."""

    config_class = SpeedControlV2Config


class SpeedControlV2Env(SpeedControlV1Env):
    """``vbi/SpeedControl-v2``: ``vbi/SpeedControl-v1`` with the speed-floor governor.

    Everything as :class:`SpeedControlV1Env` (keys, defaults, spaces, reward, ``info``) but
    ``speed_floor = "release"``: when a sub-interval would end below ``min_speed`` (2 m/s),
    the actuator is set to the forces that land the truck on ``min_speed``: the net tyre force
    N = m a + R (R the rolling, drag and grade resistance), drive max(N, 0), brake max(-N, 0),
    the command the achieved acceleration. At the floor the brakes are released (none on a
    level road), the drive holds the resistance and ``info["brake_force"]`` is 0
    (docs/model.md §9.1).
    """

    task_class = SpeedControlV2Task


class SpeedControlV2VectorEnv(SpeedControlV1VectorEnv):
    """Native vector env of ``vbi/SpeedControl-v2``."""

    task_class = SpeedControlV2Task
