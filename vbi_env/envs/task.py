"""The v0 drive on the engine: B episodes of a v0 id on ONE batched simulator.

:class:`BatchedTask` is the engine's (:class:`~vbi_env.envs.engine.TaskBase`) direct drive:
the action's acceleration command held over the decision, B episodes on one
:class:`~vbi_env.core.Simulator` of batch B. The single envs (:mod:`vbi_env.envs.single`) use
it with B = 1 and the native vector envs (:mod:`vbi_env.envs.vector`) with B = num_envs, so
both run the same code and the same physics as :func:`vbi_env.simulate` (docs/model.md §9).

A task is defaults plus overrides (as Gymnasium's classic-control and highway-env envs): the
base class is the fixed-speed crossing (``vbi/Crossing-v0``: no control, zero reward), and an
id's task overrides a few named hooks:

- :meth:`BatchedTask.draw_initial_speed` (m/s) of an episode, from its generator;
- :meth:`BatchedTask.check_model`: the id's checks that need the model (before any simulator);
- :meth:`BatchedTask.reset_rows`: the id's per-episode state;
- :meth:`BatchedTask.reward_terms`: the dimensionless reward components of a step;
- :meth:`BatchedTask.extra_info` and :meth:`BatchedTask.render_state`.

One decision step (the engine's :meth:`~vbi_env.envs.engine.TaskBase.step` with this drive) is:
the action map (action -> requested and applied
acceleration), the schedule (integrator steps of each row, the last one shortened to end at
the exit plus ``tail_time``), the guarded advance (:mod:`vbi_env.envs.guards`), the
observation, the reward terms and the end flags.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import ClassVar

import numpy as np

from vbi_env.core import CrossingPlan, RoadModel, Simulator, build_model, plan_crossing
from vbi_env.core.kinematics import constant_acceleration
from vbi_env.envs.actions import ActionMap
from vbi_env.envs.config import CrossingConfig
from vbi_env.envs.engine import CrossingGeometry, PolicyAttributes, StepOutput, TaskBase
from vbi_env.envs.guards import NumericalGuard
from vbi_env.envs.observation import ObservationLayout, observation_layout, static_reference
from vbi_env.envs.rewards import (
    Transition,
    comfort_term,
    daf_term,
    impact_reference,
    impact_reference_weights,
    progress_term,
    time_term,
)

__all__ = [
    "MAX_ADVANCE_STEPS",
    "BatchedTask",
    "ControlTask",
    "CrossingGeometry",
    "PolicyAttributes",
    "StepOutput",
    "TaskBase",
]

_NEVER = np.iinfo(np.int64).max // 4
#: Most integrator steps per call into the core (longer decision intervals go in pieces).
MAX_ADVANCE_STEPS = 2048


class BatchedTask(TaskBase):
    """B episodes of one environment on one batched :class:`~vbi_env.core.Simulator`.

    Parameters
    ----------
    config : CrossingConfig
        The validated config of the id (:mod:`vbi_env.envs.config`).
    batch : int
        Number of episodes B (>= 1).
    """

    config_class: ClassVar[type[CrossingConfig]] = CrossingConfig
    #: where the front axle must reach the target speed (m); None without a target
    target_position: float | None = None

    def __init__(self, config: CrossingConfig, batch: int):
        B = self._start(config, batch)
        c = config
        self.model = m = build_model(c.bridge, c.vehicle, c.solver, c.monitor)
        self.road_model = RoadModel(c.road)
        self.dt = m.dt
        self.steps_per_decision = c.steps_per_decision
        self.deck_length = m.bridge.length
        controlled = self.definition.controlled
        #: the core's plan of the B crossings: steps, road extent, start and exit (checked)
        self.plan: CrossingPlan = plan_crossing(
            m,
            self.road_model,
            speed=None if controlled else c.speed,
            max_speed=c.max_travel_speed if controlled else None,
            approach_length=c.approach_length,
            tail_time=c.tail_time,
            decision_interval=c.decision_interval if controlled else None,
            batch=B,
            path=c.env_id,
        )
        self.start_position = self.plan.start_position
        self.exit_position = self.plan.exit_position
        self.tail_steps = self.plan.tail_steps
        self.travel_distance = self.plan.travel_distance
        #: integrator steps of a fixed-speed crossing (None for the control tasks)
        self.crossing_steps = self.plan.steps
        self.check_model(m)
        # the envs never read bending moments: the core tracks deflections only
        self.sim = Simulator(
            m,
            self.road_model,
            B,
            x_min=self.plan.x_min,
            x_max=self.plan.x_max,
            controlled=controlled,
            moments=False,
        )
        # static reference R_S of a complete crossing, per monitor (m)
        self.static_reference = static_reference(m, self.start_position, self.exit_position)
        self.deflection_scale = float(self.static_reference.max())
        #: where each quantity sits in an observation, and its scale
        self.observation_layout: ObservationLayout = observation_layout(m, self.deflection_scale)
        self.n_obs = self.observation_layout.size
        self._obs_inv_scale = 1.0 / np.asarray(self.observation_layout.scale)
        #: action u <-> requested acceleration (m/s^2), and the speed bounds
        self.action_map: ActionMap = ActionMap.of_config(self.definition.control, c)
        # per-episode bookkeeping (dt-step indices)
        self._tau = np.arange(1, self.steps_per_decision + 1) * self.dt  # step times (s)
        self.exit_step = np.full(B, _NEVER, dtype=np.int64)
        self.end_step = np.full(B, _NEVER, dtype=np.int64)
        #: rows that cannot run or failed, and the last finite observation of each row
        self.guard = NumericalGuard(self.sim, self.n_obs)

    # ------------------------------------------------------------------ hooks (defaults)
    def check_model(self, model) -> None:
        """Check what needs the model; raise ConfigError (no simulator exists yet)."""

    def draw_initial_speed(self, rng: np.random.Generator) -> float:
        """Draw the initial speed (m/s) of an episode, after its road, from its generator."""
        return float(self.config.speed)

    def reset_rows(self, rows: np.ndarray) -> None:
        """Reset the id's per-episode state of the episodes ``rows``."""

    def reward_terms(self, t: Transition) -> dict[str, np.ndarray]:
        """Return the dimensionless reward components, (B,) each; Crossing-v0 has none."""
        return {}

    def extra_info(self, out: dict[str, np.ndarray]) -> None:
        """Add the id's ``info`` entries to ``out`` (fresh arrays, leading axis B)."""

    # ------------------------------------------------------------------ the one simulator
    def _gather(self, read):
        """Return ``read(simulator)``: every row runs on the one simulator."""
        return read(self.sim)

    def _simulator_of(self, row):
        """Return the one simulator."""
        return self.sim

    # ------------------------------------------------------------------ spaces and names
    @property
    def decisions_per_episode(self) -> int | None:
        """Decision steps of a fixed-speed episode (the last one shortened); None under control.

        Under control the speed decides; ``max_episode_time`` is not taken into account.
        """
        if self.crossing_steps is None:
            return None
        return math.ceil(self.crossing_steps / self.steps_per_decision)

    # ------------------------------------------------------------------ actions
    def command(self, values: np.ndarray | None, speed: np.ndarray):
        """Return the requested and the applied accelerations (m/s², (B,) each).

        ``values`` are the (B,) action values, ``speed`` the (B,) speeds (m/s); (None, None)
        without control.
        """
        if values is None or not self.action_map.controlled:
            return None, None
        cmd = self.action_map.to_acceleration(values)
        span = self.steps_per_decision * self.dt
        return cmd, self.action_map.limit_to_speeds(cmd, speed, span)

    # ------------------------------------------------------------------ episode
    def reset(
        self, rngs: Sequence[np.random.Generator], index=None, options: dict | None = None
    ) -> None:
        """Start new episodes for rows ``index`` (all when None), one generator per row.

        Each episode draws its road profile first (so a seed s gives the road of
        ``vbi_env.simulate(..., seeds=[s])``), then its initial speed. ``options``: none are
        taken (:attr:`option_keys` is empty; the envs refuse any key before this call).
        """
        rows = self._episode_rows(rngs, index)
        profiles, speeds = [], []
        for rng in rngs:
            profiles.append(self.road_model.sample(rng))
            speeds.append(self.draw_initial_speed(rng))
        self.sim.reset(
            profiles, self.start_position, np.array(speeds), index=None if index is None else rows
        )
        self._was_reset = True
        self.guard.check_initial_state(rows)
        if self.definition.controlled:
            self.exit_step[rows] = _NEVER
            self.end_step[rows] = _NEVER
        else:
            self.end_step[rows] = self.crossing_steps
            self.exit_step[rows] = self.crossing_steps - self.tail_steps
        self.reset_rows(rows)

    # ------------------------------------------------------------------ the direct drive
    def _drive(self, values, still, frozen):
        """Drive directly (v0): the action's acceleration, held over the decision (no actuator).

        The command (:meth:`command`: requested and applied acceleration), the schedule (the
        integrator steps of each row, the last decision shortened at the exit plus
        ``tail_time``) and the guarded advance; ``motion`` is the decision's start and what
        was applied.
        """
        sim = self.sim
        x0, v0, k0 = sim.x.copy(), sim.speed.copy(), sim.step.copy()
        cmd, accel = self.command(values, v0)
        if accel is not None and still.any():
            accel = np.where(still, 0.0, accel)
        m_row = self._schedule(x0, v0, k0, accel, still)
        body_acc, failed, errors = self._advance(m_row, accel)
        return (x0, v0, k0, cmd, accel, m_row, body_acc), failed, errors

    def _step_terms(self, motion, k1, failed, frozen):
        """Return the id's :meth:`reward_terms` of the decision's :class:`Transition`."""
        x0, v0, k0, cmd, accel, m_row, body_acc = motion
        sim = self.sim
        active = (m_row > 0) & ~failed
        return self.reward_terms(
            Transition(x0, sim.x, v0, sim.speed, k0, k1, cmd, accel, body_acc, active, frozen)
        )

    def _schedule(self, x0, v0, k0, accel, frozen) -> np.ndarray:
        """Integrator steps (B,) of this decision: a full interval, or the rest of the episode."""
        m = self.steps_per_decision
        if self.definition.controlled:
            # rows whose exit is not yet known and that can reach it within this step
            span = m * self.dt
            reach = x0 + np.maximum(v0, v0 + accel * span) * span
            unknown = (self.exit_step == _NEVER) & ~frozen & (reach >= self.exit_position - 1e-6)
            if unknown.any():
                rows = np.flatnonzero(unknown)
                tau = self._tau
                a = accel[rows]
                # the core's motion law (docs/model.md §7; speeds stay > 0 by the clip)
                x, _, _ = constant_acceleration(x0[rows, None], v0[rows, None], a[:, None], tau)
                hit = x >= self.exit_position
                found = hit.any(axis=1)
                if found.any():
                    r = rows[found]
                    self.exit_step[r] = k0[r] + np.argmax(hit[found], axis=1) + 1
                    self.end_step[r] = self.exit_step[r] + self.tail_steps
        m_row = np.minimum(np.maximum(self.end_step - k0, 0), m)
        if frozen.any():
            m_row[frozen] = 0
        return m_row

    def _advance(self, m_row: np.ndarray, accel) -> tuple[np.ndarray, np.ndarray, dict]:
        """Advance row i by m_row[i] steps on the one batched simulator.

        Rows with the same count advance in one call (``Simulator.advance(rows=...)``): every
        row with at least k steps left takes part in the call that brings the batch from its
        previous level to k. Returns the largest |body acceleration| (B, n_axles) of each
        row's own steps, the rows that failed numerically (left at their last finite state)
        and their error messages.
        """
        B = self.batch
        guard = self.guard
        body = np.zeros((B, self.model.n_axles))
        failed = np.zeros(B, dtype=bool)
        errors: dict[int, str] = {}
        m0 = int(m_row[0])
        if 0 < m0 <= MAX_ADVANCE_STEPS and (m_row == m0).all():  # the usual step: one call
            resp, rows = guard.advance(m0, accel, None, failed, errors)
            if resp is not None:
                body[rows] = resp.max_body_acceleration
            return body, failed, errors
        done = 0
        for level in np.unique(m_row[m_row > 0]):
            rows = np.flatnonzero((m_row >= level) & ~failed)
            if not rows.size:
                break
            n = int(level) - done
            # long decision intervals go in pieces: the core's work arrays grow with the steps
            pieces = [MAX_ADVANCE_STEPS] * (n // MAX_ADVANCE_STEPS) + [n % MAX_ADVANCE_STEPS]
            for piece in pieces:
                if piece and rows.size:
                    resp, rows = guard.advance(piece, accel, rows, failed, errors)
                    if resp is not None:
                        body[rows] = np.maximum(body[rows], resp.max_body_acceleration)
            done = int(level)
        return body, failed, errors

    # ------------------------------------------------------------------ outputs
    def observation(self) -> np.ndarray:
        """(B, n_obs) float32 observation (:mod:`vbi_env.envs.observation`)."""
        sim = self.sim
        layout = self.observation_layout
        defl, rate = sim.deck_state()
        z, zd = sim.vehicle_state()
        out = np.empty((self.batch, self.n_obs))
        out[:, layout.deflection] = defl
        out[:, layout.deflection_rate] = rate
        out[:, layout.vehicle_displacement] = z
        out[:, layout.vehicle_velocity] = zd
        out[:, layout.position_index] = sim.x
        out[:, layout.speed_index] = sim.speed
        out *= self._obs_inv_scale
        with np.errstate(over="ignore", invalid="ignore"):
            obs = out.astype(np.float32)
        return self.guard.finite_observation(obs)

    def info(self) -> dict[str, np.ndarray]:
        """Return the ``info`` entries (docs/model.md §9) as fresh arrays, leading axis B."""
        sim = self.sim
        run = sim.running
        daf = self.running_daf()
        out = {
            "time": sim.step * self.dt,
            "position": sim.x.copy(),
            "speed": sim.speed.copy(),
            "daf": daf[:, 0].copy(),
            "im": daf[:, 0] - 1.0,
            "max_dynamic_deflection": run.dynamic_deflection[:, 0].copy(),
            "max_static_deflection": run.static_deflection[:, 0].copy(),
            "lift_off": run.lift_off,
            "daf_monitors": daf,
            "max_body_acceleration": run.max_body_acceleration.copy(),
            "min_contact_force": run.min_contact_force.copy(),
        }
        self.extra_info(out)
        return out


class ControlTask(BatchedTask):
    """The control tasks' defaults.

    Initial speeds drawn from ``initial_speed_range``, the shared reward terms ``progress``,
    ``time``, ``daf`` and ``comfort`` (:mod:`vbi_env.envs.rewards`, T_ref from
    ``reference_speed``) and the acceleration ``info``. An id adds its own terms with
    :meth:`task_terms`.
    """

    reward_names: ClassVar[tuple[str, ...]] = ("progress", "time", "daf", "comfort")

    def __init__(self, config, batch):
        super().__init__(config, batch)
        c = self.config
        self.reference_time = self.travel_distance / c.reference_speed
        self._impact_weights = impact_reference_weights(self.static_reference)
        self.im_reference = np.zeros(self.batch)
        self.last_command = np.zeros(self.batch)
        self.last_accel = np.zeros(self.batch)

    def reset_rows(self, rows):
        """Reset IM_ref and the last command of the episodes ``rows``."""
        self.im_reference[rows] = 0.0
        self.last_command[rows] = 0.0
        self.last_accel[rows] = 0.0

    def draw_initial_speed(self, rng):
        """Draw the initial speed (m/s) uniformly from ``initial_speed_range``."""
        lo, hi = self.config.initial_speeds
        return float(rng.uniform(lo, hi))  # drawn even for a fixed speed (same RNG stream)

    def current_im_reference(self) -> np.ndarray:
        """Return IM_ref (B,) so far (:func:`~vbi_env.envs.rewards.impact_reference`)."""
        return impact_reference(self.sim.running.dynamic_deflection, self._impact_weights)

    def reward_terms(self, t):
        """Return the shared terms and the id's own (0 on rows that did not move)."""
        c = self.config
        duration = (t.k1 - t.k0) * self.dt
        im = self.current_im_reference()
        growth = im - self.im_reference
        self.im_reference = im
        if t.frozen.any():
            moved = ~t.frozen
            self.last_command = np.where(moved, t.command, self.last_command)
            self.last_accel = np.where(moved, t.accel, self.last_accel)
        else:
            self.last_command = t.command
            self.last_accel = t.accel
        terms = {
            "progress": progress_term(
                t, c.progress_weight, self.exit_position, self.travel_distance
            ),
            "time": time_term(
                t.k0, t.k1, c.time_weight, self.exit_step, self.dt, self.reference_time
            ),
            "daf": daf_term(growth, c.daf_weight),
            "comfort": comfort_term(
                t.body_acceleration, c.comfort_weight, duration, self.reference_time
            ),
        }
        terms.update(self.task_terms(t, duration))
        if not t.active.all():
            for name, value in terms.items():
                terms[name] = np.where(t.active, value, 0.0)
        return terms

    def task_terms(self, t: Transition, duration: np.ndarray) -> dict[str, np.ndarray]:
        """Return the id's own reward terms, (B,) each; ``duration`` (B,) of the step in s."""
        return {}

    def extra_info(self, out):
        """Add the applied and requested accelerations and their forces to ``out``."""
        a = self.last_accel
        out["acceleration"] = a.copy()
        out["acceleration_command"] = self.last_command.copy()
        out["horizontal_force"] = self.model.vehicle.horizontal_force(a)
        # change of the front axle's load (N; > 0 when braking moves load forward)
        out["load_transfer"] = -self.model.vehicle.load_transfer(a)[:, 0]
