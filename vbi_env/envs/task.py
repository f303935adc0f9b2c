"""The batched task scheduler: B episodes of one env id on ONE batched simulator.

:class:`BatchedTask` runs B episodes on one :class:`~vbi_env.core.Simulator` of batch B. The
single envs (:mod:`vbi_env.envs.single`) use it with B = 1 and the native vector envs
(:mod:`vbi_env.envs.vector`) with B = num_envs, so both run the same code and the same
physics as :func:`vbi_env.simulate` (docs/model.md §9).

A task is defaults plus overrides (as Gymnasium's classic-control and highway-env envs): the
base class is the fixed-speed crossing (``vbi/Crossing-v0``: no control, zero reward), and an
id's task overrides a few named hooks:

- :meth:`BatchedTask.draw_initial_speed` (m/s) of an episode, from its generator;
- :meth:`BatchedTask.check_model`: the id's checks that need the model (before any simulator);
- :meth:`BatchedTask.reset_rows`: the id's per-episode state;
- :meth:`BatchedTask.reward_terms`: the dimensionless reward components of a step;
- :meth:`BatchedTask.extra_info` and :meth:`BatchedTask.render_state`.

One :meth:`BatchedTask.step` is: the action map (action -> requested and applied
acceleration), the schedule (integrator steps of each row, the last one shortened to end at
the exit plus ``tail_time``), the guarded advance (:mod:`vbi_env.envs.guards`), the
observation, the reward terms and the end flags.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Sequence
from typing import Any, ClassVar

import gymnasium as gym
import numpy as np
from gymnasium import spaces

from vbi_env.core import CrossingPlan, RoadModel, Simulator, build_model, plan_crossing
from vbi_env.core.kinematics import constant_acceleration
from vbi_env.envs.actions import ActionMap
from vbi_env.envs.config import CrossingConfig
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
from vbi_env.envs.spec import EnvDefinition, env_definition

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


@dataclasses.dataclass(frozen=True)
class CrossingGeometry:
    """Where an episode starts and ends (m, front-axle positions, 0 at the deck entrance).

    Parameters
    ----------
    deck_length : float
        Length L of the deck (m); also the position scale of the observation.
    vehicle_length : float
        Distance from the front to the rear axle (m).
    start_position : float
        Front-axle position at reset (m): minus the approach length.
    exit_position : float
        Front-axle position when the last axle leaves the deck (m): L + vehicle length.
    target_position : float or None
        Where the front axle must be at the target speed (m; ``vbi/Braking-v0``), else None.
    """

    deck_length: float
    vehicle_length: float
    start_position: float
    exit_position: float
    target_position: float | None = None


@dataclasses.dataclass
class StepOutput:
    """Batched results of one decision step (leading axis B)."""

    observation: np.ndarray  # (B, n_obs) float32
    reward: np.ndarray  # (B,) float64
    terminated: np.ndarray  # (B,) bool
    truncated: np.ndarray  # (B,) bool
    info: dict[str, np.ndarray]  # arrays with leading axis B
    failed: np.ndarray  # (B,) bool: numerical failure (truncated, state frozen)
    errors: dict[int, str]  # row -> message of the numerical failure


class PolicyAttributes:
    """The attributes a policy reads of an env, forwarded to the task the env steps.

    A base of the single and the vector env: ``action_map``, ``observation_layout``,
    ``geometry`` and ``decisions_per_episode`` of ``env.task``. Through wrappers:
    ``env.get_wrapper_attr("action_map")`` (or ``env.unwrapped``); a vector env's sub-envs
    share them.
    """

    task: BatchedTask

    @property
    def action_map(self) -> ActionMap:
        """Action <-> requested acceleration (m/s^2) and the speed bounds (m/s)."""
        return self.task.action_map

    @property
    def observation_layout(self) -> ObservationLayout:
        """Indices, names and scales of the observation entries (position, speed, ...)."""
        return self.task.observation_layout

    @property
    def geometry(self) -> CrossingGeometry:
        """Where an episode starts and ends (m, front-axle positions)."""
        return self.task.geometry

    @property
    def decisions_per_episode(self) -> int | None:
        """Decision steps of a fixed-speed episode; None under control."""
        return self.task.decisions_per_episode


class TaskBase:
    """The base of the task schedulers: what a task shows its envs, from its own attributes.

    Geometry, spaces, observation names and scales, doomed rows and action parsing, shared by
    :class:`BatchedTask` (v0) and :class:`~vbi_env.envs.actuator_task.ActuatorControlTask`
    (v1), which set ``deck_length``, ``start_position``, ``exit_position`` and
    ``target_position`` (m), ``action_map``, ``observation_layout``, ``n_obs``, ``guard`` and
    ``batch``.
    """

    deck_length: float
    start_position: float
    exit_position: float
    target_position: float | None
    action_map: ActionMap
    observation_layout: ObservationLayout
    n_obs: int
    batch: int
    guard: NumericalGuard

    @property
    def geometry(self) -> CrossingGeometry:
        """Where the episodes start and end (m)."""
        return CrossingGeometry(
            deck_length=float(self.deck_length),
            vehicle_length=float(self.exit_position - self.deck_length),
            start_position=float(self.start_position),
            exit_position=float(self.exit_position),
            target_position=self.target_position,
        )

    def single_action_space(self) -> spaces.Space:
        """Crossing-v0: ``Discrete(1)``; the control tasks: ``Box(-1, 1, (1,))``, float32."""
        return self.action_map.space()

    def single_observation_space(self) -> spaces.Box:
        """``Box(-inf, inf, (n_obs,))``, float32."""
        return spaces.Box(-np.inf, np.inf, shape=(self.n_obs,), dtype=np.float32)

    @property
    def observation_names(self) -> tuple[str, ...]:
        """Name of each observation entry (monitor positions in m)."""
        return self.observation_layout.names

    @property
    def observation_scale(self) -> np.ndarray:
        """The divisors of the observation entries (SI units of each entry)."""
        return np.array(self.observation_layout.scale)

    @property
    def doomed(self) -> np.ndarray:
        """(B,) bool: rows whose initial state is not finite (they fail at their first step)."""
        return self.guard.doomed

    # ------------------------------------------------------------------ actions
    def parse_action(self, action: Any) -> np.ndarray | None:
        """Validate one action of the single env; returns the (1,) action value or None."""
        return self.action_map.parse(action, 1, "action")

    def parse_actions(self, actions: Any) -> np.ndarray | None:
        """Validate a batch of actions of the vector env; (B,) action values or None."""
        return self.action_map.parse(actions, self.batch, "actions")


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
    #: names of the reward components (``info["reward_<name>"]``)
    reward_names: ClassVar[tuple[str, ...]] = ()
    #: where the front axle must reach the target speed (m); None without a target
    target_position: float | None = None

    def __init__(self, config: CrossingConfig, batch: int):
        self.config = c = config
        self.batch = B = int(batch)
        if B < 1:
            raise ValueError(f"num_envs = {batch!r} is not allowed: must be >= 1")
        #: the id's definition (control kind, entry points)
        self.definition: EnvDefinition = env_definition(c.env_id)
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
        self._no_rows = np.zeros(B, dtype=bool)
        self.exit_step = np.full(B, _NEVER, dtype=np.int64)
        self.end_step = np.full(B, _NEVER, dtype=np.int64)
        self._was_reset = False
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

    def render_state(self, row: int) -> dict[str, Any]:
        """Return what a frame of episode ``row`` shows."""
        sim = self.sim
        daf = self.running_daf()[row]
        return {
            "modal": sim.modal_coordinates()[row],
            "position": float(sim.x[row]),
            "speed": float(sim.speed[row]),
            "time": float(sim.step[row] * self.dt),
            "daf": float(daf[0]),
            "daf_max": float(daf.max()),
        }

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
    def reset(self, rngs: Sequence[np.random.Generator], index=None) -> None:
        """Start new episodes for rows ``index`` (all when None), one generator per row.

        Each episode draws its road profile first (so a seed s gives the road of
        ``vbi_env.simulate(..., seeds=[s])``), then its initial speed.
        """
        rows = np.arange(self.batch) if index is None else np.atleast_1d(index).astype(np.intp)
        if len(rngs) != len(rows):
            raise ValueError(f"{len(rngs)} generators for {len(rows)} episode(s)")
        if index is not None and not self._was_reset:
            raise gym.error.ResetNeeded("reset all episodes (without a mask) first")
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

    def step(self, values: np.ndarray | None, frozen: np.ndarray | None = None) -> StepOutput:
        """Advance every episode by one decision interval (rows ``frozen`` stay put).

        ``values``: the (B,) action values from :meth:`parse_actions` (None for no control).
        The last step of an episode is shortened so that it ends exactly when the last axle
        leaves the deck plus ``tail_time``.
        """
        if not self._was_reset:
            raise gym.error.ResetNeeded("call reset() before step()")
        sim = self.sim
        guard = self.guard
        frozen = self._no_rows if frozen is None else np.asarray(frozen, dtype=bool)
        doomed = guard.doomed & ~frozen  # cannot run: they stay put and fail at once
        still = frozen | doomed
        x0, v0, k0 = sim.x.copy(), sim.speed.copy(), sim.step.copy()
        cmd, accel = self.command(values, v0)
        if accel is not None and still.any():
            accel = np.where(still, 0.0, accel)
        m_row = self._schedule(x0, v0, k0, accel, still)
        body_acc, failed, errors = self._advance(m_row, accel)
        guard.fail_doomed(doomed, failed, errors)
        obs = self.observation()
        guard.fail_overflow(frozen, failed, errors, self.dt)
        active = (m_row > 0) & ~failed
        k1 = sim.step
        terms = self.reward_terms(
            Transition(x0, sim.x, v0, sim.speed, k0, k1, cmd, accel, body_acc, active, frozen)
        )
        reward = np.zeros(self.batch)
        for value in terms.values():
            reward += value
        terminated, truncated = self._end_flags(k1, failed, frozen)
        info = self.info()
        for name, value in terms.items():
            info[f"reward_{name}"] = value
        return StepOutput(obs, reward, terminated, truncated, info, failed, errors)

    def _end_flags(self, k1, failed, frozen) -> tuple[np.ndarray, np.ndarray]:
        """(terminated, truncated): at the end step; on a failure or at ``max_episode_time``."""
        terminated = (k1 >= self.end_step) & ~failed & ~frozen
        truncated = failed.copy()
        if self.config.max_episode_time is not None:
            late = k1 * self.dt >= self.config.max_episode_time - 1e-9 * self.dt
            truncated |= late & ~terminated & ~frozen
        return terminated, truncated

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

    def running_daf(self) -> np.ndarray:
        """(B, n_mon) running R_D / R_S; 1.0 while the static response is still zero."""
        daf = self.sim.running.daf("deflection")
        return np.where(np.isnan(daf), 1.0, daf)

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

    def reset_info(self) -> dict[str, np.ndarray]:
        """``info`` of a freshly reset episode: the step entries with zero reward terms."""
        out = self.info()
        for name in self.reward_names:
            out[f"reward_{name}"] = np.zeros(self.batch)
        errors = self.guard.doom_errors()
        if errors is not None:
            out["numerical_error"] = errors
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
            "time": time_term(t, c.time_weight, self.exit_step, self.dt, self.reference_time),
            "daf": daf_term(growth, c.daf_weight),
            "comfort": comfort_term(t, c.comfort_weight, duration, self.reference_time),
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
