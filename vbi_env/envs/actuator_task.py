"""The v1 task scheduler: rigid-body trucks driven through their actuator, varied per episode.

:class:`ActuatorControlTask` runs B episodes of a v1 id (``vbi/SpeedControl-v1``,
``vbi/Braking-v1``; docs/model.md §9, v1) with the interface the single and the vector env
use (:class:`~vbi_env.envs.task.BatchedTask`'s). What differs from v0:

- **Variety.** Each episode draws, from its generator and in this order, its road class
  (uniform over ``road_classes``), its payload fraction (uniform over ``payload_levels``), its
  initial speed (uniform in ``initial_speed_range``) and then its road profile; reset options
  ``road``, ``payload`` and ``initial_speed`` replace the drawn values (the draws are made
  anyway, so the other quantities of a seed do not change). Each payload level has its own
  coupled model and simulator (:class:`~vbi_env.envs.payload_simulators.PayloadSimulators`).
- **Actuation.** The action is a requested acceleration (:class:`ActionMap`, kind
  ``"actuator"``) held over the decision interval. Each decision interval is split into
  sub-intervals of ``actuator_interval`` (20 ms by default): the truck's
  :class:`~vbi_env.core.LongitudinalActuator` advances over the sub-interval (jerk limit, drive
  and brake lags, rolling resistance), its achieved acceleration, limited so that the speed
  stays within [``min_speed``, ``max_speed``], is held by the simulator over the sub-interval,
  and it drives the body's pitch (the rigid-body vehicle's load transfer, docs/model.md §6).
- **Reward** (the terms of :mod:`vbi_env.envs.rewards`, accumulated over the sub-intervals) and
  **observation**
  (:mod:`vbi_env.envs.observation`) of their own.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any, ClassVar

import numpy as np

from vbi_env.config import RoadConfig, config_to_dict
from vbi_env.config.payload import vehicle_with_payload
from vbi_env.core import RoadModel, build_model, plan_crossing
from vbi_env.core.plan import check_monitors
from vbi_env.envs.actions import ActionMap
from vbi_env.envs.actuator_config import ROAD_CLASSES, _ActuatorControlConfig
from vbi_env.envs.engine import TaskBase
from vbi_env.envs.guards import NumericalGuard
from vbi_env.envs.observation import (
    ObservationLayout,
    full_layout,
    onboard_layout,
    onboard_state,
    preview_offsets,
    road_preview,
    static_reference,
)
from vbi_env.envs.options import OPTION_KEYS, reset_pins
from vbi_env.envs.payload_simulators import PayloadSimulators
from vbi_env.envs.rewards import (
    StepRecord,
    comfort_term,
    daf_term,
    impact_reference,
    impact_reference_weights,
    jerk_term,
    time_term,
)
from vbi_env.envs.sub_intervals import NEVER as _NEVER
from vbi_env.envs.sub_intervals import actuator_constants, plan_sub_intervals

__all__ = ["ActuatorControlTask"]


class ActuatorControlTask(TaskBase):
    """B episodes of a v1 id (see the module docstring).

    Parameters
    ----------
    config : _ActuatorControlConfig
        The validated config of the id (:mod:`vbi_env.envs.actuator_config`).
    batch : int
        Number of episodes B (>= 1).
    """

    config_class: ClassVar[type[_ActuatorControlConfig]] = _ActuatorControlConfig
    #: names of the reward components (``info["reward_<name>"]``)
    reward_names: ClassVar[tuple[str, ...]] = ("time", "daf", "comfort", "jerk")
    #: the reset options this task takes
    option_keys: ClassVar[tuple[str, ...]] = OPTION_KEYS
    #: where the front axle must reach the target speed (m); None without a target
    target_position: float | None = None

    def __init__(self, config: _ActuatorControlConfig, batch: int):
        B = self._start(config, batch)
        c = config
        payload = c.payload_model
        self.payload_levels = np.array(c.payload_levels)
        vehicles = [
            c.vehicle if payload is None else vehicle_with_payload(c.vehicle, payload, f)
            for f in c.payload_levels
        ]
        #: one coupled model per payload level; ``model`` is the most laden one (the scales)
        self.models = [build_model(c.bridge, v, c.solver, c.monitor) for v in vehicles]
        self.model = m = self.models[-1]
        for model in self.models:
            check_monitors(model, c.env_id)
        self.dt = m.dt
        self.deck_length = m.bridge.length
        self.steps_per_decision = c.steps_per_decision
        self.sub_steps = c.actuator_steps
        self.n_sub = self.steps_per_decision // self.sub_steps
        self.road_classes = c.road_classes
        self._road_models: dict[str, RoadModel] = {}
        roughest = self.road_model_of(max(c.road_classes, key=ROAD_CLASSES.index))
        for model in self.models:  # each model's time-step check
            self.plan = plan_crossing(
                model,
                roughest,
                max_speed=c.max_travel_speed,
                approach_length=c.approach_length,
                tail_time=c.tail_time,
                decision_interval=c.decision_interval,
                batch=B,
                path=c.env_id,
            )
        self.start_position = self.plan.start_position
        self.exit_position = self.plan.exit_position
        self.tail_steps = self.plan.tail_steps
        self.travel_distance = self.plan.travel_distance
        self.crossing_steps = None
        self.check_model(m)
        # a preview reads the road up to preview_distance ahead of the front axle: the road
        # tables reach that far (beyond a table each point is an exact harmonic sum, ~50x
        # slower), the other modes keep the tables they had
        #: one simulator per payload level; episode i on its level's
        ahead = c.preview_distance if c.observation == "preview" else 0.0
        self.simulators = PayloadSimulators(
            self.models, roughest, B, x_min=self.plan.x_min, x_max=self.plan.x_max + ahead
        )
        #: R_S,ref of the complete crossing per payload level and monitor (m): the levels
        #: share the axles, the bridge and the monitors, and differ in their static loads
        self.level_reference = static_reference(
            m,
            self.start_position,
            self.exit_position,
            static_loads=[mm.static_loads for mm in self.models],
        )
        self.static_reference = self.level_reference[-1]
        self.deflection_scale = float(self.static_reference.max())
        self._impact_weights = np.array([impact_reference_weights(r) for r in self.level_reference])
        #: the road preview's distances ahead of the front axle (m); empty without one
        self.preview_offsets = np.zeros(0)
        if c.observation == "preview":
            self.preview_offsets = preview_offsets(c.preview_points, c.preview_distance)
        if c.observation == "full":
            self.observation_layout: ObservationLayout = full_layout(m, self.deflection_scale)
        else:
            preview = self.preview_offsets if c.observation == "preview" else None
            self.observation_layout = onboard_layout(m, preview)
        self.n_obs = self.observation_layout.size
        self._obs_inv_scale = 1.0 / np.asarray(self.observation_layout.scale)
        self.action_map: ActionMap = ActionMap.of_config("actuator", c)
        self.actuators = [model.vehicle.actuator() for model in self.models]
        #: per payload level: the actuator's constants, as the compiled planner reads them
        self.actuator_constants = actuator_constants(self.actuators, self.sub_steps * self.dt)
        self.reference_time = self.travel_distance / c.reference_speed
        self._tau = np.arange(1, self.sub_steps + 1) * self.dt
        # per-episode state
        self.exit_step = np.full(B, _NEVER, dtype=np.int64)
        self.end_step = np.full(B, _NEVER, dtype=np.int64)
        self.road_class = np.full(B, c.road_classes[0], dtype=object)
        self.payload = np.ones(B)
        self.command = np.zeros(B)  # jerk-limited command (m/s^2)
        self.drive_force = np.zeros(B)  # N
        self.brake_force = np.zeros(B)  # N
        self.acceleration = np.zeros(B)  # achieved over the last sub-interval (m/s^2)
        self.requested = np.zeros(B)  # the action's requested acceleration (m/s^2)
        self.im_reference = np.zeros(B)
        self.noise = np.zeros((B, self.n_obs))
        #: the road preview's measurement error of the next observation (m)
        self.preview_error = np.zeros((B, self.preview_offsets.size))
        self._rngs: list[np.random.Generator | None] = [None] * B
        self.guard = NumericalGuard(self.simulators, self.n_obs)
        self._level_guards = [NumericalGuard(sim, self.n_obs) for sim in self.simulators.sims]

    # ------------------------------------------------------------------ hooks of the ids
    def check_model(self, model) -> None:
        """Check what needs the model; raise ConfigError (no simulator exists yet)."""

    def reset_rows(self, rows: np.ndarray) -> None:
        """Reset the id's own per-episode state of the episodes ``rows``."""

    def task_terms(self, record: StepRecord) -> dict[str, np.ndarray]:
        """Return the id's own reward terms, (B,) each."""
        return {}

    def observe_sub_interval(self, record: StepRecord, moved, x0, x1, v0, v1, a, duration) -> None:
        """Look at one sub-interval of the rows ``moved`` ((B,) bool).

        ``x0``, ``x1`` front-axle positions (m) and ``v0``, ``v1`` speeds (m/s) at its start and
        end, ``a`` the held acceleration (m/s^2), ``duration`` (s), all (B,).
        """

    def extra_info(self, out: dict[str, np.ndarray]) -> None:
        """Add the id's ``info`` entries to ``out`` (fresh arrays, leading axis B)."""

    # ------------------------------------------------------------------ roads
    def road_model_of(self, road_class: str) -> RoadModel:
        """Return the road model of a class ('smooth' or a letter) on the config's band (cached)."""
        model = self._road_models.get(road_class)
        if model is None:
            base = {
                k: v
                for k, v in config_to_dict(self.config.road).items()
                if k not in ("gd", "class")
            }
            table = {**base, "gd": 0.0} if road_class == "smooth" else {**base, "class": road_class}
            model = RoadModel(RoadConfig.coerce(table, f"{self.config.env_id}.road"))
            self._road_models[road_class] = model
        return model

    # ------------------------------------------------------------------ what policies read
    @property
    def decisions_per_episode(self) -> None:
        """None: under control the speed decides."""
        return None

    # ------------------------------------------------------------------ episode
    def reset(
        self, rngs: Sequence[np.random.Generator], index=None, options: dict | None = None
    ) -> None:
        """Start new episodes for rows ``index`` (all when None), one generator per row.

        Each episode draws its road class, payload level, initial speed and road profile, in
        this order; ``options`` (``road``, ``payload``, ``initial_speed``; a value, or one per
        sub-env) replace the drawn values after the draws.
        """
        rows = self._episode_rows(rngs, index)
        pins = reset_pins(options, rows, self.config, self.batch, ROAD_CLASSES)
        c = self.config
        lo, hi = c.initial_speeds
        classes, levels, speeds, profiles = [], [], [], []
        for j, rng in enumerate(rngs):
            road = c.road_classes[int(rng.integers(len(c.road_classes)))]
            level = int(rng.integers(len(c.payload_levels)))
            speed = float(rng.uniform(lo, hi))
            road = road if pins["road"][j] is None else pins["road"][j]
            level = level if pins["payload"][j] is None else pins["payload"][j]
            speed = speed if pins["initial_speed"][j] is None else pins["initial_speed"][j]
            profiles.append(self.road_model_of(road).sample(rng))
            classes.append(road)
            levels.append(level)
            speeds.append(speed)
        speeds = np.array(speeds)
        levels = np.array(levels, dtype=np.intp)
        self.simulators.reset(rows, levels, profiles, self.start_position, speeds)
        self._was_reset = True
        self.guard.check_initial_state(rows)
        self.road_class[rows] = classes
        self.payload[rows] = self.payload_levels[levels]
        self.exit_step[rows] = _NEVER
        self.end_step[rows] = _NEVER
        for k, _, sub in self.simulators.groups(rows):
            st = self.actuators[k].initial_state(self.simulators.sims[k].speed[sub])
            self.command[sub] = st.command
            self.drive_force[sub] = st.drive_force
            self.brake_force[sub] = st.brake_force
            self.acceleration[sub] = st.acceleration
        self.requested[rows] = 0.0
        self.im_reference[rows] = 0.0
        for j, r in enumerate(rows):
            self._rngs[int(r)] = rngs[j]
        self.reset_rows(rows)
        self._draw_noise(rows)

    def _draw_noise(self, rows: np.ndarray) -> None:
        """Draw the sensor noise of the next observation of ``rows`` (nothing without noise).

        Per row from its generator: the ``sensor_noise`` of every entry (scale units), then
        the road preview's error (m) of each point (``"preview"`` only).
        """
        sigma = self.config.sensor_noise
        preview = self.preview_offsets.size
        sigma_preview = self.config.preview_noise if preview else 0.0
        if sigma == 0.0 and sigma_preview == 0.0:
            return
        for r in rows:
            rng = self._rngs[int(r)]
            if sigma != 0.0:
                self.noise[r] = sigma * rng.standard_normal(self.n_obs)
            if sigma_preview != 0.0:
                self.preview_error[r] = sigma_preview * rng.standard_normal(preview)

    # ------------------------------------------------------------------ the actuator drive
    def _drive(self, values, still, frozen):
        """Drive through the actuator: the requested acceleration, in sub-intervals.

        The decision runs as ``decision_interval / actuator_interval`` sub-intervals, planned
        first (:func:`~vbi_env.envs.sub_intervals.plan_sub_intervals`), then advanced in one
        piecewise call per payload level; the last one of an episode is shortened to end when
        the last axle has left the deck plus ``tail_time``. ``motion`` is the decision's
        :class:`~vbi_env.envs.rewards.StepRecord` and its start step.
        """
        sims = self.simulators
        B = self.batch
        request = self.action_map.to_acceleration(values)
        self.requested = np.where(still, self.requested, request)
        k0 = sims.step
        failed = np.zeros(B, dtype=bool)
        errors: dict[int, str] = {}
        rec = StepRecord.start(B, self.model.n_axles, self.acceleration)
        # the sub-intervals' actuation and kinematics first (the actuator reads the speed only,
        # which follows from the held accelerations), then every sub-interval of the decision
        # in one piecewise advance per payload level: the compiled kernel runs them in one call
        intervals = plan_sub_intervals(self, still, sims.x, sims.speed, k0)
        if intervals:
            steps = np.stack([m_row for _, _, _, _, _, m_row in intervals], axis=1)
            accel = np.stack([a for _, _, _, _, a, _ in intervals], axis=1)
            self._advance(steps, accel, failed, errors, rec)
        for x, x1, v, v1, a, m_row in intervals:
            moved = (m_row > 0) & ~failed
            rec.add(moved, a)
            self.observe_sub_interval(rec, moved, x, x1, v, v1, a, m_row * self.dt)
        return (rec, k0), failed, errors

    def _after_drive(self, still, failed):
        """Draw the sensor noise of the next observation of the rows that moved."""
        self._draw_noise(np.flatnonzero(~still & ~failed))

    def _step_terms(self, motion, k1, failed, frozen):
        """Return the reward terms of the decision's :class:`~vbi_env.envs.rewards.StepRecord`."""
        rec, k0 = motion
        return self._reward_terms(rec, k0, k1, (k1 > k0) & ~failed)

    def _advance(self, steps, accel, failed, errors, rec: StepRecord) -> None:
        """Advance each row by its sub-intervals' steps (B, n_sub) on its payload level.

        One piecewise call per level and pattern of steps (rows whose episode ends early have
        their own).
        """
        pattern = np.where(np.cumsum(steps == 0, axis=1) > 0, 0, steps)  # after a 0, nothing
        for k, _, rows in self.simulators.groups(np.flatnonzero(pattern[:, 0] > 0)):
            if (pattern[rows] == pattern[rows[0]]).all():  # the usual step: one pattern
                patterns, which = pattern[rows[:1]], np.zeros(rows.size, dtype=np.intp)
            else:
                patterns, which = np.unique(pattern[rows], axis=0, return_inverse=True)
            for p, seg_steps in enumerate(patterns):
                sub = rows[which.reshape(-1) == p]
                sub = sub[~failed[sub]]
                if not sub.size:
                    continue
                whole = sub.size == self.batch
                resp, done = self._level_guards[k].advance_piecewise(
                    seg_steps, accel, None if whole else sub, failed, errors
                )
                if resp is not None:
                    rec.body_acceleration[done] = np.maximum(
                        rec.body_acceleration[done], resp.max_body_acceleration
                    )

    # ------------------------------------------------------------------ rewards
    def current_im_reference(self) -> np.ndarray:
        """IM_ref (B,) so far, each row against its payload's R_S,ref."""
        run = self.simulators.gather(lambda s: s.running.dynamic_deflection)
        out = np.zeros(self.batch)
        for k, _, rows in self.simulators.groups():
            out[rows] = impact_reference(run[rows], self._impact_weights[k])
        return out

    def _reward_terms(self, rec: StepRecord, k0, k1, active) -> dict[str, np.ndarray]:
        c = self.config
        im = self.current_im_reference()
        growth = np.where(active, im - self.im_reference, 0.0)
        self.im_reference = np.where(active, im, self.im_reference)
        duration = (k1 - k0) * self.dt
        terms = {
            "time": time_term(k0, k1, c.time_weight, self.exit_step, self.dt, self.reference_time),
            "daf": daf_term(growth, c.daf_weight),
            "comfort": comfort_term(
                rec.body_acceleration,
                c.comfort_weight,
                duration,
                self.reference_time,
                rounding="v1",
            ),
            "jerk": jerk_term(rec.acceleration_change, c.jerk_weight),
        }
        terms.update(self.task_terms(rec))
        for name, value in terms.items():
            terms[name] = np.where(active, value, 0.0)
        return terms

    # ------------------------------------------------------------------ outputs
    def running_amplification(self) -> np.ndarray:
        """(B, n_mon) R_D so far / R_S,ref of the row's payload."""
        run = self.simulators.gather(lambda s: s.running.dynamic_deflection)
        return run / self.level_reference[self.simulators.level]

    def observation(self) -> np.ndarray:
        """(B, n_obs) float32 observation (:mod:`vbi_env.envs.observation`)."""
        sims = self.simulators
        layout = self.observation_layout
        out = np.empty((self.batch, self.n_obs))
        if self.config.observation == "full":
            defl = sims.gather(lambda s: s.deck_state()[0])
            rate = sims.gather(lambda s: s.deck_state()[1])
            z = sims.gather(lambda s: s.vehicle_state()[0])
            zd = sims.gather(lambda s: s.vehicle_state()[1])
            out[:, layout.block("deflection")] = defl
            out[:, layout.block("deflection_rate")] = rate
            out[:, layout.block("vehicle_displacement")] = z
            out[:, layout.block("vehicle_velocity")] = zd
            out[:, layout.block("running_amplification")] = self.running_amplification()
            mass = np.array([mm.vehicle.total_mass for mm in self.models])[sims.level]
            out[:, layout.block("actuator")] = np.stack(
                [self.command, self.drive_force / mass, self.brake_force / mass], axis=1
            )
            out[:, layout.block("payload")] = self.payload[:, None]
        else:
            acc, pitch_rate = onboard_state(sims, self.acceleration)
            out[:, layout.block("body_acceleration")] = acc
            out[:, layout.block("pitch_rate")] = pitch_rate
            if self.preview_offsets.size:
                ahead = road_preview(sims, self.preview_offsets)
                out[:, layout.block("road_preview")] = ahead + self.preview_error
        out[:, layout.block("acceleration")] = self.acceleration[:, None]
        out[:, layout.position_index] = sims.x
        out[:, layout.speed_index] = sims.speed
        out *= self._obs_inv_scale
        out += self.noise
        with np.errstate(over="ignore", invalid="ignore"):
            obs = out.astype(np.float32)
        return self.guard.finite_observation(obs)

    def _gather(self, read):
        """Return ``read(simulator)`` of every row, each from its payload level's simulator."""
        return self.simulators.gather(read)

    def _simulator_of(self, row):
        """Return the simulator of episode ``row``'s payload level."""
        return self.simulators.sims[int(self.simulators.level[row])]

    def info(self) -> dict[str, np.ndarray]:
        """Return the ``info`` entries (all numeric) as fresh arrays, leading axis B."""
        sims = self.simulators
        daf = self.running_daf()
        mass = np.array([mm.vehicle.total_mass for mm in self.models])[sims.level]
        min_contact = sims.gather(lambda s: s.running.min_contact_force)
        out = {
            "time": sims.step * self.dt,
            "position": sims.x,
            "speed": sims.speed,
            "daf": daf[:, 0].copy(),
            "im": daf[:, 0] - 1.0,
            "max_dynamic_deflection": sims.gather(lambda s: s.running.dynamic_deflection[:, 0]),
            "max_static_deflection": sims.gather(lambda s: s.running.static_deflection[:, 0]),
            "lift_off": np.any(min_contact <= 0.0, axis=1),
            "daf_monitors": daf,
            "max_body_acceleration": sims.gather(lambda s: s.running.max_body_acceleration),
            "min_contact_force": min_contact,
            "im_reference": self.current_im_reference(),
            "acceleration": self.acceleration.copy(),
            "acceleration_command": self.requested.copy(),
            "drive_force": self.drive_force.copy(),
            "brake_force": self.brake_force.copy(),
            "payload": self.payload.copy(),
            "vehicle_mass": mass,
            "road_class_index": np.array([ROAD_CLASSES.index(c) for c in self.road_class]),
        }
        self.extra_info(out)
        return out

    def render_state(self, row: int) -> dict[str, Any]:
        """Return what a frame of episode ``row`` shows, with its road, payload and acceleration."""
        state = super().render_state(row)
        state["note"] = (
            f"\nroad {self.road_class[row]}, payload {self.payload[row]:g}, "
            f"acceleration {self.acceleration[row]:+.2f} m/s^2"
        )
        return state
