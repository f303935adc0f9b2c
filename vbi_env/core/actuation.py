"""The actuator sub-intervals of a decision interval, planned in one compiled call (numba).

A control task holds a requested acceleration over its decision interval and passes it through
the truck's :class:`~vbi_env.core.actuator.LongitudinalActuator` every actuator interval h: the
actuator advances over h, its achieved acceleration (limited so that the speed stays within
[v_min, v_max]) is held by the crossing over h, and where the front axle passes the exit point
in a sub-interval, the episode's end step is fixed. None of it reads the bridge's response
(the actuator sees the speed only, which follows from the held accelerations), so every
sub-interval is planned before the bridge advances, and the bridge then advances over all of
them in one call (:meth:`vbi_env.core.Simulator.advance_piecewise`).

At the speed floor v_min one of two rules (``release``; the envs' ``speed_floor``): *clip*
(``"clip"``, the v1 ids) limits the achieved acceleration to (v_min - v) / h and leaves the
actuator state as its step left it (the brakes stay applied while the speed holds);
*release* (``"release"``, the v2 ids: the speed-floor governor) lands the truck on v_min too,
but sets the actuator to the forces that do it: the net tyre force N = m a + R(v) (R the
rolling, drag and grade resistance, N), drive max(N, 0), brake max(-N, 0), command a. At the
floor a = 0: the brakes are released (none on a level road) and the drive holds the
resistance, so m a = F_drive - F_brake - R holds in every sub-interval.

:func:`plan_sub_intervals` is the compiled form of that plan: per row and sub-interval the
same operations, in the same order, as :meth:`LongitudinalActuator.step`, the speed limits,
the exit search and :func:`~vbi_env.core.kinematics.constant_acceleration`, so that it gives
the numpy path's floats bit for bit (``tests/envs/test_v1_planner.py``; compiled without
fast-math: no reassociation, no fused multiply-adds). Without numba the caller runs the numpy
path.
"""

from __future__ import annotations

import numpy as np

try:  # numba is an optional accelerator, never a requirement of the core
    import numba

    AVAILABLE = True
except ImportError:  # pragma: no cover - exercised where numba is absent
    numba = None
    AVAILABLE = False

__all__ = ["AVAILABLE", "plan_sub_intervals"]


def _plan(
    n_sub,
    sub_steps,
    dt,
    live0,
    x,
    v,
    k,
    end_step,
    exit_step,
    exit_position,
    tail_steps,
    never,
    min_speed,
    max_speed,
    release,
    requested,
    command,
    drive,
    brake,
    achieved,
    mass,
    rolling,
    drag,
    grade,
    drive_gain,
    brake_gain,
    max_jerk,
    accel_out,
    steps_out,
    x_out,
    v_out,
):
    """Plan up to ``n_sub`` sub-intervals of every row in place; return how many ran.

    ``live0`` (B,) rows that take part (not frozen or doomed); ``x``, ``v``, ``k`` (B,) the
    front axle's position (m), speed (m/s) and integrator step; ``end_step``, ``exit_step``
    (B,) int64, updated where the exit falls in a sub-interval (``never``: not yet known);
    ``release`` the speed-floor rule (False: clip, True: the governor releases the brake, see
    the module docstring); ``command``, ``drive``, ``brake``, ``achieved`` (B,) the actuator
    state, updated for every row and sub-interval it is live; ``mass``, ``rolling``
    (C_rr m g cos grade), ``drag`` (1/2 rho C_d A), ``grade`` (m g sin grade) per row (its
    payload level's actuator); ``drive_gain``, ``brake_gain`` the lags' 1 - exp(-h / tau)
    and ``max_jerk`` (m/s^3) per row too. Writes ``accel_out``, ``steps_out`` (B, n_sub) and
    ``x_out``, ``v_out`` (B, n_sub + 1).
    """
    nrows = x.shape[0]
    h = sub_steps * dt
    ran = 0
    for j in range(n_sub):
        any_live = False
        for b in range(nrows):
            if live0[b] and k[b] < end_step[b]:
                any_live = True
        if not any_live:
            break
        ran = j + 1
        for b in range(nrows):
            x0, v0, k0 = x[b], v[b], k[b]
            x_out[b, j] = x0
            v_out[b, j] = v0
            accel_out[b, j] = 0.0
            steps_out[b, j] = 0
            if not (live0[b] and k0 < end_step[b]):
                continue
            # LongitudinalActuator.step over h (the same operations in the same order)
            m = mass[b]
            step_limit = max_jerk[b] * h
            du = requested[b] - command[b]
            du = min(max(du, -step_limit), step_limit)
            c = command[b] + du
            resist = rolling[b] + drag[b] * v0 * v0 + grade[b]
            force = m * c + resist
            d_drive = (max(force, 0.0) - drive[b]) * drive_gain[b]
            d_brake = (max(-force, 0.0) - brake[b]) * brake_gain[b]
            change = abs(d_drive - d_brake)
            limit = m * step_limit
            scale = limit / (change if change > 0 else 1.0) if change > limit else 1.0
            dr = drive[b] + d_drive * scale
            br = brake[b] + d_brake * scale
            if v0 > 0.0:
                a = (dr - br - resist) / m
            else:
                a = max(dr - br - grade[b] - rolling[b], 0.0) / m
            if v0 + a * h < 0.0:
                a = -v0 / h
            # the speed stays within [min_speed, max_speed] (every episode ends)
            low = (min_speed - v0) / h
            if release and a < low:
                # the speed-floor governor: the forces that land the truck on min_speed
                a = min(low, (max_speed - v0) / h)
                net = m * a + resist
                c = a
                dr = max(net, 0.0)
                br = max(-net, 0.0)
            else:
                a = min(max(a, low), (max_speed - v0) / h)
            command[b] = c
            drive[b] = dr
            brake[b] = br
            achieved[b] = a
            accel_out[b, j] = a
            # the exit search of the sub-interval (vbi_env.envs.sub_intervals._schedule)
            t_stop = -v0 / a if a < 0 else np.inf
            reach = x0 + max(v0, v0 + a * h) * h
            if exit_step[b] == never and reach >= exit_position - 1e-6:
                for i in range(1, sub_steps + 1):
                    te = min(i * dt, t_stop)
                    if x0 + v0 * te + 0.5 * a * te * te >= exit_position:
                        exit_step[b] = k0 + i
                        end_step[b] = exit_step[b] + tail_steps
                        break
            n = min(max(end_step[b] - k0, 0), sub_steps)
            steps_out[b, j] = n
            if n > 0:
                te = min(n * dt, t_stop)
                x[b] = x0 + v0 * te + 0.5 * a * te * te
                v[b] = max(v0 + a * te, 0.0)
                k[b] = k0 + n
        for b in range(nrows):
            x_out[b, j + 1] = x[b]
            v_out[b, j + 1] = v[b]
    return ran


plan_sub_intervals = numba.njit(cache=True, nogil=True)(_plan) if AVAILABLE else _plan
