"""``vbi/Braking``: slow a fast truck down by a point on the bridge, gently for the bridge.

Every version's task (its reward and ``info`` hooks on the engine, :mod:`vbi_env.envs.task` or
:mod:`vbi_env.envs.actuator_task`) and its single and vector env classes, side by side; the
versions are registered from :data:`vbi_env.envs.spec.ENV_DEFINITIONS`. Every version
resolves the target point and reports it alike (:func:`resolve_target_position`,
:func:`add_target_info`).

Version history (CHANGELOG.md, its versioning policy):

- ``vbi/Braking-v0``: an independent-axle truck whose action is a braking effort in [0, 1],
  an instantaneous deceleration held over each decision interval (no actuator); a fixed
  road, initial speeds drawn from ``initial_speed_range``; the v0 state observation; frozen
  with the v0 suite.
- ``vbi/Braking-v1``: a rigid-body truck braked through its actuator (the brake force builds
  up with its lag and the jerk limit), the road class, payload and initial speed drawn per
  episode (pinnable by reset options), the ``"full"``, ``"onboard"`` and ``"preview"``
  observations, the ``jerk`` term and no ``progress`` term; the action map of
  ``vbi/SpeedControl-v1`` (u < 0 brakes, u > 0 drives). At ``min_speed`` (2 m/s) the
  achieved acceleration is clipped
  (``speed_floor = "clip"``): a truck that brakes fully holds 2 m/s exactly while its brakes
  stay applied (the observation shows the brake force) and its command stays wound down.
- ``vbi/Braking-v2``: the speed-floor governor (``speed_floor = "release"``): at the floor the
  brakes are released and the drive holds the resistance, the actuator state is the forces
  that realise the speed (m a = F_drive - F_brake - R in every sub-interval; docs/model.md
  §9.1). Everything else, defaults included, as v1.
"""

from __future__ import annotations

from typing import Any, ClassVar

import gymnasium as gym
import numpy as np
from gymnasium.vector import VectorEnv

from vbi_env.envs.actuator_config import BrakingV1Config, BrakingV2Config
from vbi_env.envs.actuator_task import ActuatorControlTask
from vbi_env.envs.config import BrakingConfig
from vbi_env.envs.rewards import speed_at_position, target_excess, target_term
from vbi_env.envs.single import VBIEnv
from vbi_env.envs.task import ControlTask
from vbi_env.envs.vector import VBIVectorEnv
from vbi_env.errors import ConfigError

__all__ = [
    "BrakingEnv",
    "BrakingTask",
    "BrakingV1Env",
    "BrakingV1Task",
    "BrakingV1VectorEnv",
    "BrakingV2Env",
    "BrakingV2Task",
    "BrakingV2VectorEnv",
    "BrakingVectorEnv",
    "add_target_info",
    "resolve_target_position",
]


def resolve_target_position(task: Any) -> float:
    """Return the task's target point (m): ``target_position``, None meaning the deck end.

    Raises
    ------
    ConfigError
        If the target lies past the exit (deck length + truck length), where the episode ends.
    """
    c = task.config
    tp = task.deck_length if c.target_position is None else c.target_position
    if tp > task.exit_position:
        raise ConfigError(
            f"{c.env_id}.target_position = {tp!r} is not allowed: must be <= "
            f"{task.exit_position:g} m (deck length + truck length), where the episode ends"
        )
    return float(tp)


def add_target_info(
    out: dict[str, np.ndarray],
    target_speed: float,
    passed: np.ndarray,
    speed_at_target: np.ndarray,
) -> None:
    """Add the target entries to ``out``: passed, met, speed at the target and its excess.

    ``target_speed`` (m/s); ``passed`` (B,) bool and ``speed_at_target`` (B,) m/s of the rows
    that passed the target (until then ``info["speed_at_target"]`` is the current speed,
    ``out["speed"]``).
    """
    v_at = np.where(passed, speed_at_target, out["speed"])
    excess = np.where(passed, np.maximum(v_at - target_speed, 0.0), 0.0)
    out["target_passed"] = passed.copy()
    out["target_met"] = passed & (excess == 0.0)
    out["speed_at_target"] = v_at
    out["target_speed_excess"] = excess


