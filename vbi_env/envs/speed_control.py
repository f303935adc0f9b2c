"""``vbi/SpeedControl``: drive the truck over the bridge quickly, gently for the bridge.

Every version's task (its reward and ``info`` hooks on the engine, :mod:`vbi_env.envs.task` or
:mod:`vbi_env.envs.actuator_task`) and its single and vector env classes, side by side; the
versions are registered from :data:`vbi_env.envs.spec.ENV_DEFINITIONS`.

Version history (CHANGELOG.md, its versioning policy):

- ``vbi/SpeedControl-v0``: an independent-axle truck whose action is its longitudinal
  acceleration, held over each decision interval (no actuator); a fixed road, initial speeds
  drawn from ``initial_speed_range``; the v0 state observation; frozen with the v0 suite.
- ``vbi/SpeedControl-v1``: a rigid-body truck driven through its actuator (a requested
  acceleration through the jerk limit and the drive and brake lags, in sub-intervals), the
  road class, payload and initial speed drawn per episode (pinnable by reset options), the
  ``"full"``, ``"onboard"`` and ``"preview"`` observations, the ``jerk`` term and no
  ``progress`` term. At ``min_speed`` (2 m/s) the achieved acceleration is clipped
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

from vbi_env.envs.actuator_config import SpeedControlV1Config, SpeedControlV2Config
from vbi_env.envs.actuator_task import ActuatorControlTask
from vbi_env.envs.config import SpeedControlConfig
from vbi_env.envs.rewards import speed_excess_integral, speed_limit_term
from vbi_env.envs.single import VBIEnv
from vbi_env.envs.task import ControlTask
from vbi_env.envs.vector import VBIVectorEnv

__all__ = [
    "SpeedControlEnv",
    "SpeedControlTask",
    "SpeedControlV1Env",
    "SpeedControlV1Task",
    "SpeedControlV1VectorEnv",
    "SpeedControlV2Env",
    "SpeedControlV2Task",
    "SpeedControlV2VectorEnv",
    "SpeedControlVectorEnv",
]


class SpeedControlTask(ControlTask):
    """The control defaults plus the speed-limit penalty.

    The defaults are :class:`~vbi_env.envs.task.ControlTask`'s; the action is an acceleration
    command (:class:`~vbi_env.envs.actions.ActionMap`).
    """

    config_class = SpeedControlConfig
    reward_names: ClassVar[tuple[str, ...]] = (*ControlTask.reward_names, "speed_limit")

    def render_state(self, row):
        """Return the frame's state with the speed limit and the applied acceleration."""
        state = super().render_state(row)
        state["note"] = (
            f"\nspeed limit {self.config.speed_limit:.1f} m/s, "
            f"acceleration {self.last_accel[row]:+.2f} m/s^2"
        )
        return state

    def task_terms(self, t, duration):
        """Return the ``speed_limit`` term: the speed's excess over the limit, integrated."""
        c = self.config
        excess = speed_excess_integral(t.v0, t.v1, c.speed_limit, duration)
        return {
            "speed_limit": speed_limit_term(
                excess, c.speed_limit_weight, c.speed_limit, self.reference_time
            )
        }


class SpeedControlEnv(VBIEnv, gym.Env):
    """Drive the truck over the bridge quickly, gently on the bridge and within the limit.

    Every key's default, unit and range: the generated tables of ``docs/envs.md``. The numbers
    below are those of the defaults.

    The truck starts with its front axle ``approach_length`` before the deck at a speed
    drawn uniformly from ``initial_speed_range`` (drawn after the road from the env's
    generator; ``speed`` fixes it instead) and is driven by a longitudinal acceleration
    held over each ``decision_interval``. Accelerating or braking transfers load between
    the axles (docs/model.md §2) and excites truck and bridge.

    **Action**: ``Box(-1, 1, (1,))``, mapped linearly onto the acceleration command
    a_cmd = -a_dec + (u + 1) / 2 (a_acc + a_dec) with a_dec = ``max_deceleration``
    and a_acc = ``max_acceleration``; with the defaults u = -1 brakes at 3 m/s^2, u = +1 accelerates
    at 1.5 m/s^2, u = 1/3 coasts, u = 0 is -0.75 m/s^2. Out-of-range actions are clipped to
    [-1, 1]; NaN/inf or a wrong shape raise ``ValueError``. The command is then clipped so the
    speed stays within [``min_speed``, ``max_speed``] over the step
    (``info["acceleration"]`` is the applied value, ``info["acceleration_command"]`` the
    requested one).

    **Observation**: as ``vbi/Crossing-v0`` (float32; deck deflections and rates at the
    monitored points, vehicle DOF displacements and velocities, position, speed, each scaled
    to order one; :mod:`vbi_env.envs.observation`).

    **Reward** (dimensionless; every term in ``info["reward_<name>"]``), with D the distance
    from the start to the exit (m), T_ref = D / ``speed_limit`` (s), dt_s the step's length:

    - ``progress`` = ``progress_weight`` x distance travelled before the exit / D;
    - ``time`` = -``time_weight`` x time before the exit / T_ref;
    - ``daf`` = -``daf_weight`` x growth of IM_ref = max over the monitored points of
      max(R_D / R_S_ref - 1, 0), R_S_ref being the complete crossing's static deflection
      (the sum over an episode is -``daf_weight`` x the final governing impact factor);
    - ``comfort`` = -``comfort_weight`` x dt_s / T_ref x mean over axles of the step's
      largest |body acceleration| / g;
    - ``speed_limit`` = -``speed_limit_weight`` x integral of max(v - v_lim, 0) dt /
      (v_lim T_ref), v_lim = ``speed_limit``.

    **Episode end**: terminates when the last axle has left the deck plus ``tail_time`` (the
    last step is shortened to end exactly there); speeds >= ``min_speed`` > 0 guarantee it.
    Truncates at ``max_episode_time`` (s) if set, or on a numerical failure
    (``info["numerical_error"]``, the observation stays the last finite one).

    **info**: the ``vbi/Crossing-v0`` entries plus the reward terms, ``acceleration`` and
    ``acceleration_command`` (m/s^2), ``horizontal_force`` (N, = m a) and ``load_transfer``
    (N, change of the front axle's load).

    **Config**: the ``vbi/Crossing-v0`` keys (other defaults for ``road``, ``speed`` and
    ``approach_length``) plus ``initial_speed_range``, ``min_speed``, ``max_speed``,
    ``speed_limit`` (m/s), ``max_acceleration``, ``max_deceleration`` (m/s^2),
    ``progress_weight``, ``time_weight``, ``daf_weight``, ``comfort_weight``,
    ``speed_limit_weight``.
    """

    task_class = SpeedControlTask


class SpeedControlVectorEnv(VBIVectorEnv, VectorEnv):
    """Native vector env of ``vbi/SpeedControl-v0``."""

    task_class = SpeedControlTask


# ------------------------------------------------------------------ v1, v2: through the actuator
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
            "speed_limit": speed_limit_term(
                excess, c.speed_limit_weight, c.speed_limit, self.reference_time
            )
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
    (:mod:`vbi_env.envs.observation`; names in ``env.observation_layout``);
    ``sensor_noise`` adds Gaussian noise (in scale units) from the env's generator.

    **Reward** (dimensionless, each term in ``info["reward_<name>"]``; T_ref = D /
    ``speed_limit``, D the distance from the start to the exit): ``time``, ``daf``, ``comfort``,
    ``jerk`` (:mod:`vbi_env.envs.rewards`) and ``speed_limit`` = -``speed_limit_weight`` ·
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
