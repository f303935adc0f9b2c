"""The engine: every env id's and version's reset and decision step, and what envs show of it.

:class:`TaskBase` runs B episodes of one id: the single envs (:mod:`vbi_env.envs.single`) use
a task with B = 1 and the native vector envs (:mod:`vbi_env.envs.vector`) with B = num_envs.
Its one :meth:`TaskBase.step` is every version's: the rows that cannot move, the id's drive,
the failures, the observation, the reward terms, the end flags and ``info``. What differs is
a small set of strategies, chosen by the id's task class (:mod:`vbi_env.envs.spec` names it):

- the drive (:meth:`TaskBase._drive`, :meth:`TaskBase._step_terms`): v0's direct acceleration
  command on one simulator (:class:`~vbi_env.envs.task.BatchedTask`), or the actuator with
  its lags and jerk limit in sub-intervals, one simulator per payload level
  (:class:`~vbi_env.envs.actuator_task.ActuatorControlTask`);
- the episode sampler (the task's ``reset``: the road, and for the actuator ids the road
  class, the payload and the initial speed, pinnable by :attr:`TaskBase.option_keys`);
- the observation builder (:mod:`vbi_env.envs.observation`: the v0 layout, ``"full"``,
  ``"onboard"``, ``"preview"``);
- the reward terms (:mod:`vbi_env.envs.rewards`, every term of every version).

:class:`CrossingGeometry` (where an episode starts and ends), :class:`StepOutput` (one step's
batched results) and :class:`PolicyAttributes` (what a policy reads of an env) are the
engine's faces.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable, Sequence
from typing import Any, ClassVar

import gymnasium as gym
import numpy as np
from gymnasium import spaces

from vbi_env.envs.actions import ActionMap
from vbi_env.envs.guards import NumericalGuard
from vbi_env.envs.observation import ObservationLayout
from vbi_env.envs.spec import EnvDefinition, env_definition

__all__ = ["CrossingGeometry", "PolicyAttributes", "StepOutput", "TaskBase"]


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

    task: TaskBase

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
    """The engine: B episodes of one id, every version's reset and decision step.

    One decision step (:meth:`step`) is the same for every id and version: the rows that
    cannot move (frozen by the vector env's autoreset, or doomed by a non-finite start), the
    drive (:meth:`_drive`: the action through the id's drive onto the simulator, guarded), the
    rows that failed, the observation (:meth:`observation`, the id's observation builder), the
    reward terms (:meth:`_step_terms`), the end flags and ``info``. What differs between the
    versions is the drive and what it passes on to the reward terms: v0's direct
    acceleration command (:class:`BatchedTask`) or the actuator with its lags and jerk limit in
    sub-intervals (:class:`~vbi_env.envs.actuator_task.ActuatorControlTask`); the episode
    sampler (:meth:`reset`); the observation builder; the simulators (:meth:`_gather`,
    :meth:`_simulator_of`).

    A task sets ``config``, ``batch``, ``dt``, ``deck_length``, ``start_position``,
    ``exit_position`` and ``target_position`` (m), ``end_step``, ``action_map``,
    ``observation_layout``, ``n_obs`` and ``guard``; :meth:`_start` the engine's own state.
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
    #: the reset options the task takes (the envs check ``reset(options=...)`` against them)
    option_keys: ClassVar[tuple[str, ...]] = ()
    #: names of the reward components (``info["reward_<name>"]``)
    reward_names: ClassVar[tuple[str, ...]] = ()
    config: Any
    dt: float
    end_step: np.ndarray

    def _start(self, config: Any, batch: int) -> int:
        """Set the config, the batch size B (>= 1) and the id's definition; return B."""
        self.config = config
        self.batch = B = int(batch)
        if B < 1:
            raise ValueError(f"num_envs = {batch!r} is not allowed: must be >= 1")
        #: the id's definition (control kind, entry points)
        self.definition: EnvDefinition = env_definition(config.env_id)
        self._no_rows = np.zeros(B, dtype=bool)
        self._was_reset = False
        return B

    # ------------------------------------------------------------------ the drive (per version)
    def _drive(self, values: np.ndarray | None, still: np.ndarray, frozen: np.ndarray):
        """Advance the rows not ``still`` over one decision; return (motion, failed, errors).

        ``motion`` is what :meth:`_step_terms` needs, ``failed`` the (B,) rows that failed
        numerically and ``errors`` their messages.
        """
        raise NotImplementedError

    def _after_drive(self, still: np.ndarray, failed: np.ndarray) -> None:
        """Prepare the next observation of the rows that moved (e.g. draw the sensor noise)."""

    def _step_terms(self, motion, k1, failed, frozen) -> dict[str, np.ndarray]:
        """Return the reward terms (B,) each of the decision that ``motion`` describes."""
        raise NotImplementedError

    def _gather(self, read: Callable[[Any], np.ndarray]) -> np.ndarray:
        """Return ``read(simulator)`` of every row (B, ...), each from its own simulator."""
        raise NotImplementedError

    def _simulator_of(self, row: int) -> Any:
        """Return the simulator that runs episode ``row``."""
        raise NotImplementedError

    def observation(self) -> np.ndarray:
        """(B, n_obs) float32 observation."""
        raise NotImplementedError

    def info(self) -> dict[str, np.ndarray]:
        """Return the ``info`` entries as fresh arrays, leading axis B."""
        raise NotImplementedError

    # ------------------------------------------------------------------ episodes
    def _episode_rows(self, rngs: Sequence[np.random.Generator], index) -> np.ndarray:
        """Return the rows of a reset (all when ``index`` is None), checking the generators."""
        rows = np.arange(self.batch) if index is None else np.atleast_1d(index).astype(np.intp)
        if len(rngs) != len(rows):
            raise ValueError(f"{len(rngs)} generators for {len(rows)} episode(s)")
        if index is not None and not self._was_reset:
            raise gym.error.ResetNeeded("reset all episodes (without a mask) first")
        return rows

    def step(self, values: np.ndarray | None, frozen: np.ndarray | None = None) -> StepOutput:
        """Advance every episode by one decision interval (rows ``frozen`` stay put).

        ``values``: the (B,) action values from :meth:`parse_actions` (None for no control).
        The last step of an episode is shortened so that it ends exactly when the last axle
        leaves the deck plus ``tail_time``.
        """
        if not self._was_reset:
            raise gym.error.ResetNeeded("call reset() before step()")
        guard = self.guard
        frozen = self._no_rows if frozen is None else np.asarray(frozen, dtype=bool)
        doomed = guard.doomed & ~frozen  # cannot run: they stay put and fail at once
        still = frozen | doomed
        motion, failed, errors = self._drive(values, still, frozen)
        guard.fail_doomed(doomed, failed, errors)
        self._after_drive(still, failed)
        obs = self.observation()
        guard.fail_overflow(frozen, failed, errors, self.dt)
        k1 = self._gather(lambda s: s.step)
        terms = self._step_terms(motion, k1, failed, frozen)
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

    # ------------------------------------------------------------------ outputs
    def running_daf(self) -> np.ndarray:
        """(B, n_mon) running R_D / R_S; 1.0 while the static response is still zero."""
        daf = self._gather(lambda s: s.running.daf("deflection"))
        return np.where(np.isnan(daf), 1.0, daf)

    def reset_info(self) -> dict[str, np.ndarray]:
        """``info`` of a freshly reset episode: the step entries with zero reward terms."""
        out = self.info()
        for name in self.reward_names:
            out[f"reward_{name}"] = np.zeros(self.batch)
        errors = self.guard.doom_errors()
        if errors is not None:
            out["numerical_error"] = errors
        return out

    def render_state(self, row: int) -> dict[str, Any]:
        """Return what a frame of episode ``row`` shows."""
        sim = self._simulator_of(row)
        daf = self.running_daf()[row]
        return {
            "modal": sim.modal_coordinates()[row],
            "position": float(sim.x[row]),
            "speed": float(sim.speed[row]),
            "time": float(sim.step[row] * self.dt),
            "daf": float(daf[0]),
            "daf_max": float(daf.max()),
        }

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
