"""``vbi/Braking-v0``: slow a fast truck down by a point on the bridge, gently for the bridge."""

from __future__ import annotations

from typing import ClassVar

import gymnasium as gym
import numpy as np
from gymnasium.vector import VectorEnv

from vbi_env.envs.config import BrakingConfig
from vbi_env.envs.rewards import speed_at_position
from vbi_env.envs.single import VBIEnv
from vbi_env.envs.task import ControlTask
from vbi_env.envs.vector import VBIVectorEnv
from vbi_env.errors import ConfigError

__all__ = ["BrakingEnv", "BrakingTask", "BrakingVectorEnv"]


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
        c = self.config
        tp = self.deck_length if c.target_position is None else c.target_position
        if tp > self.exit_position:
            raise ConfigError(
                f"{c.env_id}.target_position = {tp!r} is not allowed: must be <= "
                f"{self.exit_position:g} m (deck length + truck length), where the episode ends"
            )
        self.target_position = float(tp)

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
            excess[new] = np.maximum(vt - c.target_speed, 0.0) / c.target_speed
        return {"target": -c.target_weight * excess}

    def render_state(self, row):
        """Return the frame's state with the target line and speed."""
        state = super().render_state(row)
        state["target_position"] = self.target_position
        state["note"] = f"\ntarget: <= {self.config.target_speed:g} m/s at the dashed line"
        return state

    def extra_info(self, out):
        """Add the effort and the target entries to ``out``."""
        super().extra_info(out)
        c = self.config
        passed = self.target_passed
        v_at = np.where(passed, self.speed_at_target, self.sim.speed)
        excess = np.where(passed, np.maximum(v_at - c.target_speed, 0.0), 0.0)
        out["braking_effort"] = self.last_effort.copy()
        out["target_passed"] = passed.copy()
        out["target_met"] = passed & (excess == 0.0)
        out["speed_at_target"] = v_at
        out["target_speed_excess"] = excess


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
