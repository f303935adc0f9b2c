"""``vbi/SpeedControl-v0``: choose the truck's longitudinal acceleration while crossing."""

from __future__ import annotations

from typing import ClassVar

import gymnasium as gym
from gymnasium.vector import VectorEnv

from vbi_env.envs.config import SpeedControlConfig
from vbi_env.envs.rewards import speed_excess_integral
from vbi_env.envs.single import VBIEnv
from vbi_env.envs.task import ControlTask
from vbi_env.envs.vector import VBIVectorEnv

__all__ = ["SpeedControlEnv", "SpeedControlTask", "SpeedControlVectorEnv"]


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
            "speed_limit": -c.speed_limit_weight * excess / (c.speed_limit * self.reference_time)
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
