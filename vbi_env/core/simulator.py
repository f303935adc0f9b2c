"""The batched, stateful crossing simulator under :func:`vbi_env.simulate` and the envs.

A :class:`Simulator` holds B crossings of one bridge and one vehicle, each with its own road
profile, kinematics and state, and advances all of them by m integrator steps per call. The
speed may change every call (``controlled=True``: a longitudinal acceleration per crossing and
interval, MODEL.md Sec. 2); with one kinematic history for the whole batch every per-step
matrix is shared, which is the fast path of the Monte Carlo study.
"""

from __future__ import annotations

import numpy as np

from vbi_env.core import kernels
from vbi_env.core.integrators import (
    ChunkStates,
    NonFiniteStateError,
    newmark_chunk,
    outputs_from_states,
    rk_merson_chunk,
)
from vbi_env.core.model import CoupledModel
from vbi_env.core.response import STATE_RECORDS, ChunkResponse, RunningMaxima, chunk_response
from vbi_env.core.road import RoadModel, RoadProfile, RoadTable

__all__ = ["KERNEL_MAX_SHARED_BATCH", "Simulator"]

#: Above this batch size a batch with shared kinematics uses the numpy GEMM path.
KERNEL_MAX_SHARED_BATCH = 16


class Simulator:
    """B crossings advanced together.

    ``x_min``/``x_max`` (m): the range of axle positions the run can reach (it sets the road
    table; positions outside it are evaluated exactly, more slowly). ``controlled``: speeds
    follow accelerations given to :meth:`advance`; otherwise each crossing keeps the speed
    given at :meth:`reset`. ``direction``: +1 drives towards increasing deck x, -1 the other
    way; positions are path coordinates (m, 0 at the entrance driven towards).
    ``moments``: False when the caller never reads bending moments (the envs): the compiled
    kernel then tracks the deflections only; the moment maxima and the moment columns of
    ``monitored`` keep their values from :meth:`reset` (the numpy path computes them anyway).
    """

    def __init__(
        self,
        model: CoupledModel,
        road_model: RoadModel,
        batch: int,
        *,
        x_min: float,
        x_max: float,
        controlled: bool = False,
        direction: int = 1,
        moments: bool = True,
    ):
        if direction not in (1, -1):
            raise ValueError(f"direction = {direction!r} is not allowed: must be 1 or -1")
        self.direction = direction
        self.moments = bool(moments)
        self.model = model
        self.road_model = road_model
        self.batch = int(batch)
        self.controlled = controlled
        self.x_min = float(x_min)
        self.x_max = float(x_max)
        B, S, n = self.batch, model.state_size, model.n_axles
        self.s = np.zeros((B, S))
        self.w_prev = np.zeros((B, S))  # Newmark predictor that continues from s (integrators)
        self.T = np.zeros((B, n))
        self.step = np.zeros(B, dtype=np.int64)
        self.x_origin = np.zeros(B)
        self.x = np.zeros(B)
        self.speed = np.zeros(B)
        self.accel = np.zeros(B)
        self.running = RunningMaxima.zeros(B, model.n_monitor, n)
        #: deflection | bending moment at the monitors at the current step, (B, 2 n_mon)
        self.monitored = np.zeros((B, 2 * model.n_monitor))
        self.roads: RoadTable | None = None
        self.last_response: ChunkResponse | None = None
        self.unilateral = model.solver.contact == "unilateral"
        self.logic_control = model.solver.initial_state == "logic-control"
        self.integrator = model.solver.integrator
        self._rk_h: float | None = None

    # ------------------------------------------------------------------ helpers
    @property
    def time(self) -> np.ndarray:
        """(B,) simulated time of each crossing (s)."""
        return self.step * self.model.dt

    def _road(self, X: np.ndarray, shared: bool) -> tuple[np.ndarray, np.ndarray]:
        if shared:
            return self.roads.evaluate(X[0])
        return self.roads.evaluate(X, per_profile=True)

    def _kinematics(self, m: int, accel, index=None, allow_shared: bool = True, ends=False):
        """x, v, t, a arrays (Bk, m+1) for the next m steps of the crossings ``index`` (all if
        None); Bk = 1 when they share their kinematics (and ``allow_shared``). ``ends``: only
        the columns of steps m-1 and m (Bk, 2), bitwise the last two of the full arrays (what
        the compiled kernel's caller needs: it computes the rest itself)."""
        dt = self.model.dt
        sl = slice(None) if index is None else index
        step = self.step[sl]
        j = np.array([m - 1, m]) if ends else np.arange(m + 1)
        if not self.controlled or accel is None:
            xo, v = self.x_origin[sl], self.speed[sl]
            shared = allow_shared and bool(
                np.all(xo == xo[0]) and np.all(v == v[0]) and np.all(step == step[0])
            )
            if shared:
                xo, v, step = xo[:1], v[:1], step[:1]
            t = (step[:, None] + j) * dt
            x = xo[:, None] + v[:, None] * t
            vv = np.broadcast_to(v[:, None], x.shape).copy()
            return x, vv, t, None, shared
        a = np.asarray(accel, dtype=float)[sl]
        x0, v0 = self.x[sl], self.speed[sl]
        shared = allow_shared and bool(
            np.all(x0 == x0[0])
            and np.all(v0 == v0[0])
            and np.all(a == a[0])
            and np.all(step == step[0])
        )
        if shared:
            x0, v0, a, step = x0[:1], v0[:1], a[:1], step[:1]
        tau = j * dt
        with np.errstate(divide="ignore", invalid="ignore"):
            t_stop = np.where(a < 0, -v0 / np.where(a < 0, a, -1.0), np.inf)
        te = np.minimum(tau[None, :], t_stop[:, None])
        x = x0[:, None] + v0[:, None] * te + 0.5 * a[:, None] * te * te
        v = np.maximum(v0[:, None] + a[:, None] * te, 0.0)
        aa = np.where(tau[None, :] < t_stop[:, None], a[:, None], 0.0)
        t = (step[:, None] + j) * dt
        return x, v, t, aa, shared

    # ------------------------------------------------------------------ reset
    def reset(
        self,
        profiles: list[RoadProfile],
        x0,
        speed,
        index=None,
    ) -> None:
        """Start crossings ``index`` (all if None) with front axle at ``x0`` (m) and ``speed``
        (m/s), vehicle at rest in static equilibrium on its road profile, bridge at rest."""
        m = self.model
        if index is None:
            idx = np.arange(self.batch)
            if len(profiles) != self.batch:
                raise ValueError(
                    f"profiles has {len(profiles)} item(s), not allowed: need one per crossing "
                    f"({self.batch})"
                )
            spacing = min(0.05, self.road_model.shortest_wavelength / 16)
            self.roads = RoadTable(profiles, self.x_min, self.x_max, spacing=spacing)
        else:
            idx = np.atleast_1d(np.asarray(index, dtype=np.intp))
            if self.roads is None:
                raise RuntimeError("reset() of all crossings must come first")
            self.roads.replace(idx, profiles)
        self.step[idx] = 0
        self.x_origin[idx] = x0
        self.x[idx] = x0
        self.speed[idx] = speed
        self.accel[idx] = 0.0
        self.running.reset(idx)
        sub = self.roads.view(idx) if index is not None else self.roads
        X = self.x[idx][:, None] - m.vehicle.axle_offsets  # (b, n)
        r, dr = sub.evaluate(X, per_profile=True)
        s = m.equilibrium_state(len(idx), r)
        if self.logic_control:
            phi, _, _, on = m.shapes_at(m.deck_position(X, self.direction))
            for i in range(m.n_axles):
                rows = np.flatnonzero(on[:, i])
                if len(rows):
                    sub_s = s[rows]
                    w_c = np.einsum("bk,bk->b", sub_s[:, m.iq], phi[rows, i])
                    m.unstretched_axle_state(sub_s, i, w_c + r[rows, i])
                    s[rows] = sub_s
        self.s[idx] = s
        coef = m.coefficients(
            self.x[idx][:, None],
            self.speed[idx][:, None],
            self.time[idx][:, None],
            None,
            self.direction,
        )
        e = m.road_forcing(r, dr, self.speed[idx])
        self.T[idx] = np.einsum("bns,bs->bn", coef.E[:, 0], s) + e
        self.w_prev[idx] = s - np.einsum("bsn,bn->bs", coef.G[:, 0], self.T[idx])
        # step-0 statics count towards the maxima (zero unless an axle starts on the deck)
        self.running.static_deflection[idx] = np.abs(coef.static_deflection[:, 0])
        self.running.static_moment[idx] = np.abs(coef.static_moment[:, 0])
        self.running.min_contact_force[idx] = m.static_loads - self.T[idx]
        self.monitored[idx] = m.monitored(s, self.T[idx], self.x[idx], self.direction)

    # ------------------------------------------------------------------ advance
    def advance(self, m_steps: int, accel=None, record=frozenset(), rows=None) -> ChunkResponse:
        """Advance crossings by ``m_steps`` steps of dt; ``accel`` (B,) m/s^2 when controlled.

        ``rows``: indices of the crossings to advance (the others stay as they are); None for
        all. Returns the requested histories of the new steps (m, B', ...) and the chunk's
        maxima, for the advanced rows only when ``rows`` is given.
        """
        if rows is not None:
            rows = np.unique(np.asarray(rows, dtype=np.intp))
            if rows.size and (rows[0] < 0 or rows[-1] >= self.batch):
                raise ValueError(
                    f"rows = {rows.tolist()!r} is not allowed: indices must be in [0, {self.batch})"
                )
            if rows.size == self.batch:
                rows = None
        if rows is not None:
            return self._advance_rows(m_steps, accel, frozenset(record), rows)
        return self._advance_all(m_steps, accel, record)

    def _advance_rows(self, m_steps, accel, record, rows) -> ChunkResponse:
        """Advance a subset of the batch: the compiled kernel works on the rows in place,
        the numpy path on a gathered sub-batch that is scattered back."""
        if accel is not None:
            accel = np.broadcast_to(np.asarray(accel, dtype=float), (self.batch,))
        if not record and self._use_kernel(shared=False):
            x, v, _, a, _ = self._kinematics(
                m_steps, accel, index=rows, allow_shared=False, ends=True
            )
            return self._advance_kernel(m_steps, accel, x, v, a, rows)
        sub = self._take(rows)
        try:
            resp = sub._advance_all(m_steps, None if accel is None else accel[rows], record)
        except NonFiniteStateError as err:
            raise NonFiniteStateError(str(err), rows[err.crossings]) from err
        self._put(rows, sub)
        return resp

    _ROW_ARRAYS = ("s", "w_prev", "T", "step", "x_origin", "x", "speed", "accel", "monitored")

    def _take(self, rows) -> Simulator:
        sub = object.__new__(Simulator)
        sub.__dict__.update(self.__dict__)
        sub.batch = len(rows)
        for name in self._ROW_ARRAYS:
            setattr(sub, name, getattr(self, name)[rows].copy())
        sub.running = self.running.take(rows)
        sub.roads = self.roads.view(rows)
        return sub

    def _put(self, rows, sub: Simulator) -> None:
        for name in self._ROW_ARRAYS:
            getattr(self, name)[rows] = getattr(sub, name)
        self.running.put(rows, sub.running)
        self._rk_h = sub._rk_h

    def _advance_all(self, m_steps: int, accel=None, record=frozenset()) -> ChunkResponse:
        model = self.model
        if m_steps < 1:
            raise ValueError(f"m_steps = {m_steps!r} is not allowed: must be >= 1")
        if self.controlled and accel is not None:
            accel = np.broadcast_to(np.asarray(accel, dtype=float), (self.batch,)).copy()
            if not np.all(np.isfinite(accel)):
                raise ValueError(f"accel = {accel.tolist()!r} is not allowed: must be finite")
        record = frozenset(record)
        if not record and self._use_kernel(shared=False):  # the kernel may take it
            x, v, t, a, shared = self._kinematics(m_steps, accel, ends=True)
            if self._use_kernel(shared):
                return self._advance_kernel(m_steps, accel, x, v, a, None)
        x, v, t, a, shared = self._kinematics(m_steps, accel)
        coef = model.coefficients(x, v, t, a, self.direction)
        e = self.roads.forcing(
            coef.positions[0] if shared else coef.positions,
            -model.contact_stiffness,
            -model.contact_damping * v[0 if shared else slice(None), :, None],
            per_profile=not shared,
        )
        r = None
        if self.logic_control:
            r, _ = self._road(coef.positions, shared)
        if self.integrator == "newmark":
            events = self._entry_events(coef, r, shared) if self.logic_control else None
            with np.errstate(invalid="ignore", over="ignore"):  # a blow-up raises below
                states = self._newmark(model, coef, e, events, record)
        else:
            s_hist, T_hist = self._rk_chunk(m_steps, accel, shared)
            Y = outputs_from_states(model, coef, s_hist, T_hist)
            states = ChunkStates(
                s_last=s_hist[-1].copy(),
                w_last=None,
                T=T_hist,
                Y_max=np.abs(Y).max(axis=0),
                Y=Y,
                s=s_hist,
                monitored=Y[-1, :, : 2 * model.n_monitor].copy(),
            )
        last = states.s_last
        self._check_finite(last, states.T[-1], m_steps)
        resp = chunk_response(model, coef, states, self.running, record)
        self.monitored = states.monitored
        self.s = last
        if states.w_last is not None:
            self.w_prev = states.w_last
        self.T = states.T[-1].copy()
        self.step += m_steps
        xe, ve = x[:, -1], v[:, -1]
        self.x = np.broadcast_to(xe, (self.batch,)).copy()
        self.speed = np.broadcast_to(ve, (self.batch,)).copy()
        if accel is not None:
            self.accel = np.broadcast_to(a[:, -2], (self.batch,)).copy()
        self.last_response = resp
        return resp

    # ------------------------------------------------------------------ compiled kernel
    def _use_kernel(self, shared: bool) -> bool:
        """The compiled per-crossing kernel: requested, or automatic for small or
        desynchronised batches (the shared-kinematics GEMM path is faster for large ones)."""
        backend = self.model.solver.backend
        if backend == "numpy" or not kernels.AVAILABLE or self.model.kernel_arrays is None:
            return False
        if self.integrator != "newmark" or self.unilateral or self.logic_control:
            return False
        return backend == "numba" or not shared or self.batch <= KERNEL_MAX_SHARED_BATCH

    def _newmark(self, model, coef, e, events, record):
        return newmark_chunk(
            model,
            coef,
            e,
            self.w_prev,
            self.T,
            unilateral=self.unilateral,
            events=events,
            keep_outputs=bool(record),
            keep_states=bool(record & STATE_RECORDS),
        )

    def _check_finite(self, s: np.ndarray, T: np.ndarray, m_steps: int, rows=None) -> None:
        good = np.all(np.isfinite(s), axis=1) & np.all(np.isfinite(T), axis=1)
        if not good.all():
            bad = np.flatnonzero(~good)
            if rows is not None:
                bad = bad[np.isin(bad, rows)]
            t0 = self.time.min()
            raise NonFiniteStateError(
                f"non-finite state in crossing(s) {bad.tolist()} between t = {t0:.6g} s and "
                f"t = {self.time.max() + m_steps * self.model.dt:.6g} s",
                bad,
            )

    def _advance_kernel(self, m_steps: int, accel, x, v, a, rows) -> ChunkResponse:
        """The compiled kernel on ``rows`` (all if None); x, v, a are the kinematics of those
        rows from :meth:`_kinematics` (at least the last two steps' columns). Nothing changes
        when a state turns non-finite."""
        model, B = self.model, self.batch
        controlled = self.controlled and accel is not None
        if controlled:
            x_start, acc = self.x, np.ascontiguousarray(accel, dtype=float)
        else:
            x_start, acc = self.x_origin, np.zeros(B)
        sel = np.arange(B) if rows is None else rows
        nb = len(sel)
        roads = self.roads
        nm, n = model.n_monitor, model.n_axles
        moments = self.moments
        nc = 2 * nm if moments else nm  # monitored outputs the kernel tracks
        chunk_max = np.empty((nb, nc + n))
        chunk_static = np.empty((nb, nc))
        chunk_min = np.empty((nb, n))
        finite = np.empty(nb, dtype=np.bool_)
        s_out = self.s.copy()
        mon_out = self.monitored.copy()
        T_new = self.T.copy()
        w_new = self.w_prev.copy()
        kernels.newmark_kernel(
            sel,
            (controlled, x_start, self.speed, acc, self.step, model.dt, m_steps, self.direction),
            model.kernel_arrays if moments else model.kernel_arrays_deflection,
            (
                roads.kernel_values,
                roads.x0,
                roads.spacing,
                roads.smooth,
                roads.amplitudes,
                roads.phases,
                roads.wavenumbers,
            ),
            (w_new, T_new, s_out, mon_out),
            (chunk_max, chunk_static, chunk_min, finite),
        )
        if not finite.all():
            self._check_finite(s_out, T_new, m_steps, rows)  # raises NonFiniteStateError
        run = self.running
        defl = chunk_max[:, :nm]
        body = chunk_max[:, nc:]
        if rows is None:  # in place on the whole batch
            np.maximum(run.dynamic_deflection, defl, out=run.dynamic_deflection)
            np.maximum(run.max_body_acceleration, body, out=run.max_body_acceleration)
            np.maximum(run.static_deflection, chunk_static[:, :nm], out=run.static_deflection)
            if moments:
                np.maximum(run.dynamic_moment, chunk_max[:, nm:nc], out=run.dynamic_moment)
                np.maximum(run.static_moment, chunk_static[:, nm:], out=run.static_moment)
            np.minimum(run.min_contact_force, chunk_min, out=run.min_contact_force)
            self.step += m_steps
            self.x[:] = x[:, -1]
            self.speed[:] = v[:, -1]
            if controlled:
                self.accel[:] = a[:, -2]
        else:
            run.dynamic_deflection[sel] = np.maximum(run.dynamic_deflection[sel], defl)
            run.max_body_acceleration[sel] = np.maximum(run.max_body_acceleration[sel], body)
            run.static_deflection[sel] = np.maximum(
                run.static_deflection[sel], chunk_static[:, :nm]
            )
            if moments:
                run.dynamic_moment[sel] = np.maximum(run.dynamic_moment[sel], chunk_max[:, nm:nc])
                run.static_moment[sel] = np.maximum(run.static_moment[sel], chunk_static[:, nm:])
            run.min_contact_force[sel] = np.minimum(run.min_contact_force[sel], chunk_min)
            self.step[sel] += m_steps
            self.x[sel] = x[:, -1]
            self.speed[sel] = v[:, -1]
            if controlled:
                self.accel[sel] = a[:, -2]
        self.s, self.T, self.w_prev, self.monitored = s_out, T_new, w_new, mon_out
        resp = ChunkResponse(
            max_deflection=defl,
            max_body_acceleration=body,
            min_contact_force=chunk_min,
        )
        self.last_response = resp
        return resp

    def _entry_events(self, coef, r, shared):
        """Logic-control: reset each axle to unstretched springs on the step it enters."""
        on = coef.on_deck  # (Bk, m+1, n)
        entered = on[:, 1:] & ~on[:, :-1]  # (Bk, m, n)
        if not entered.any():
            return None
        model = self.model
        steps = set((np.flatnonzero(entered.any(axis=(0, 2))) + 1).tolist())

        def events(j, s, T):
            if j not in steps:
                return None
            hit = set()
            for i in np.flatnonzero(entered[:, j - 1].any(axis=0)):
                rows = np.arange(s.shape[0]) if shared else np.flatnonzero(entered[:, j - 1, i])
                bk = np.zeros(len(rows), dtype=int) if shared else rows
                sub = s[rows]
                w_c = np.einsum("bk,bk->b", sub[:, model.iq], coef.phi[bk, j, i])
                model.unstretched_axle_state(sub, i, w_c + r[rows, j, i])
                s[rows] = sub
                hit.update(rows.tolist())
            return np.array(sorted(hit), dtype=np.intp)

        events.steps = steps
        return events

    def _rk_chunk(self, m_steps: int, accel, shared: bool):
        dt = self.model.dt
        if not self.controlled or accel is None:
            xo, v, st = self.x_origin, self.speed, self.step
            if shared:
                xo, v, st = xo[:1], v[:1], st[:1]

            def kin(tau):
                t = st * dt + tau
                return xo + v * t, v, t, None
        else:
            a = accel[:1] if shared else accel
            x0 = self.x[:1] if shared else self.x
            v0 = self.speed[:1] if shared else self.speed
            st = self.step[:1] if shared else self.step
            with np.errstate(divide="ignore", invalid="ignore"):
                t_stop = np.where(a < 0, -v0 / np.where(a < 0, a, -1.0), np.inf)

            def kin(tau):
                te = np.minimum(tau, t_stop)
                return (
                    x0 + v0 * te + 0.5 * a * te * te,
                    np.maximum(v0 + a * te, 0.0),
                    st * dt + tau,
                    np.where(tau < t_stop, a, 0.0),
                )

        def road_flat(X):
            r, dr = self._road(X[:, None, :], shared)
            return r[:, 0], dr[:, 0]

        s_hist, T_hist, self._rk_h = rk_merson_chunk(
            self.model, self.s, kin, road_flat, m_steps, h0=self._rk_h, direction=self.direction
        )
        return s_hist, T_hist

    # ------------------------------------------------------------------ observation helpers
    def deck_state(self) -> tuple[np.ndarray, np.ndarray]:
        """Deflection (m, downward) and its rate (m/s) at the monitored points, (B, n_mon)."""
        m = self.model
        return self.monitored[:, : m.n_monitor].copy(), self.s[:, m.iqd] @ m.velocity_rows.T

    def vehicle_state(self) -> tuple[np.ndarray, np.ndarray]:
        """Vehicle DOF displacements (m, upward) and velocities (m/s), (B, nv)."""
        m = self.model
        return self.s[:, m.iz].copy(), self.s[:, m.izd].copy()
