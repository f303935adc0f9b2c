"""The per-crossing state of a batch, as one object that can be sliced and written back.

What a :class:`~vbi_env.core.Simulator` carries between calls: a subset of rows is advanced
on a copy (:meth:`CrossingStates.take`) that is written back (:meth:`CrossingStates.put`).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from vbi_env.core.integrators import NonFiniteStateError
from vbi_env.core.kinematics import constant_acceleration, constant_speed, stop_time
from vbi_env.core.model import CoupledModel
from vbi_env.core.response import RunningMaxima

__all__ = ["CrossingStates"]


def _same(*arrays: np.ndarray) -> bool:
    """Whether every array (B,) holds one value B times (trivially so for B = 1)."""
    if len(arrays[0]) == 1:
        return True
    return all(bool((a == a[0]).all()) for a in arrays)


@dataclass
class CrossingStates:
    """State of B crossings (arrays with leading axis B, SI units).

    Attributes
    ----------
    s : numpy.ndarray
        (B, S) states [q, q', z, z'] (modal coordinates, vehicle DOFs from static
        equilibrium, m and m/s).
    w_prev : numpy.ndarray
        (B, S) the Newmark predictor that continues from ``s`` (:mod:`vbi_env.core.model`).
    T : numpy.ndarray
        (B, n) dynamic tyre forces (N, extension positive).
    step : numpy.ndarray
        (B,) integrator steps taken (int64); time = step dt.
    x_origin : numpy.ndarray
        (B,) front-axle path position at step 0 (m): constant-speed positions are measured
        from it.
    x, speed, accel : numpy.ndarray
        (B,) front-axle path position (m), speed (m/s) and the acceleration in effect over the
        last interval (m/s^2).
    monitored : numpy.ndarray
        (B, 2 n_mon) deflection (m) | bending moment (N m) at the monitors at this step.
    running : RunningMaxima
        Extremes accumulated since the crossing started.
    """

    s: np.ndarray
    w_prev: np.ndarray
    T: np.ndarray
    step: np.ndarray
    x_origin: np.ndarray
    x: np.ndarray
    speed: np.ndarray
    accel: np.ndarray
    monitored: np.ndarray
    running: RunningMaxima

    #: the per-row arrays (every field but ``running``)
    ROW_ARRAYS = ("s", "w_prev", "T", "step", "x_origin", "x", "speed", "accel", "monitored")
    #: the arrays that must stay finite for a crossing to run
    NUMERICAL = ("s", "w_prev", "T", "monitored")

    @classmethod
    def zeros(cls, model: CoupledModel, batch: int) -> CrossingStates:
        """B crossings at step 0, everything zero (the running minima at +inf)."""
        S, n = model.state_size, model.n_axles
        return cls(
            s=np.zeros((batch, S)),
            w_prev=np.zeros((batch, S)),
            T=np.zeros((batch, n)),
            step=np.zeros(batch, dtype=np.int64),
            x_origin=np.zeros(batch),
            x=np.zeros(batch),
            speed=np.zeros(batch),
            accel=np.zeros(batch),
            monitored=np.zeros((batch, 2 * model.n_monitor)),
            running=RunningMaxima.zeros(batch, model.n_monitor, n),
        )

    @property
    def batch(self) -> int:
        """Number of crossings B."""
        return len(self.step)

    def take(self, rows: np.ndarray) -> CrossingStates:
        """Copy the rows ``rows`` (a sub-batch to advance and :meth:`put` back)."""
        arrays = {name: getattr(self, name)[rows].copy() for name in self.ROW_ARRAYS}
        return CrossingStates(**arrays, running=self.running.take(rows))

    def put(self, rows: np.ndarray, other: CrossingStates) -> None:
        """Write ``other`` (from :meth:`take`) back into the rows ``rows``."""
        for name in self.ROW_ARRAYS:
            getattr(self, name)[rows] = getattr(other, name)
        self.running.put(rows, other.running)

    def finite(self, rows: np.ndarray) -> np.ndarray:
        """(len(rows),) True where the numerical state of the row is finite."""
        ok = np.ones(len(rows), dtype=bool)
        for name in self.NUMERICAL:
            ok &= np.isfinite(getattr(self, name)[rows]).all(axis=1)
        return ok

    def park(self, rows: np.ndarray, static_loads: np.ndarray) -> None:
        """Put rows ``rows`` at rest on their static loads.

        Zero state, predictor, forces and monitored outputs; the tyres' smallest compression
        is their static load ``static_loads`` (N).
        """
        for name in self.NUMERICAL:
            getattr(self, name)[rows] = 0.0
        self.running.min_contact_force[rows] = static_loads

    def check_finite(self, s, T, m_steps: int, dt: float, rows=None) -> None:
        """Raise :class:`NonFiniteStateError` where a new state is not finite.

        It names the crossings (of ``rows``, all if None) whose new state ``s`` (B, S) or
        forces ``T`` (B, n) are not finite; the message gives the time span of the chunk of
        ``m_steps`` steps of ``dt`` (s) that starts now.
        """
        good = np.all(np.isfinite(s), axis=1) & np.all(np.isfinite(T), axis=1)
        if not good.all():
            bad = np.flatnonzero(~good)
            if rows is not None:
                bad = bad[np.isin(bad, rows)]
            time = self.step * dt
            raise NonFiniteStateError(
                f"non-finite state in crossing(s) {bad.tolist()} between t = {time.min():.6g} s "
                f"and t = {time.max() + m_steps * dt:.6g} s",
                bad,
            )

    def kinematics(
        self, m: int, dt: float, accel=None, index=None, allow_shared: bool = True, ends=False
    ):
        """Return x, v, t, a (Bk, m+1) of the next m steps of the crossings, and ``shared``.

        For the crossings ``index`` (all if None); Bk = 1 when they have the same kinematics
        (and ``allow_shared``). ``accel`` (B,) m/s^2 under speed control, None at constant
        speed (a is then None). ``ends``: only the columns of steps m-1 and m (Bk, 2),
        bitwise the last two of the full arrays (what the compiled kernel's caller needs).
        The motion law is :mod:`vbi_env.core.kinematics`.
        """
        sl = slice(None) if index is None else index
        step = self.step[sl]
        j = np.array([m - 1, m]) if ends else np.arange(m + 1)
        if accel is None:
            xo, v = self.x_origin[sl], self.speed[sl]
            shared = allow_shared and _same(xo, v, step)
            if shared:
                xo, v, step = xo[:1], v[:1], step[:1]
            t = (step[:, None] + j) * dt
            x = constant_speed(xo[:, None], v[:, None], t)
            vv = np.broadcast_to(v[:, None], x.shape).copy()
            return x, vv, t, None, shared
        a = np.asarray(accel, dtype=float)[sl]
        x0, v0 = self.x[sl], self.speed[sl]
        shared = allow_shared and _same(x0, v0, a, step)
        if shared:
            x0, v0, a, step = x0[:1], v0[:1], a[:1], step[:1]
        tau = j * dt
        x, v, aa = constant_acceleration(
            x0[:, None], v0[:, None], a[:, None], tau[None, :], stop_time(v0, a)[:, None]
        )
        t = (step[:, None] + j) * dt
        return x, v, t, aa, shared
