"""The batched, stateful crossing simulator under :func:`vbi_env.simulate` and the envs.

A :class:`Simulator` holds B crossings of one bridge and one vehicle, each with its own road
profile, kinematics and state (:class:`~vbi_env.core.states.CrossingStates`), and advances
all of them, or a subset, by m integrator steps per call. The speed may change every call
(``controlled=True``: a longitudinal acceleration per crossing and interval, docs/model.md
§7); with one kinematic history for the whole batch every per-step matrix is shared, which
is the fast path of the Monte Carlo study. How it integrates (the compiled kernel or the
numpy integrators) is chosen once, at construction (:mod:`vbi_env.core.backends`).
"""

from __future__ import annotations

import numpy as np

from vbi_env.core.backends import choose_backend
from vbi_env.core.model import CoupledModel
from vbi_env.core.response import ChunkResponse
from vbi_env.core.road import RoadModel, RoadProfile, RoadTable
from vbi_env.core.states import CrossingStates

__all__ = ["Simulator"]


def _state_array(name: str, doc: str) -> property:
    """Expose one array of the crossings' state, read-only (writable in place)."""
    return property(lambda self: getattr(self.state, name), doc=doc)


class Simulator:
    """B crossings advanced together.

    Parameters
    ----------
    model : CoupledModel
        The discretised bridge and vehicle.
    road_model : RoadModel
        The road band of the profiles (it sets the road table's spacing).
    batch : int
        Number of crossings B.
    x_min, x_max : float
        The range of axle path positions the run can reach (m): it sets the road table;
        positions outside it are evaluated exactly, more slowly.
    controlled : bool
        True: speeds follow the accelerations given to :meth:`advance`; False: each crossing
        keeps the speed given at :meth:`reset`.
    direction : int
        +1 drives towards increasing deck x, -1 the other way; positions are path coordinates
        (m, 0 at the entrance driven towards).
    moments : bool
        False when the caller never reads bending moments (the envs): the compiled kernel then
        tracks the deflections only; the moment maxima and the moment columns of ``monitored``
        keep their values from :meth:`reset` (the numpy path computes them anyway).

    Notes
    -----
    Public reading: :attr:`x`, :attr:`speed`, :attr:`step`, :attr:`time`, :attr:`running`,
    :meth:`deck_state`, :meth:`vehicle_state`, :meth:`modal_coordinates`,
    :meth:`finite_rows`; changing: :meth:`reset`, :meth:`advance`, :meth:`park_rows`. The
    other state arrays (``s``, ``w_prev``, ``T``, ``monitored``, ``x_origin``, ``accel``)
    are readable for tests and diagnostics.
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
        self.state = CrossingStates.zeros(model, self.batch)
        self.roads: RoadTable | None = None
        #: how this simulator integrates, chosen once (vbi_env.core.backends.choose_backend)
        self.backend = choose_backend(model, self.batch, direction=direction, moments=self.moments)

    s = _state_array("s", "(B, S) states [q, q', z, z'].")
    w_prev = _state_array("w_prev", "(B, S) the Newmark predictor that continues from s.")
    T = _state_array("T", "(B, n) dynamic tyre forces (N, extension positive).")
    step = _state_array("step", "(B,) integrator steps taken.")
    x_origin = _state_array("x_origin", "(B,) front-axle path position at step 0 (m).")
    x = _state_array("x", "(B,) front-axle path position (m).")
    speed = _state_array("speed", "(B,) speed (m/s).")
    accel = _state_array("accel", "(B,) acceleration in effect over the last interval (m/s^2).")
    monitored = _state_array(
        "monitored", "(B, 2 n_mon) deflection (m) | bending moment (N m) at the monitors."
    )
    running = _state_array("running", "Extremes since each crossing started (RunningMaxima).")

    @property
    def time(self) -> np.ndarray:
        """(B,) simulated time of each crossing (s)."""
        return self.step * self.model.dt

    @property
    def logic_control(self) -> bool:
        """Whether axles enter the deck by the logic-control rule (``solver.initial_state``)."""
        return self.model.solver.initial_state == "logic-control"

    # ------------------------------------------------------------------ reset
    def reset(
        self,
        profiles: list[RoadProfile],
        x0,
        speed,
        index=None,
    ) -> None:
        """Start crossings at ``x0`` and ``speed``, vehicle and bridge at rest.

        The crossings ``index`` (all if None) start with the front axle at ``x0`` (m) and
        ``speed`` (m/s), the vehicle at rest in static equilibrium on its road profile, the
        bridge at rest.

        Parameters
        ----------
        profiles : list of RoadProfile
            One profile per crossing started (all B when ``index`` is None).
        x0, speed : float or array_like
            Front-axle path position (m) and speed (m/s), per crossing started.
        index : array_like of int, optional
            The crossings to start; None for all (which must come first).
        """
        m = self.model
        st = self.state
        if index is None:
            idx = np.arange(self.batch)
            if len(profiles) != self.batch:
                raise ValueError(
                    f"profiles has {len(profiles)} item(s), not allowed: need one per crossing "
                    f"({self.batch})"
                )
            self.roads = RoadTable(
                profiles, self.x_min, self.x_max, spacing=self.road_model.table_spacing
            )
        else:
            idx = np.atleast_1d(np.asarray(index, dtype=np.intp))
            if self.roads is None:
                raise RuntimeError("reset() of all crossings must come first")
            self.roads.replace(idx, profiles)
        st.step[idx] = 0
        st.x_origin[idx] = x0
        st.x[idx] = x0
        st.speed[idx] = speed
        st.accel[idx] = 0.0
        st.running.reset(idx)
        sub = self.roads.view(idx) if index is not None else self.roads
        t0 = self.time[idx]
        X, X_deck = m.axle_positions(st.x[idx], t0, self.direction)  # (b, n) path, deck
        r, dr = sub.evaluate(X, per_profile=True)
        s = m.equilibrium_state(len(idx), r)
        if self.logic_control:
            phi, _, _, on = m.shapes_at(X_deck)
            for i in range(m.n_axles):
                rows = np.flatnonzero(on[:, i])
                if len(rows):
                    sub_s = s[rows]
                    w_c = np.einsum("bk,bk->b", sub_s[:, m.iq], phi[rows, i])
                    m.unstretched_axle_state(sub_s, i, w_c + r[rows, i])
                    s[rows] = sub_s
        st.s[idx] = s
        coef = m.coefficients(
            st.x[idx][:, None],
            st.speed[idx][:, None],
            self.time[idx][:, None],
            None,
            self.direction,
        )
        e = m.road_forcing(r, dr, m.axle_speeds(st.speed[idx], t0))
        st.T[idx] = np.einsum("bns,bs->bn", coef.E[:, 0], s) + e
        st.w_prev[idx] = s - np.einsum("bsn,bn->bs", coef.G[:, 0], st.T[idx])
        # step-0 statics count towards the maxima (zero unless an axle starts on the deck)
        st.running.static_deflection[idx] = np.abs(coef.static_deflection[:, 0])
        st.running.static_moment[idx] = np.abs(coef.static_moment[:, 0])
        st.running.min_contact_force[idx] = m.static_loads - st.T[idx]
        st.monitored[idx] = m.monitored(s, st.T[idx], st.x[idx], self.direction, time=t0)

    # ------------------------------------------------------------------ advance
    def advance(self, m_steps: int, accel=None, record=frozenset(), rows=None) -> ChunkResponse:
        """Advance crossings by ``m_steps`` steps of dt.

        Parameters
        ----------
        m_steps : int
            Integrator steps (>= 1).
        accel : float or array_like, optional
            (B,) longitudinal accelerations (m/s^2) held over the steps; read only when the
            simulator is ``controlled`` (None there: constant speed).
        record : collection of str
            Histories to return (:data:`vbi_env.core.response.RECORDABLE`).
        rows : array_like of int, optional
            Indices of the crossings to advance (the others stay as they are); None for all.

        Returns
        -------
        ChunkResponse
            The requested histories of the new steps (m, B', ...) and the chunk's maxima, for
            the advanced rows only when ``rows`` is given.

        Raises
        ------
        NonFiniteStateError
            A crossing's state turned non-finite; nothing changed.
        """
        rows = self._rows(rows)
        if m_steps < 1:
            raise ValueError(f"m_steps = {m_steps!r} is not allowed: must be >= 1")
        if self.controlled and accel is not None:
            accel = np.array(accel, dtype=float)  # a copy: the caller's array may change
            if accel.shape != (self.batch,):
                accel = np.broadcast_to(accel, (self.batch,)).copy()
            used = accel if rows is None else accel[rows]
            if not np.isfinite(used).all():
                raise ValueError(f"accel = {used.tolist()!r} is not allowed: must be finite")
        else:
            accel = None
        return self.backend.advance(self.state, self.roads, m_steps, accel, frozenset(record), rows)

    def advance_piecewise(self, steps, accel, rows=None) -> ChunkResponse:
        """Advance controlled crossings by segments of piecewise-constant acceleration.

        The same, bit for bit, as ``advance(steps[k], accel[:, k], rows=rows)`` for each
        segment k in turn (and as atomic as one call: nothing changes when it raises), in one
        call of the compiled kernel where it runs: what a control task's decision interval of
        several actuator sub-intervals costs once instead of once per sub-interval.

        Parameters
        ----------
        steps : sequence of int
            (n_seg,) integrator steps of each segment (>= 0; the first 0 ends the segments,
            so that rows whose episode ends early can share a call's layout).
        accel : array_like
            (B, n_seg) longitudinal accelerations (m/s^2) held over each segment.
        rows : array_like of int, optional
            Indices of the crossings to advance (the others stay as they are); None for all.

        Returns
        -------
        ChunkResponse
            The extremes over all segments (``max_deflection``, ``max_body_acceleration``,
            ``min_contact_force``), for the advanced rows only when ``rows`` is given.

        Raises
        ------
        NonFiniteStateError
            A crossing's state turned non-finite; nothing changed.
        """
        if not self.controlled:
            raise ValueError("advance_piecewise needs a controlled simulator (controlled=True)")
        steps = [int(m) for m in np.atleast_1d(steps)]
        if not steps or steps[0] < 1 or min(steps) < 0:
            raise ValueError(
                f"steps = {steps!r} is not allowed: the first must be >= 1, none negative"
            )
        accel = np.array(accel, dtype=float)
        if accel.shape != (self.batch, len(steps)):
            raise ValueError(
                f"accel has shape {accel.shape}: must be (batch, segments) = "
                f"({self.batch}, {len(steps)})"
            )
        rows = self._rows(rows)
        used = accel if rows is None else accel[rows]
        if not np.isfinite(used).all():
            raise ValueError(f"accel = {used.tolist()!r} is not allowed: must be finite")
        return self.backend.advance_piecewise(self.state, self.roads, steps, accel, rows)

    def _rows(self, rows) -> np.ndarray | None:
        """Sorted unique row indices (checked), or None for all rows."""
        if rows is None:
            return None
        rows = np.unique(np.asarray(rows, dtype=np.intp))
        if rows.size and (rows[0] < 0 or rows[-1] >= self.batch):
            raise ValueError(
                f"rows = {rows.tolist()!r} is not allowed: indices must be in [0, {self.batch})"
            )
        return None if rows.size == self.batch else rows

    # ------------------------------------------------------------------ rows the envs manage
    def finite_rows(self, rows=None) -> np.ndarray:
        """Which crossings have a finite numerical state (state, predictor, forces, outputs).

        Parameters
        ----------
        rows : array_like of int, optional
            The crossings to look at; None for all.

        Returns
        -------
        numpy.ndarray
            (len(rows),) bool, True where the crossing can be advanced.
        """
        rows = np.arange(self.batch) if rows is None else np.atleast_1d(rows).astype(np.intp)
        return self.state.finite(rows)

    def park_rows(self, rows) -> None:
        """Put crossings ``rows`` at rest on their static loads.

        Zero state, predictor, tyre forces and monitored outputs, the tyres carrying their
        static loads: what a crossing whose initial state is not finite is given, so that no
        NaN reaches an observation or the other rows.

        Parameters
        ----------
        rows : array_like of int
            The crossings to park; position, speed and step are kept.
        """
        rows = np.atleast_1d(rows).astype(np.intp)
        self.state.park(rows, self.model.static_loads)

    # ------------------------------------------------------------------ observation helpers
    def deck_state(self) -> tuple[np.ndarray, np.ndarray]:
        """Deflection (m, downward) and its rate (m/s) at the monitored points, (B, n_mon)."""
        m = self.model
        return self.monitored[:, : m.n_monitor].copy(), self.s[:, m.iqd] @ m.velocity_rows.T

    def vehicle_state(self) -> tuple[np.ndarray, np.ndarray]:
        """Vehicle DOF displacements (m, upward) and velocities (m/s), (B, nv)."""
        m = self.model
        return self.s[:, m.iz].copy(), self.s[:, m.izd].copy()

    def modal_coordinates(self) -> np.ndarray:
        """(B, K) bridge modal coordinates q (the deck's shape is ``shapes @ q``), a copy."""
        return self.s[:, self.model.iq].copy()
