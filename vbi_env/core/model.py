"""The coupled vehicle-bridge model in first-order form, discretised once per time step.

Unknowns (paper Eq. 11, in modal form): bridge modal coordinates q (K) and velocities, vehicle
DOFs z (upward, from static equilibrium) and velocities; state s = [q, q', z, z'] (size S).
The bridge's Rayleigh damping is classical, so K = all modes is the full FE model exactly and
fewer modes is a modal reduction (docs/model.md §4).

The subsystems are coupled only through the n contact forces. With T_i the dynamic tyre force
(extension positive) of axle i,

    T_i = k_i (z_ci - w(x_i) - r(x_i)) + c_i (z_ci' - dw/dt(x_i) - v w'(x_i) - v r'(x_i))

(convective terms, paper Eqs. 2, 21, 27), the deck carries T_i - W_i at x_i through the
Hermite shape functions (Eqs. 16-18, 22-23) while the axle is on the deck (Eq. 5), and the
contact DOF carries -T_i. T is an algebraic function of the state: T = E(t) s + e(t).

Newmark's average-acceleration rule (gamma = 1/2, beta = 1/4) is the trapezoidal rule of this
first-order system. Per step, s_{n+1} = Phi s_n + Gamma (u_n + u_{n+1}), with the generalised
forces u = B T + f. Phi and Gamma are constant (block-diagonal); the coupling enters as a
rank-n correction solved through an n x n system (Sherman-Morrison-Woodbury):

    w   = Phi s_n + G_n T_n + Gamma (f_n + f_{n+1})      (G = Gamma B)
    T_{n+1} = (I - E G)^-1 (E w + e)_{n+1},  s_{n+1} = w + G_{n+1} T_{n+1}.
"""

from __future__ import annotations

import warnings
from dataclasses import dataclass

import numpy as np

from vbi_env.config import ConfigError, SolverConfig
from vbi_env.core.bridge import Bridge, hermite_shape
from vbi_env.core.kernel_pack import model_arrays
from vbi_env.core.vehicle_model import VehicleModel

__all__ = [
    "CoupledModel",
    "DtWarning",
    "StepCoefficients",
    "check_time_step",
    "default_monitor",
]


class DtWarning(UserWarning):
    """The time step is coarse for a frequency the model carries."""


def default_monitor(bridge: Bridge) -> np.ndarray:
    """Midspan of span 1, its quarter points, then midspan and quarter points of later spans."""
    pts = []
    for a, b in bridge.span_ranges:
        L = b - a
        pts.extend([a + 0.5 * L, a + 0.25 * L, a + 0.75 * L])
    return np.array(pts)


def check_time_step(
    model: CoupledModel, speed: float, road_model=None, *, stacklevel: int = 3
) -> None:
    """Warn (:class:`DtWarning`) when dt resolves an excitation with fewer than 10 steps.

    Excitations: the vehicle's highest natural frequency, the wheel passing rate of the
    shortest road wavelength (speed / wavelength), the engine excitation frequency (when the
    engine is on), and the first bridge mode. Retained bridge
    modes above these respond quasi-statically, which the A-stable trapezoidal rule reproduces
    at any step, so they do not trigger the warning. :func:`vbi_env.core.plan.plan_crossing`
    makes this check for every run.

    Parameters
    ----------
    model : CoupledModel
        The discretised model (its ``dt``, vehicle, engine and first bridge mode).
    speed : float
        Highest speed of the run (m/s), for the wheel passing rate.
    road_model : RoadModel, optional
        The road band; None or a smooth road: no road excitation.
    stacklevel : int
        Passed to :func:`warnings.warn`; the default 3 points at the caller of the function
        that made the check.
    """
    f_veh = float(model.vehicle.natural_frequencies().max())
    f_road = 0.0
    if road_model is not None and not road_model.smooth:
        f_road = speed / road_model.shortest_wavelength
    f_engine = model.vehicle.engine_frequency if model.vehicle.has_engine else 0.0
    f1 = float(model.omega[0] / (2 * np.pi))
    sources = {
        "the wheel passing rate of the shortest road wavelength": f_road,
        "the vehicle's highest natural frequency": f_veh,
        "the engine excitation frequency": f_engine,
        "the first bridge mode": f1,
    }
    which, f_exc = max(sources.items(), key=lambda item: item[1])
    if model.dt > 1.0 / (10.0 * f_exc):
        warnings.warn(
            f"dt = {model.dt:g} s gives fewer than 10 steps per period at {f_exc:.3g} Hz "
            f"({which}); results may be inaccurate",
            DtWarning,
            stacklevel=stacklevel,
        )