class BrakingTask(ControlTask):
    """Braking effort -> deceleration, plus the target-speed penalty."""

    config_class = BrakingConfig
    reward_names: ClassVar[tuple[str, ...]] = (*ControlTask.reward_names, "target")

    def __init__(self, config, batch):
        super().__init__(config, batch)
        self.target_passed = np.zeros(self.batch, dtype=bool)
        self.speed_at_target = np.zeros(self.batch)
        self.last_effort = np.zeros(self.batch)

    def check_model(self, model):
        """Resolve ``target_position`` (None: the deck end) and refuse one past the exit."""
        self.target_position = resolve_target_position(self)

    def reset_rows(self, rows):
        """Reset the control state and the target of the episodes ``rows``."""
        super().reset_rows(rows)
        self.target_passed[rows] = False
        self.last_effort[rows] = 0.0

    def task_terms(self, t, duration):
        """Return the ``target`` term, on the step in which the front axle passes the target."""
        c = self.config
        effort = -t.command / c.max_deceleration
        self.last_effort = np.where(t.frozen, self.last_effort, effort)
        xt = self.target_position
        new = t.active & ~self.target_passed & (t.x1 >= xt)
        excess = np.zeros(self.batch)
        if new.any():
            # speed where the front axle passes the target, constant deceleration a over the step
            vt = speed_at_position(t.x0[new], t.v0[new], t.v1[new], t.accel[new], xt)
            self.speed_at_target[new] = vt
            self.target_passed |= new
            excess[new] = target_excess(vt, c.target_speed)
        return {"target": target_term(excess, c.target_weight)}

    def render_state(self, row):
        """Return the frame's state with the target line and speed."""
        state = super().render_state(row)
        state["target_position"] = self.target_position
        state["note"] = f"\ntarget: <= {self.config.target_speed:g} m/s at the dashed line"
        return state

    def extra_info(self, out):
        """Add the effort and the target entries to ``out``."""
        super().extra_info(out)
        out["braking_effort"] = self.last_effort.copy()
        add_target_info(out, self.config.target_speed, self.target_passed, self.speed_at_target)


class BrakingEnv(VBIEnv, gym.Env):
    """Brake a fast truck to a target speed by a point on the bridge.

    Every key's default, unit and range: the generated tables of ``docs/envs.md``. The numbers
    below are those of the defaults.

    **Scenario.** The truck's front axle starts ``approach_length`` before the deck at a
    speed drawn uniformly from ``initial_speed_range`` (drawn after the road; ``speed`` fixes
    it) and must be at or below ``target_speed`` when its front axle reaches
    ``target_position`` (None: the deck end). Full braking (5 m/s^2) from 24 m/s needs 51 m,
    more than the deck alone, so the policy must decide how much to brake on the approach
    (gentle for the bridge, slow) and how much on the deck.
    Braking on the deck matters for the bridge: the deceleration transfers load to the front
    axle (dF = m a h_cg / wheelbase, docs/model.md §2: 42 kN, +78 % of the front axle's static
    load at 5 m/s^2), its onset and release excite the truck's bounce and the bridge, and the
    speed profile on the deck sets the dynamic amplification. Different braking policies thus
    give different DAFs (tests/envs/test_braking_env.py shows it for constant efforts).

    **Action**: ``Box(-1, 1, (1,))`` -> braking effort e = (u + 1) / 2 in [0, 1] (u = -1: no
    braking, coasting at constant speed; u = +1: full braking) -> deceleration
    e x ``max_deceleration``. Out-of-range actions are clipped; NaN/inf or a
    wrong shape raise ``ValueError``. The deceleration is reduced where needed so the speed
    stays >= ``min_speed``, which also guarantees that every episode ends.

    **Observation**: as ``vbi/Crossing-v0`` (:mod:`vbi_env.envs.observation`).

    **Reward** (dimensionless; every term in ``info["reward_<name>"]``), with D the distance
    from the start to the exit, T_ref = D / ``target_speed``: ``progress``, ``time``,
    ``daf`` and ``comfort`` exactly as ``vbi/SpeedControl-v0``, plus
    ``target`` = -``target_weight`` x max(v_t - v_target, 0) / v_target once, on the
    step in which the front axle passes the target position at speed v_t (computed exactly
    within the step).

    **Episode end**: as ``vbi/SpeedControl-v0``.

    **info**: the ``vbi/SpeedControl-v0`` entries plus ``braking_effort`` (requested, [0, 1]),
    ``target_passed``, ``target_met``, ``speed_at_target`` (m/s; the current speed until the
    target is passed) and ``target_speed_excess`` (m/s).

    **Config**: the ``vbi/Crossing-v0`` keys (here ``road`` = ``"A"``, ``speed`` = None,
    ``approach_length`` = 30 m) plus ``initial_speed_range``, ``min_speed``, ``target_speed``
    (m/s), ``target_position`` (m or None), ``max_deceleration`` (m/s^2), ``progress_weight``,
    ``time_weight``, ``daf_weight``, ``comfort_weight``, ``target_weight``.
    """

    task_class = BrakingTask


class BrakingVectorEnv(VBIVectorEnv, VectorEnv):
    """Native vector env of ``vbi/Braking-v0``."""

    task_class = BrakingTask


# ------------------------------------------------------------------ v1, v2: through the actuator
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
        self.target_position = resolve_target_position(self)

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
            excess[new] = target_excess(vt, c.target_speed)
            record.accumulate("target_excess", new, excess)

    def task_terms(self, record):
        """Return ``target`` = -w_target · max(v_t - v_target, 0) / v_target, once."""
        excess = record.extra.get("target_excess", 0.0 * record.acceleration_change)
        return {"target": target_term(excess, self.config.target_weight)}

    def extra_info(self, out):
        """Add the target entries to ``out``."""
        add_target_info(out, self.config.target_speed, self.target_passed, self.speed_at_target)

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
