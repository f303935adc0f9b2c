"""``vbi/Crossing-v0``: one fixed-speed crossing of the bridge, no control."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
from gymnasium.vector import VectorEnv

from vbi_env.core.response import contact_deflections, vehicle_accelerations
from vbi_env.envs.config import CrossingConfig
from vbi_env.envs.single import VBIEnv
from vbi_env.envs.task import BatchedTask
from vbi_env.envs.vector import VBIVectorEnv

__all__ = ["CrossingEnv", "CrossingTask", "CrossingVectorEnv"]


class CrossingTask(BatchedTask):
    """The fixed-speed crossing: the defaults of :class:`~vbi_env.envs.task.BatchedTask`.

    Its vehicle may be a rigid-body one (docs/model.md §6); the observation names its DOFs
    as the v1 full observation does (:func:`~vbi_env.envs.observation.vehicle_dof_names`).
    """

    config_class = CrossingConfig

    def extra_info(self, out: dict[str, np.ndarray]) -> None:
        """Add the drive-by readings now (docs/model.md §12), as ``simulate`` records them.

        ``vehicle_acceleration`` (B, n_v): the vehicle DOF accelerations (m/s^2, rad/s^2 for a
        pitch; upward); ``contact_deflection`` (B, n): the deck deflection under each axle
        (m, downward; 0 off the deck).
        """
        sim = self.sim
        m = sim.model
        fv = m.known_vehicle_forces(sim.time, sim.accel, (sim.batch,))
        out["vehicle_acceleration"] = vehicle_accelerations(m, sim.s, sim.T, fv)
        _, deck = m.axle_positions(sim.x, sim.time, sim.direction)
        phi = m.shapes_at(deck)[0]
        out["contact_deflection"] = contact_deflections(phi, sim.s[:, m.iq])


class CrossingEnv(VBIEnv, gym.Env):
    """A truck crossing the bridge at constant speed: Monte Carlo impact-factor rollouts.

    Each episode draws a road profile from the env's seeded generator (exactly the profile
    ``vbi_env.simulate(..., seeds=[s])`` uses for seed s) and runs the crossing of
    :func:`vbi_env.simulate` one ``decision_interval`` at a time, so the final ``info["daf"]``
    equals ``simulate(...).daf[0]`` for the same seed and config.

    **Action**: ``Discrete(1)``; the only action, 0, is a no-op (``None`` is accepted too).
    Anything else raises ``ValueError``.

    **Observation**: float32 ``Box(-inf, inf, (2 n_mon + 2 n_v + 2,))``: deck deflection at
    the ``n_mon`` monitored points / ``deflection_scale``, their deflection rates /
    (``deflection_scale`` 2 pi f1), the ``n_v`` vehicle DOF displacements / 0.01 m and
    velocities / 0.1 m/s (per axle: body, then axle mass; a rigid-body vehicle: body bounce,
    body pitch (rad, / 0.01 rad and 0.1 rad/s), a trailer's pitch, then the axle hops), the
    front-axle position / deck length and the speed / 10 m/s
    (:mod:`vbi_env.envs.observation`). ``deflection_scale`` is the
    largest static deflection at the monitored points along the path (15.2 mm by default).
    ``observation_names`` names every entry.

    **Reward**: 0 (no task; use ``info``).

    **Episode end**: terminates when the last axle has left the deck and ``tail_time`` (s) has
    passed; the last step is shortened so it ends exactly there. No truncation unless
    ``max_episode_time`` (s) is set. Default: 0.1 s per step, 52 steps at 10 m/s.

    **info** (every step): ``time`` (s), ``position`` (front axle, m, 0 at the entrance),
    ``speed`` (m/s), ``daf`` (running R_D / R_S at the primary monitored point; 1.0 until the
    truck's static response at that point is non-zero), ``im`` = daf - 1,
    ``max_dynamic_deflection`` / ``max_static_deflection`` (m, primary point), ``lift_off``,
    ``daf_monitors`` (running DAF at every monitored point), ``max_body_acceleration`` (m/s^2,
    per axle, so far), ``min_contact_force`` (N, per axle, so far), and the drive-by readings
    of the vehicle as a sensor: ``vehicle_acceleration`` (m/s^2 per vehicle DOF, rad/s^2 for
    a pitch) and ``contact_deflection`` (m, the deck deflection under each axle), the values
    of ``simulate(record=("vehicle_acceleration", "contact_response"))`` at the step's end.
    On the terminal step these are the crossing's final values.

    **Config** (``gymnasium.make`` keywords; :meth:`default_config` lists the defaults):
    ``bridge``, ``vehicle`` (independent-axle or rigid-body, or a platoon of independent-axle
    vehicles), ``road``, ``speed`` (m/s, 10), ``approach_length`` (m, 0),
    ``tail_time`` (s, 0), ``monitor`` (m), ``decision_interval`` (s, 0.1, a multiple of
    ``dt``), ``max_episode_time`` (s, None) and the solver keys ``dt``, ``integrator``,
    ``modes``, ``modal_cutoff``, ``static_correction``, ``interaction``, ``initial_state``,
    ``contact``, ``rk_rtol``, ``rk_atol``.
    """

    task_class = CrossingTask


class CrossingVectorEnv(VBIVectorEnv, VectorEnv):
    """Native vector env of ``vbi/Crossing-v0`` (fixed-speed crossings, lock-step batch)."""

    task_class = CrossingTask
