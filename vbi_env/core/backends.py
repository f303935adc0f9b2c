"""How a :class:`~vbi_env.core.Simulator` advances its crossings: the backend it picks once.

- :class:`NumpyBackend`: the numpy integrators on the whole batch or a gathered sub-batch,
  Newmark (:func:`~vbi_env.core.integrators.newmark_chunk`; one set of per-step matrices when
  the crossings share their kinematics, per-crossing matrices otherwise) or RK-Merson
  (:func:`~vbi_env.core.integrators.rk_merson_chunk`), as the solver config says;
- :class:`KernelBackend`: the same plus the compiled per-crossing Newmark kernel
  (:mod:`vbi_env.core.kernels`), in place on the rows it advances. It cannot record
  histories, and (``backend="auto"``) a large batch with shared kinematics is faster on the
  numpy GEMM path: those chunks take the numpy path.

:func:`choose_backend` makes the choice from the model, the solver config and the batch size.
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
from vbi_env.core.kinematics import constant_acceleration, constant_speed, stop_time
from vbi_env.core.model import CoupledModel
from vbi_env.core.response import STATE_RECORDS, ChunkResponse, chunk_response
from vbi_env.core.road import RoadTable
from vbi_env.core.states import CrossingStates, _same

__all__ = ["KERNEL_MAX_SHARED_BATCH", "KernelBackend", "NumpyBackend", "choose_backend"]

#: Above this batch size a batch with shared kinematics uses the numpy GEMM path.
KERNEL_MAX_SHARED_BATCH = 16


def _road(roads: RoadTable, X: np.ndarray, shared: bool) -> tuple[np.ndarray, np.ndarray]:
    if shared:
        return roads.evaluate(X[0])
    return roads.evaluate(X, per_profile=True)


class NumpyBackend:
    """The numpy integrators (Newmark or RK-Merson, chosen once from ``model.solver``).

    Parameters
    ----------
    model : CoupledModel
        The discretised model.
    direction : int
        +1 towards increasing deck x, -1 the other way.
    """

    name = "numpy"

    def __init__(self, model: CoupledModel, direction: int):
        self.model = model
        self.direction = direction
        self.unilateral = model.solver.contact == "unilateral"
        self.logic_control = model.solver.initial_state == "logic-control"
        self.integrator = model.solver.integrator
        self._chunk = self._newmark if self.integrator == "newmark" else self._rk_merson
        self._rk_h: float | None = None  # RK-Merson's last sub-step, carried between calls

    def advance(
        self,
        states: CrossingStates,
        roads: RoadTable,
        m_steps: int,
        accel,
        record: frozenset,
        rows=None,
    ) -> ChunkResponse:
        """Advance rows ``rows`` (all if None) of ``states`` by ``m_steps`` steps.

        Parameters
        ----------
        states : CrossingStates
            The crossings' state, updated in place (nothing changes when it raises
            :class:`NonFiniteStateError`).
        roads : RoadTable
            Their road profiles (one row per crossing).
        m_steps : int
            Integrator steps (>= 1).
        accel : numpy.ndarray or None
            (B,) longitudinal accelerations (m/s^2) held over the steps; None: constant speed.
        record : frozenset of str
            Histories to return.
        rows : numpy.ndarray, optional
            Sorted unique indices of the crossings to advance; None for all.

        Returns
        -------
        ChunkResponse
            The chunk's maxima and requested histories, for the advanced rows.
        """
        resp = self._compiled(states, roads, m_steps, accel, record, rows)
        if resp is not None:
            return resp
        if rows is None:
            return self._advance(states, roads, m_steps, accel, record)
        sub = states.take(rows)  # gathered, advanced and put back
        try:
            resp = self._advance(
                sub, roads.view(rows), m_steps, None if accel is None else accel[rows], record
            )
        except NonFiniteStateError as err:
            raise NonFiniteStateError(str(err), rows[err.crossings]) from err
        states.put(rows, sub)
        return resp

    def advance_piecewise(
        self, states: CrossingStates, roads: RoadTable, steps, accel: np.ndarray, rows=None
    ) -> ChunkResponse:
        """Advance rows ``rows`` (all if None) by segments of piecewise-constant acceleration.

        ``steps`` (n_seg,) are the integrator steps of each segment (>= 1; a 0 ends them) and
        ``accel`` (B, n_seg) the acceleration (m/s^2) held over each. The same, bit for bit, as
        one :meth:`advance` per segment (what the numpy path runs), and as atomic as one: nothing
        changes when it raises :class:`NonFiniteStateError`. The compiled kernel runs every
        segment in one call. Returns the extremes over all segments (no histories).
        """
        steps = [int(m) for m in steps]
        steps = steps[: steps.index(0)] if 0 in steps else steps
        resp = self._compiled_piecewise(states, roads, steps, accel, rows)
        if resp is not None:
            return resp
        every = np.arange(states.batch) if rows is None else rows
        saved = states.take(every)
        out: ChunkResponse | None = None
        try:
            for seg, m in enumerate(steps):
                part = self.advance(states, roads, m, accel[:, seg], frozenset(), rows)
                out = part if out is None else _extremes(out, part)
        except NonFiniteStateError:
            states.put(every, saved)
            raise
        return out

    def _compiled(self, states, roads, m_steps, accel, record, rows) -> ChunkResponse | None:
        """Run the compiled path; None where there is none or it does not take the chunk."""
        return None

    def _compiled_piecewise(self, states, roads, steps, accel, rows) -> ChunkResponse | None:
        """Run all segments on the compiled path; None where it does not take them."""
        return None

    def _advance(self, states, roads, m_steps, accel, record) -> ChunkResponse:
        model = self.model
        x, v, t, a, shared = states.kinematics(m_steps, model.dt, accel)
        coef = model.coefficients(x, v, t, a, self.direction)
        chunk = self._chunk(states, roads, coef, v, shared, m_steps, accel, record)
        last = chunk.s_last
        states.check_finite(last, chunk.T[-1], m_steps, model.dt)
        road_r = None
        if "contact_response" in record:  # the road under the axles (drive-by record)
            road_r, _ = _road(roads, coef.positions[:, 1:], shared)
        resp = chunk_response(model, coef, chunk, states.running, record, road_r)
        B = states.batch
        states.monitored = chunk.monitored
        states.s = last
        if chunk.w_last is not None:
            states.w_prev = chunk.w_last
        states.T = chunk.T[-1].copy()
        states.step += m_steps
        states.x = np.broadcast_to(x[:, -1], (B,)).copy()
        states.speed = np.broadcast_to(v[:, -1], (B,)).copy()
        if accel is not None:
            states.accel = np.broadcast_to(a[:, -2], (B,)).copy()
        return resp

    def _newmark(self, states, roads, coef, v, shared, m_steps, accel, record) -> ChunkStates:
        model = self.model
        e = roads.forcing(
            coef.positions[0] if shared else coef.positions,
            -model.contact_stiffness,
            -model.contact_damping * (coef.axle_speed[0] if shared else coef.axle_speed),
            per_profile=not shared,
        )
        events = None
        if self.logic_control:
            r, _ = _road(roads, coef.positions, shared)
            events = self._entry_events(coef, r, shared)
        with np.errstate(invalid="ignore", over="ignore"):  # a blow-up raises in the caller
            return newmark_chunk(
                model,
                coef,
                e,
                states.w_prev,
                states.T,
                unilateral=self.unilateral,
                events=events,
                keep_outputs=bool(record),
                keep_states=bool(record & STATE_RECORDS),
            )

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

    def _rk_merson(self, states, roads, coef, v, shared, m_steps, accel, record) -> ChunkStates:
        model = self.model
        dt = model.dt
        if accel is None:
            xo, vc, st = states.x_origin, states.speed, states.step
            if shared:
                xo, vc, st = xo[:1], vc[:1], st[:1]

            def kin(tau):
                t = st * dt + tau
                return constant_speed(xo, vc, t), vc, t, None
        else:
            a = accel[:1] if shared else accel
            x0 = states.x[:1] if shared else states.x
            v0 = states.speed[:1] if shared else states.speed
            st = states.step[:1] if shared else states.step
            t_stop = stop_time(v0, a)

            def kin(tau):
                x, vv, aa = constant_acceleration(x0, v0, a, tau, t_stop)
                return x, vv, st * dt + tau, aa

        def road_flat(X):
            r, dr = _road(roads, X[:, None, :], shared)
            return r[:, 0], dr[:, 0]

        s_hist, T_hist, self._rk_h = rk_merson_chunk(
            model, states.s, kin, road_flat, m_steps, h0=self._rk_h, direction=self.direction
        )
        Y = outputs_from_states(model, coef, s_hist, T_hist)
        return ChunkStates(
            s_last=s_hist[-1].copy(),
            w_last=None,
            T=T_hist,
            Y_max=np.abs(Y).max(axis=0),
            Y=Y,
            s=s_hist,
            monitored=Y[-1, :, : 2 * model.n_monitor].copy(),
        )


class KernelBackend(NumpyBackend):
    """The numpy backend plus the compiled per-crossing Newmark kernel for the chunks it takes.

    The kernel works in place on the rows it advances; it cannot record histories, and
    (unless ``when_shared``) chunks whose crossings share their kinematics go to the numpy
    GEMM path.

    Parameters
    ----------
    model : CoupledModel
        The discretised model (linear contact, the trapezoidal start, the Newmark rule).
    direction : int
        +1 towards increasing deck x, -1 the other way.
    moments : bool
        False: the kernel tracks the deflections only (the moment maxima and the moment
        columns of ``monitored`` keep their values).
    when_shared : bool
        Whether the kernel also takes chunks whose crossings share their kinematics.
    """

    name = "kernel"

    def __init__(self, model: CoupledModel, direction: int, moments: bool, when_shared: bool):
        super().__init__(model, direction)
        self.moments = moments
        self.when_shared = when_shared
        self._arrays = model.kernel_arrays if moments else model.kernel_arrays_deflection

    def _compiled(self, states, roads, m_steps, accel, record, rows) -> ChunkResponse | None:
        if record:
            return None
        dt = self.model.dt
        if rows is not None:
            x, v, _, a, _ = states.kinematics(
                m_steps, dt, accel, index=rows, allow_shared=False, ends=True
            )
        else:
            x, v, _, a, shared = states.kinematics(m_steps, dt, accel, ends=True)
            if shared and not self.when_shared:
                return None
        B = states.batch
        if accel is not None:
            held = np.ascontiguousarray(accel, dtype=float)[None]
            starts = (states.x[None], states.speed[None], held)
        else:
            starts = (states.x_origin[None], states.speed[None], np.zeros((1, B)))
        ends = (x[:, -1], v[:, -1], None if a is None else a[:, -2])
        return self._kernel(
            states, roads, np.array([m_steps]), starts, ends, accel is not None, rows
        )

    def _compiled_piecewise(self, states, roads, steps, accel, rows) -> ChunkResponse | None:
        """All segments in one kernel call, where each would have taken the kernel alone.

        Each segment starts from the kinematics (position, speed) the previous one ends with,
        computed as :meth:`CrossingStates.kinematics` computes them between calls.
        """
        dt, B = self.model.dt, states.batch
        sel = np.arange(B) if rows is None else rows
        n_seg = len(steps)
        x_start, v_start = np.zeros((n_seg, B)), np.zeros((n_seg, B))
        acc = np.zeros((n_seg, B))
        x0, v0, step = states.x[sel], states.speed[sel], states.step[sel]
        a_end = None
        for seg, m in enumerate(steps):
            a = np.ascontiguousarray(accel[sel, seg], dtype=float)
            if rows is None and not self.when_shared and _same(x0, v0, a, step):
                return None  # the numpy GEMM path takes a shared chunk: segment by segment
            x_start[seg, sel], v_start[seg, sel], acc[seg, sel] = x0, v0, a
            # CrossingStates.kinematics(..., ends=True) at tau = (m - 1) dt and m dt
            t_stop = stop_time(v0, a)
            before = (m - 1) * dt
            x0, v0, _ = constant_acceleration(x0, v0, a, m * dt, t_stop)
            a_end = np.where(before < t_stop, a, 0.0)
            step = step + m
        seg_steps = np.array(steps, dtype=np.int64)
        return self._kernel(
            states, roads, seg_steps, (x_start, v_start, acc), (x0, v0, a_end), True, rows
        )

    def _kernel(self, states, roads, seg_steps, starts, ends, controlled, rows) -> ChunkResponse:
        """Run the compiled kernel on ``rows`` (all if None) over the segments ``seg_steps``.

        ``starts`` = (x, v, accel) (n_seg, B) at each segment's start; ``ends`` = the rows'
        position, speed and effective acceleration (len(rows),) after the last step. Nothing
        changes when a state turns non-finite.
        """
        model, B = self.model, states.batch
        m_steps = int(seg_steps.sum())
        x_start, v_start, acc = starts
        sel = np.arange(B) if rows is None else rows
        nb = len(sel)
        nm, n = model.n_monitor, model.n_axles
        moments = self.moments
        nc = 2 * nm if moments else nm  # monitored outputs the kernel tracks
        chunk_max = np.empty((nb, nc + n))
        chunk_static = np.empty((nb, nc))
        chunk_min = np.empty((nb, n))
        finite = np.empty(nb, dtype=np.bool_)
        s_out = states.s.copy()
        mon_out = states.monitored.copy()
        T_new = states.T.copy()
        w_new = states.w_prev.copy()
        kernels.newmark_kernel(
            sel,
            (
                controlled,
                x_start,
                v_start,
                acc,
                states.step,
                model.dt,
                seg_steps,
                self.direction,
            ),
            self._arrays,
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
            states.check_finite(s_out, T_new, m_steps, model.dt, rows)  # raises
        run = states.running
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
            states.step += m_steps
            states.x[:] = ends[0]
            states.speed[:] = ends[1]
            if controlled:
                states.accel[:] = ends[2]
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
            states.step[sel] += m_steps
            states.x[sel] = ends[0]
            states.speed[sel] = ends[1]
            if controlled:
                states.accel[sel] = ends[2]
        states.s, states.T, states.w_prev, states.monitored = s_out, T_new, w_new, mon_out
        return ChunkResponse(
            max_deflection=defl,
            max_body_acceleration=body,
            min_contact_force=chunk_min,
        )


def _extremes(a: ChunkResponse, b: ChunkResponse) -> ChunkResponse:
    """Combine the extremes of two consecutive chunks of the same rows (no histories)."""
    return ChunkResponse(
        max_deflection=np.maximum(a.max_deflection, b.max_deflection),
        max_body_acceleration=np.maximum(a.max_body_acceleration, b.max_body_acceleration),
        min_contact_force=np.minimum(a.min_contact_force, b.min_contact_force),
    )


def choose_backend(
    model: CoupledModel, batch: int, *, direction: int = 1, moments: bool = True
) -> NumpyBackend | KernelBackend:
    """Choose the backend of a simulator of ``batch`` crossings of ``model`` (once).

    The compiled kernel when ``solver.backend`` allows it (``"numba"``, or ``"auto"``), numba
    is installed and the model is one the kernel covers (Newmark, linear contact, the
    trapezoidal start); under ``"auto"`` it leaves batches above
    :data:`KERNEL_MAX_SHARED_BATCH` with shared kinematics to the numpy GEMM path. Otherwise
    the numpy integrators.

    Parameters
    ----------
    model : CoupledModel
        The discretised model; ``model.solver`` holds the backend, integrator and contact.
    batch : int
        Crossings the simulator holds.
    direction : int
        +1 towards increasing deck x, -1 the other way.
    moments : bool
        Whether the caller reads bending moments (the kernel otherwise skips them).

    Returns
    -------
    NumpyBackend or KernelBackend
        The backend; its ``advance(states, roads, m_steps, accel, record, rows)`` advances.
    """
    solver = model.solver
    if (
        solver.backend == "numpy"
        or not kernels.AVAILABLE
        or model.kernel_arrays is None
        or solver.integrator != "newmark"
        or solver.contact == "unilateral"
        or solver.initial_state == "logic-control"
    ):
        return NumpyBackend(model, direction)
    when_shared = solver.backend == "numba" or batch <= KERNEL_MAX_SHARED_BATCH
    return KernelBackend(model, direction, moments, when_shared)
