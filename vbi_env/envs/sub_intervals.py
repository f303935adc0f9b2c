"""The actuator sub-intervals of a v1 decision step, planned before the bridge advances.

A v1 task holds the requested acceleration over its decision interval and passes it through
the truck's actuator every ``actuator_interval``; the achieved acceleration, limited to the
speed range, is held over the sub-interval, and the episode's exit step is found where the
front axle passes the exit point (docs/model.md §9). None of it reads the bridge's response,
so :func:`plan_sub_intervals` plans every sub-interval first (in one compiled call,
:mod:`vbi_env.core.actuation`, or on the numpy path below, its twin bit for bit) and the task
then advances the bridge over all of them at once (``Simulator.advance_piecewise``).
"""

from __future__ import annotations

import numpy as np

from vbi_env.core import actuation
from vbi_env.core.actuator import ActuatorState, LongitudinalActuator
from vbi_env.core.kinematics import constant_acceleration, stop_time

__all__ = ["NEVER", "actuator_constants", "plan_sub_intervals"]

#: an exit or end step not known yet
NEVER = np.iinfo(np.int64).max // 4


def actuator_constants(actuators: list[LongitudinalActuator], h: float) -> np.ndarray:
    """Return each payload level's actuator constants as the compiled planner reads them.

    (7, levels): mass (kg), rolling force (N), drag coefficient 1/2 rho C_d A (kg/m), grade
    force (N), the drive and brake lags' gains over a sub-interval of ``h`` (s) and the jerk
    limit (m/s^3).
    """
    return np.array(
        [
            (
                act.mass,
                act.rolling_force(),
                0.5 * act.air_density * act.drag_area,
                act.grade_force(),
                -np.expm1(-h / act.drive_time_constant),
                -np.expm1(-h / act.brake_time_constant),
                act.max_jerk,
            )
            for act in actuators
        ]
    ).T


def _actuate(task, live: np.ndarray, v: np.ndarray, h: float) -> np.ndarray:
    """Advance the actuators of ``live`` rows by h (s); return the held accelerations (B,).

    The speed stays within [``min_speed``, ``max_speed``]; at the floor ``speed_floor``
    decides: ``"clip"`` limits the acceleration alone, ``"release"`` (the speed-floor
    governor, :mod:`vbi_env.core.actuation`) sets the actuator to the forces that land the
    truck on ``min_speed``: net N = m a + R(v), drive max(N, 0), brake max(-N, 0), command a.
    """
    c = task.config
    release = c.speed_floor == "release"
    a = np.zeros(task.batch)
    for k, _, rows in task.simulators.groups(np.flatnonzero(live)):
        act = task.actuators[k]
        state = ActuatorState(
            command=task.command[rows],
            drive_force=task.drive_force[rows],
            brake_force=task.brake_force[rows],
            speed=v[rows],
            acceleration=task.acceleration[rows],
        )
        new = act.step(state, task.requested[rows], h)
        # the speed stays within [min_speed, max_speed] (every episode ends)
        low = (c.min_speed - v[rows]) / h
        acc = np.clip(new.acceleration, low, (c.max_speed - v[rows]) / h)
        command, drive, brake = new.command, new.drive_force, new.brake_force
        floor = new.acceleration < low
        if release and floor.any():  # the governor: the forces that land on min_speed
            net = act.mass * acc + act.resistance(v[rows])
            command = np.where(floor, acc, command)
            drive = np.where(floor, np.maximum(net, 0.0), drive)
            brake = np.where(floor, np.maximum(-net, 0.0), brake)
        task.command[rows] = command
        task.drive_force[rows] = drive
        task.brake_force[rows] = brake
        task.acceleration[rows] = acc
        a[rows] = acc
    return a


def _schedule(task, x0, v0, k0, accel, live) -> np.ndarray:
    """Integrator steps (B,) of this sub-interval; finds the exit step where it falls in it."""
    m = task.sub_steps
    span = m * task.dt
    reach = x0 + np.maximum(v0, v0 + accel * span) * span
    unknown = (task.exit_step == NEVER) & live & (reach >= task.exit_position - 1e-6)
    if unknown.any():
        rows = np.flatnonzero(unknown)
        a = accel[rows]
        x, _, _ = constant_acceleration(x0[rows, None], v0[rows, None], a[:, None], task._tau)
        hit = x >= task.exit_position
        found = hit.any(axis=1)
        if found.any():
            r = rows[found]
            task.exit_step[r] = k0[r] + np.argmax(hit[found], axis=1) + 1
            task.end_step[r] = task.exit_step[r] + task.tail_steps
    m_row = np.minimum(np.maximum(task.end_step - k0, 0), m)
    m_row[~live] = 0
    return m_row


def plan_sub_intervals(task, still, x, v, k) -> list[tuple[np.ndarray, ...]]:
    """Actuate and schedule the decision's sub-intervals before anything advances.

    Per sub-interval (x0, x1, v0, v1, a, m_row), (B,) each: the front axle's position (m)
    and speed (m/s) at its start and end, the held acceleration (m/s^2) and the integrator
    steps of each row; the ends are what the simulator's kinematics gives after m_row
    steps. Stops at the first sub-interval in which no row is live.
    """
    if actuation.AVAILABLE:
        return _plan_compiled(task, still, x, v, k)
    h = task.sub_steps * task.dt
    out = []
    for _ in range(task.n_sub):
        live = ~still & (k < task.end_step)
        if not live.any():
            break
        a = _actuate(task, live, v, h)
        m_row = _schedule(task, x, v, k, a, live)
        x1, v1 = x.copy(), v.copy()
        go = np.flatnonzero(m_row > 0)
        if go.size:
            tau = m_row[go] * task.dt
            xe, ve, _ = constant_acceleration(x[go], v[go], a[go], tau, stop_time(v[go], a[go]))
            x1[go], v1[go] = xe, ve
        out.append((x, x1, v, v1, a, m_row))
        x, v, k = x1, v1, k + m_row
    return out


def _plan_compiled(task, still, x, v, k) -> list[tuple[np.ndarray, ...]]:
    """:func:`plan_sub_intervals` in one compiled call (:mod:`vbi_env.core.actuation`)."""
    B, n_sub = task.batch, task.n_sub
    accel = np.zeros((B, n_sub))
    steps = np.zeros((B, n_sub), dtype=np.int64)
    xs, vs = np.zeros((B, n_sub + 1)), np.zeros((B, n_sub + 1))
    x, v, k = x.astype(float), v.astype(float), k.astype(np.int64)
    constants = task.actuator_constants[:, task.simulators.level]
    c = task.config
    ran = actuation.plan_sub_intervals(
        n_sub,
        task.sub_steps,
        task.dt,
        ~still,
        x,
        v,
        k,
        task.end_step,
        task.exit_step,
        float(task.exit_position),
        int(task.tail_steps),
        NEVER,
        float(c.min_speed),
        float(c.max_speed),
        c.speed_floor == "release",
        task.requested,
        task.command,
        task.drive_force,
        task.brake_force,
        task.acceleration,
        *constants,
        accel,
        steps,
        xs,
        vs,
    )
    return [
        (xs[:, j], xs[:, j + 1], vs[:, j], vs[:, j + 1], accel[:, j], steps[:, j])
        for j in range(ran)
    ]