@dataclass
class StepCoefficients:
    """Position-dependent coefficients for steps j = 0..m of a chunk.

    Leading axes ``(Bk, m+1)`` with Bk = 1 when the batch shares its kinematics.
    """

    phi: np.ndarray  # (Bk, m+1, n, K) modal shapes at the axles (0 off the deck)
    E: np.ndarray  # (Bk, m+1, n, S)
    G: np.ndarray  # (Bk, m+1, S, n)
    inv: np.ndarray  # (Bk, m+1, n, n) = (I - E G)^-1
    LE: np.ndarray  # (Bk, m+1, n, S) = inv @ E
    g: np.ndarray  # (Bk, m, S) = Gamma (f_j + f_{j+1})
    fb_known: np.ndarray  # (Bk, m+1, K) modal static/known forces
    fv_known: np.ndarray  # (Bk, m+1, nv) known vehicle forces (engine, load transfer)
    static_deflection: np.ndarray  # (Bk, m+1, n_mon) influence-line static deflection
    static_moment: np.ndarray  # (Bk, m+1, n_mon)
    residual: np.ndarray | None  # (Bk, m+1, n, 2 n_mon) dropped modes' static ILs, or None
    positions: np.ndarray  # (Bk, m+1, n) axle path positions (road coordinate)
    on_deck: np.ndarray  # (Bk, m+1, n)
    #: (Bk, m+1, n) or (Bk, m+1, 1) speed of each axle (m/s): one vehicle's speed, broadcast
    #: over its axles; per axle in a traffic (vbi_env.core.traffic)
    axle_speed: np.ndarray | None = None


class CoupledModel:
    """Bridge + vehicle discretised for time step ``solver.dt`` (s).

    Built (and cached) by :func:`vbi_env.core.plan.build_model`; docs/model.md §4.

    Parameters
    ----------
    bridge : Bridge
        The meshed deck.
    vehicle : VehicleModel
        The vehicle (independent axles, rigid bodies, a traffic), seen only through its
        interface (:mod:`vbi_env.core.vehicle_model`).
    solver : SolverConfig
        Time step ``dt`` (s), integrator, retained modes or modal cutoff (Hz), static
        correction, interaction, initial state and contact.
    monitor : array_like or None
        Deck positions (m) of the monitored points; the first is the primary point. None:
        midspan of span 1, its quarter points, then midspan and quarter points of later spans.

    Raises
    ------
    ConfigError
        If a monitored point is off the deck, ``modes`` exceeds the FE model's modes, or
        ``dt`` is coarser than a quarter period of the highest vehicle frequency or the first
        bridge mode.
    """

    def __init__(
        self,
        bridge: Bridge,
        vehicle: VehicleModel,
        solver: SolverConfig,
        monitor=None,
    ):
        self.bridge = bridge
        self.vehicle = vehicle
        self.solver = solver
        self.dt = solver.dt
        self.interaction = solver.interaction
        if monitor is None:
            monitor = default_monitor(bridge)
        monitor = np.atleast_1d(np.asarray(monitor, dtype=float))
        for i, x in enumerate(monitor):
            if not np.isfinite(x) or x < 0 or x > bridge.length:
                raise ConfigError(
                    f"monitor[{i}] = {x!r} is not allowed: monitored points must be on the deck, "
                    f"in [0, {bridge.length:g}] m"
                )
        self.monitor = monitor
        self._choose_modes()
        self._check_dt()
        self._build_tables()
        self._build_vehicle()
        self._discretise()

    # ------------------------------------------------------------------ set-up
    def _choose_modes(self) -> None:
        _omega_all, _ = self.bridge.modes(1)
        n_all = self.bridge.n_modes
        modes = self.solver.modes
        if modes is None:
            k = n_all
        elif modes == "auto":
            f = self.bridge.natural_frequencies()
            k = max(1, int(np.sum(f <= self.solver.modal_cutoff)))
        else:
            if modes > n_all:
                raise ConfigError(
                    f"modes = {modes!r} is not allowed: the FE model has {n_all} modes "
                    "(use None for all)"
                )
            k = modes
        self.n_modes = k
        self.full_model = k == n_all
        self.omega, self.shapes = self.bridge.modes(k)
        self.zeta = self.bridge.damping_ratios(k)

    def _check_dt(self) -> None:
        dt = self.dt
        fv = self.vehicle.natural_frequencies()
        f1 = self.bridge.natural_frequencies(1)[0]
        f_check = max(float(fv.max()), float(f1))
        if dt > 1.0 / (4.0 * f_check):
            raise ConfigError(
                f"dt = {dt!r} is not allowed: too coarse to resolve the model (highest vehicle "
                f"frequency {fv.max():.3g} Hz, first bridge mode {f1:.3g} Hz); dt must be "
                f"<= {1.0 / (4.0 * f_check):.3g} s"
            )

    def _build_tables(self) -> None:
        b = self.bridge
        mon = self.monitor
        self.deflection_rows = b.field_rows(mon, "deflection") @ self.shapes  # (n_mon, K)
        self.velocity_rows = self.deflection_rows
        self.moment_rows = b.field_rows(mon, "bending_moment") @ self.shapes
        il = np.concatenate(
            [b.influence_vectors(mon, "deflection"), b.influence_vectors(mon, "bending_moment")],
            axis=1,
        )
        self.n_monitor = len(mon)
        # per-element nodal values: [modes | static deflection ILs | static moment ILs]
        self.element_values = b.element_table(np.concatenate([self.shapes, il], axis=1))
        # static correction (mode acceleration): the dropped modes' quasi-static share of the
        # monitored deflection/moment under a unit downward load at x is
        # IL_exact(x) - IL_modal(x) = IL_exact(x) + phi(x) @ residual_map
        self.static_correction = self.solver.static_correction and not self.full_model
        rows = np.concatenate([self.deflection_rows, self.moment_rows])  # (2 nm, K)
        self.residual_map = (rows / self.omega**2).T  # (K, 2 nm)

    def _build_vehicle(self) -> None:
        v = self.vehicle
        self.n_axles = v.n_axles
        self.nv = v.n_dofs
        self.static_loads = v.static_axle_loads
        self.contact_stiffness = v.contact_stiffness
        self.contact_damping = v.contact_damping

    def _discretise(self) -> None:
        K, nv, n, h = self.n_modes, self.nv, self.n_axles, self.dt
        S = 2 * K + 2 * nv
        self.state_size = S
        self.iq = slice(0, K)
        self.iqd = slice(K, 2 * K)
        self.iz = slice(2 * K, 2 * K + nv)
        self.izd = slice(2 * K + nv, S)
        # bridge: per-mode 2x2 trapezoidal maps
        w, z = self.omega, self.zeta
        A = np.zeros((K, 2, 2))
        A[:, 0, 1] = 1.0
        A[:, 1, 0] = -(w**2)
        A[:, 1, 1] = -2.0 * z * w
        eye = np.eye(2)
        lhs = eye - 0.5 * h * A
        phi_b = np.linalg.solve(lhs, eye + 0.5 * h * A)  # (K, 2, 2)
        rhs = np.broadcast_to(0.5 * h * np.array([0.0, 1.0]), (K, 2))[..., None]
        gam_b = np.linalg.solve(lhs, rhs)[..., 0]
        self.bridge_phi = phi_b
        self.bridge_gamma = gam_b  # (K, 2): increments of (q, q') per unit modal force
        # vehicle: dense first-order block, its acceleration rows M^-1 (f - K z - C z') from
        # the vehicle's maps (lumped or coupled mass, vbi_env.core.vehicle_model)
        Av = np.zeros((2 * nv, 2 * nv))
        Av[:nv, nv:] = np.eye(nv)
        Fv = np.zeros((2 * nv, nv))
        veh = self.vehicle
        Av[nv:, :nv], Av[nv:, nv:], Fv[nv:] = veh.maps.first_order_rows(veh.stiffness, veh.damping)
        lhs_v = np.eye(2 * nv) - 0.5 * h * Av
        self.vehicle_phi = np.linalg.solve(lhs_v, np.eye(2 * nv) + 0.5 * h * Av)
        self.vehicle_gamma = np.linalg.solve(lhs_v, 0.5 * h * Fv)  # (2nv, nv)
        self.vehicle_A = Av
        # assembled (dense) Phi for small models; structured application for large ones
        Phi = np.zeros((S, S))
        kk = np.arange(K)
        Phi[kk, kk] = phi_b[:, 0, 0]
        Phi[kk, K + kk] = phi_b[:, 0, 1]
        Phi[K + kk, kk] = phi_b[:, 1, 0]
        Phi[K + kk, K + kk] = phi_b[:, 1, 1]
        Phi[2 * K :, 2 * K :] = self.vehicle_phi
        self.Phi = Phi
        self.PhiT = np.ascontiguousarray(Phi.T)
        self.dense_phi = S <= 160
        # vehicle columns of G (constant): contact DOF i receives -T_i
        Gv = np.zeros((2 * nv, n))
        for i, d in enumerate(self.vehicle.contact_dof):
            Gv[:, i] = -self.vehicle_gamma[:, d]
        self.G_vehicle = Gv
        self.contact_z = 2 * K + self.vehicle.contact_dof
        self.contact_zd = 2 * K + nv + self.vehicle.contact_dof
        self._output_maps()

    def _output_maps(self) -> None:
        """Linear maps from (s, T, known vehicle forces) to the monitored outputs.

        Columns: deflection at the monitors, bending moment at the monitors, body accelerations.
        """
        K, nv, n, nm = self.n_modes, self.nv, self.n_axles, self.n_monitor
        v = self.vehicle
        R = np.zeros((self.state_size, 2 * nm + n))
        R[:K, :nm] = self.deflection_rows.T
        R[:K, nm : 2 * nm] = self.moment_rows.T
        RT = np.zeros((n, 2 * nm + n))
        Rf = np.zeros((nv, 2 * nm + n))
        # body acceleration above each axle: P M^-1 (f - K z - C z' - (contact) T)
        (
            R[2 * K : 2 * K + nv, 2 * nm :],
            R[2 * K + nv :, 2 * nm :],
            RT[:, 2 * nm :],
            Rf[:, 2 * nm :],
        ) = v.maps.body_acceleration_maps(v.stiffness, v.damping, v.contact_dof)
        self.output_state = R
        self.output_force = RT
        self.output_known = Rf
        #: column layout of the output vector Y
        self.output_columns = {
            "deflection": slice(0, nm),
            "bending_moment": slice(nm, 2 * nm),
            "body_acceleration": slice(2 * nm, 2 * nm + n),
        }
        if self.dense_phi:
            self.phi_and_outputs = np.ascontiguousarray(np.concatenate([self.PhiT, R], axis=1))
        #: per-model constants of the compiled kernels (vbi_env.core.kernel_pack)
        self.kernel_arrays = model_arrays(self)
        #: the same without the bending moments (callers that only need deflections)
        self.kernel_arrays_deflection = model_arrays(self, moments=False)

    def output_terms(self, coef: StepCoefficients) -> tuple[np.ndarray, np.ndarray]:
        """Return the per-step force map RT (Bk, m+1, n, c) and constant (Bk, m+1, c).

        They give the outputs Y_j = s_j @ output_state + T_j @ RT_j + const_j (static
        correction, known forces).
        """
        nm = self.n_monitor
        lead = coef.fv_known.shape[:-1]
        RT = np.array(np.broadcast_to(self.output_force, (*lead, *self.output_force.shape)))
        const = coef.fv_known @ self.output_known
        if coef.residual is not None:
            W = self.static_loads
            const[..., : 2 * nm] += np.einsum("...nc,n->...c", coef.residual, W)
            if self.interaction:
                RT[..., : 2 * nm] -= coef.residual
        return RT, const

    # ------------------------------------------------------------------ per-step coefficients
    def apply_phi(self, s: np.ndarray) -> np.ndarray:
        """Phi @ s for a batch of states (B, S)."""
        if self.dense_phi:
            return s @ self.PhiT
        K = self.n_modes
        out = np.empty_like(s)
        q, qd = s[:, :K], s[:, K : 2 * K]
        p = self.bridge_phi
        out[:, :K] = p[:, 0, 0] * q + p[:, 0, 1] * qd
        out[:, K : 2 * K] = p[:, 1, 0] * q + p[:, 1, 1] * qd
        out[:, 2 * K :] = s[:, 2 * K :] @ self.vehicle_phi.T
        return out

    def shapes_at(self, x: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """Modal shapes, their slopes, static ILs (deflection | moment) at positions x (m).

        Returns phi (..., K), dphi (..., K), il (..., 2 n_mon), on_deck (...); zero off the deck.
        """
        b = self.bridge
        x = np.asarray(x, dtype=float)
        on = (x >= 0.0) & (x <= b.length)
        e, xi = b.locate(np.where(on, x, 0.0))
        Le = b.element_length[e]
        vals = self.element_values[e]  # (..., 4, C)
        N0 = hermite_shape(xi, Le, 0)
        N1 = hermite_shape(xi, Le, 1)
        K = self.n_modes
        allv = np.einsum("...j,...jc->...c", N0, vals)
        dphi = np.einsum("...j,...jc->...c", N1, vals[..., :K])
        mask = on[..., None]
        return allv[..., :K] * mask, dphi * mask, allv[..., K:] * mask, on

    def deck_position(self, path: np.ndarray, direction: int = 1) -> np.ndarray:
        """Return the deck coordinate (m from the deck start) of a path coordinate.

        The path coordinate p is in m travelled from the entrance the vehicle drives towards:
        x = p forwards, x = L - p in reverse.

        In reverse, a path position off the deck (p < 0 or p > L) maps off the deck even where
        L - p rounds onto it (p = -2e-16 gives L - p = L): whether an axle is on the deck is
        decided on the path coordinate in both directions, so that a reverse crossing is
        exactly the mirror of the forward crossing of the mirrored deck.
        """
        if direction == 1:
            return path
        L = self.bridge.length
        x = L - np.asarray(path, dtype=float)
        x = np.where(path < 0.0, np.maximum(x, np.nextafter(L, np.inf)), x)
        return np.where(path > L, np.minimum(x, -np.finfo(float).smallest_subnormal), x)

    def axle_positions(self, x_front, time, direction: int = 1) -> tuple[np.ndarray, np.ndarray]:
        """Return the path (m) and deck (m) coordinates of the axles, (..., n) each.

        From the front-axle path position ``x_front`` (m, shape (...)); ``time`` (s, the same
        shape) is unused here: a traffic model (:mod:`vbi_env.core.traffic`) places its
        vehicles from the time instead. ``direction`` +1 or -1 (:meth:`deck_position`).
        """
        P = np.asarray(x_front, dtype=float)[..., None] - self.vehicle.axle_offsets
        return P, self.deck_position(P, direction)

    def axle_speeds(self, speed, time) -> np.ndarray:
        """Return the speed of each axle (m/s), (..., 1): the vehicle's ``speed`` (...)."""
        return np.asarray(speed)[..., None]

    def deck_slopes(self, dphi: np.ndarray, direction: int = 1) -> np.ndarray:
        """Return d/dx along the path of the mode shapes' slopes ``dphi`` (..., n, K).

        d/dt w(x(t)) = w' dx/dt, with dx/dt = -v in reverse.
        """
        return -dphi if direction != 1 else dphi

    def known_vehicle_forces(self, time, accel, lead: tuple[int, ...]) -> np.ndarray:
        """Return the known forces on the vehicle DOFs (N, N m), shape (*lead, nv).

        Engine excitation at ``time`` (s) and the load transfer (independent axles) or pitch
        moments (rigid bodies) of the longitudinal acceleration ``accel`` (m/s^2 or None): the
        vehicle's :meth:`~vbi_env.core.vehicle_model.VehicleModel.known_dof_forces`.
        """
        return self.vehicle.known_dof_forces(time, accel, lead)

    def coefficients(self, x_front, speed, time, accel, direction: int = 1) -> StepCoefficients:
        """Coefficients for steps j = 0..m from kinematics arrays of shape (Bk, m+1).

        ``x_front`` front-axle path position (m, 0 at the bridge entrance it drives towards),
        ``speed`` (m/s), ``time`` (s), ``accel`` (m/s^2, for the braking load transfer; held
        over each step interval), ``direction`` +1 (towards increasing deck x) or -1.
        """
        K, n, S = self.n_modes, self.n_axles, self.state_size
        P, X = self.axle_positions(x_front, time, direction)  # (Bk, m1, n)
        phi, dphi, il, on = self.shapes_at(X)
        dphi = self.deck_slopes(dphi, direction)
        kc, cc = self.contact_stiffness, self.contact_damping
        axle_speed = self.axle_speeds(speed, time)
        v = axle_speed[..., None]
        lead = X.shape[:-1]
        E = np.zeros((*lead, n, S))
        E[..., :K] = -(kc[:, None] * phi + cc[:, None] * v * dphi)
        E[..., K : 2 * K] = -cc[:, None] * phi
        ar = np.arange(n)
        E[..., ar, self.contact_z] = kc
        E[..., ar, self.contact_zd] = cc
        G = np.zeros((*lead, S, n))
        if self.interaction:
            gb = self.bridge_gamma  # (K, 2)
            phiT = np.swapaxes(phi, -1, -2)  # (..., K, n)
            G[..., :K, :] = gb[:, 0, None] * phiT
            G[..., K : 2 * K, :] = gb[:, 1, None] * phiT
        G[..., 2 * K :, :] = self.G_vehicle
        EG = E @ G
        inv = np.linalg.inv(np.eye(n) - EG)
        LE = inv @ E
        # known forces: static axle loads on the deck, engine, braking load transfer
        W = self.static_loads
        fb = -np.einsum("...nk,n->...k", phi, W)
        fv = self.known_vehicle_forces(time, accel, lead)
        fb_sum = fb[:, :-1] + fb[:, 1:]
        fv_sum = fv[:, :-1] + fv[:, 1:]
        g = np.empty((*fb_sum.shape[:-1], S))
        g[..., :K] = self.bridge_gamma[:, 0] * fb_sum
        g[..., K : 2 * K] = self.bridge_gamma[:, 1] * fb_sum
        g[..., 2 * K :] = fv_sum @ self.vehicle_gamma.T
        nm = self.n_monitor
        static_def = np.einsum("...nc,n->...c", il[..., :nm], W)
        static_mom = np.einsum("...nc,n->...c", il[..., nm:], W)
        residual = il + phi @ self.residual_map if self.static_correction else None
        return StepCoefficients(
            phi=phi,
            E=E,
            G=G,
            inv=inv,
            LE=LE,
            g=g,
            fb_known=fb,
            fv_known=fv,
            static_deflection=static_def,
            static_moment=static_mom,
            residual=residual,
            positions=P,
            on_deck=on,
            axle_speed=axle_speed,
        )

    def deck_loads(self, T: np.ndarray) -> np.ndarray:
        """Downward forces on the deck (N) per axle from dynamic tyre forces T (..., n)."""
        W = self.static_loads
        return (W - T) if self.interaction else np.broadcast_to(W, T.shape)

    def monitored(
        self,
        s: np.ndarray,
        T: np.ndarray,
        x_front: np.ndarray,
        direction: int = 1,
        time: np.ndarray | None = None,
    ) -> np.ndarray:
        """Return the deflection (m) and bending moment (N m) at the monitors, (B, 2 n_mon).

        For states s (B, S), forces T (B, n) and front-axle path positions (B,) (or, for a
        traffic model, the time (s) (B,)), statically corrected.
        """
        rows = np.concatenate([self.deflection_rows, self.moment_rows])
        out = s[:, self.iq] @ rows.T
        if self.static_correction:
            _, X = self.axle_positions(x_front, time, direction)
            phi, _, il, _ = self.shapes_at(X)
            res = il + phi @ self.residual_map  # (B, n, 2 nm)
            out += np.einsum("bnc,bn->bc", res, self.deck_loads(T))
        return out

    def road_forcing(self, road_r: np.ndarray, road_slope: np.ndarray, axle_speed) -> np.ndarray:
        """Return e = -k r - c v r' per axle (N).

        ``road_r``, ``road_slope`` (..., n); ``axle_speed`` (m/s) broadcasting against them
        (:meth:`axle_speeds`: (..., 1) for one vehicle, (..., n) in a traffic).
        """
        return -(self.contact_stiffness * road_r + self.contact_damping * axle_speed * road_slope)

    # ------------------------------------------------------------------ states
    def equilibrium_state(self, batch: int, road_r: np.ndarray) -> np.ndarray:
        """Bridge at rest, unloaded; vehicle at rest in static equilibrium on the road.

        ``road_r`` (B, n): road elevation under each axle (m). The vehicle DOFs are its static
        solution on that road (independent axles: every DOF of axle i at r(x_i), docs/model.md
        §2; rigid bodies: §6); velocities zero.
        """
        s = np.zeros((batch, self.state_size))
        s[:, self.iz] = self.vehicle.equilibrium_displacement(road_r)
        return s

    def unstretched_axle_state(self, s: np.ndarray, axle: int, contact_height: np.ndarray) -> None:
        """Set axle ``axle`` of states s (B, S) for the logic-control entry (paper Eqs. 3-5).

        The axle is set at rest with unstretched springs above the contact point at
        ``contact_height`` (B,) (m): the vehicle's
        :meth:`~vbi_env.core.vehicle_model.VehicleModel.logic_control_state` (ConfigError
        where the kind has none: rigid bodies).
        """
        K = self.n_modes
        for d, z in self.vehicle.logic_control_state(axle, contact_height):
            s[:, 2 * K + d] = z
            s[:, 2 * K + self.nv + d] = 0.0

    def contact_force(self, s: np.ndarray, coef_E: np.ndarray, e: np.ndarray) -> np.ndarray:
        """T = E s + e for states (B, S) with E (Bk, n, S) and e (B, n)."""
        return np.einsum("...ns,...s->...n", coef_E, s) + e

    def describe(self) -> dict:
        """Return the model's size: modes, full model or not, highest mode (Hz), state size."""
        return {
            "modes": self.n_modes,
            "full_model": self.full_model,
            "highest_mode_hz": float(self.omega[-1] / (2 * np.pi)),
            "state_size": self.state_size,
        }
