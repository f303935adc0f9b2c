r"""The vehicles: independent two-mass axles (paper Fig. 2, Eqs. 1-2, Table 2) and rigid bodies.

Vertical coordinates are measured upward from static equilibrium, so gravity appears only as
the static axle loads W_i = (m1_i + m2_i) g carried by the deck. Each axle contributes a body
DOF (sprung mass m1 on the suspension k1, d1) and, unless it is a degenerate sprung mass, an
axle DOF (unsprung mass m2 on the tyre k2, d2). The "contact element" of an axle is its tyre,
or for a degenerate axle its suspension, bearing on the road/deck contact point
(:class:`IndependentAxleVehicle`). :class:`RigidBodyVehicle` is the pitch-plane half-truck of
rigid bodies (docs/model.md §6). Both are :class:`~vbi_env.core.vehicle_model.VehicleModel`\ s,
the one interface the coupled model sees: the independent axles with lumped maps (a diagonal
mass matrix, each axle's DOFs a block of their own), the rigid bodies with coupled ones.
``Vehicle``, the former name of
:class:`IndependentAxleVehicle`, is kept with a ``DeprecationWarning``.
"""

from __future__ import annotations

import numpy as np
import scipy.linalg

from vbi_env.config import ConfigError, RigidVehicleConfig, VehicleConfig, coerce_vehicle
from vbi_env.core.actuator import LongitudinalActuator
from vbi_env.core.constants import GRAVITY
from vbi_env.core.vehicle_model import CoupledMaps, LumpedMaps, VehicleModel
from vbi_env.errors import deprecated_aliases

__all__ = ["GRAVITY", "IndependentAxleVehicle", "RigidBodyVehicle", "build_vehicle"]


class IndependentAxleVehicle(VehicleModel):
    """Matrices and loads of an n-axle vehicle of independent axles (SI units).

    Each axle is a sprung body mass on its suspension over an unsprung axle mass on its tyre
    (two DOFs, bounce only; one for a degenerate sprung mass), independent of the other axles
    but for the load transfer of a longitudinal acceleration; no pitch (the rigid-body vehicle
    is :class:`RigidBodyVehicle`). Built with :func:`build_vehicle`; docs/model.md §2. The
    block-diagonal case of :class:`~vbi_env.core.vehicle_model.VehicleModel`: lumped maps
    (:class:`~vbi_env.core.vehicle_model.LumpedMaps`), each axle's DOFs a block of their own
    (``axle_dofs``).

    Parameters
    ----------
    config : VehicleConfig or PlatoonConfig
        The validated vehicle configuration; a platoon (docs/model.md §10) is one vehicle of
        all its members' axles, each member with its own load transfer.

    Attributes
    ----------
    axle_offsets : numpy.ndarray
        Axle positions (m behind the front axle), shape (n,).
    axle_vehicle : numpy.ndarray
        Index of the vehicle of each axle (0: the front one; all 0 for one vehicle), shape (n,).
    dof_mass : numpy.ndarray
        Mass of each DOF (kg), shape (nv,).
    stiffness, damping : numpy.ndarray
        Internal matrices, suspension only (N/m, N s/m), shape (nv, nv).
    contact_dof : numpy.ndarray
        DOF of the element bearing on the road, per axle, shape (n,).
    contact_stiffness, contact_damping : numpy.ndarray
        Stiffness (N/m) and damping (N s/m) of that element, per axle, shape (n,).
    body_dof : numpy.ndarray
        DOF of the body mass of each axle, shape (n,).
    static_axle_loads : numpy.ndarray
        Static axle loads (N, front to rear, including the axle masses), shape (n,).
    total_mass : float
        Total mass (kg).
    length : float
        Distance from the front to the rear axle (m).
    maps : LumpedMaps
        The DOF masses and the body DOF of each axle, as the coupled model applies them.
    axle_dofs : numpy.ndarray
        Body and contact DOF of each axle, shape (n, 2).
    equilibrium_map : numpy.ndarray
        DOFs at rest on a road of unit elevation under axle i (every DOF of axle i: 1),
        shape (nv, n).
    """

    def __init__(self, config: VehicleConfig):
        self.config = config
        axles = config.axles
        self.n_axles = len(axles)
        self.axle_offsets = np.concatenate([[0.0], np.cumsum(config.axle_spacing)])
        masses: list[float] = []
        body_dof, contact_dof, kc, cc = [], [], [], []
        springs: list[tuple[int, int, float, float]] = []  # (dof_a, dof_b, k, c)
        for ax in axles:
            b = len(masses)
            masses.append(ax.body_mass)
            body_dof.append(b)
            if ax.degenerate:
                contact_dof.append(b)
                kc.append(ax.suspension_stiffness)
                cc.append(ax.suspension_damping)
            else:
                a = len(masses)
                masses.append(ax.axle_mass)
                springs.append((b, a, ax.suspension_stiffness, ax.suspension_damping))
                contact_dof.append(a)
                kc.append(ax.tyre_stiffness)
                cc.append(ax.tyre_damping)
        n = len(masses)
        K = np.zeros((n, n))
        C = np.zeros((n, n))
        for i, j, k, c in springs:
            K[np.ix_([i, j], [i, j])] += k * np.array([[1, -1], [-1, 1]])
            C[np.ix_([i, j], [i, j])] += c * np.array([[1, -1], [-1, 1]])
        self.n_dofs = n
        self.dof_mass = np.array(masses)
        self.stiffness = K
        self.damping = C
        self.body_dof = np.array(body_dof)
        self.contact_dof = np.array(contact_dof)
        self.contact_stiffness = np.array(kc, dtype=float)
        self.contact_damping = np.array(cc, dtype=float)
        self.maps = LumpedMaps(self.dof_mass, self.body_dof)
        self.axle_dofs = np.stack([self.body_dof, self.contact_dof], axis=1)
        self.equilibrium_map = np.zeros((n, self.n_axles))
        for i in range(self.n_axles):
            self.equilibrium_map[[body_dof[i], contact_dof[i]], i] = 1.0
        self.static_axle_loads = GRAVITY * np.array([ax.body_mass + ax.axle_mass for ax in axles])
        self.total_mass = float(self.dof_mass.sum())
        self.length = float(self.axle_offsets[-1])
        eng = config.engine
        self.engine_amplitude = np.asarray(eng.amplitude, dtype=float)
        self.engine_frequency = float(eng.frequency)
        self.engine_phase = np.asarray(eng.phase, dtype=float)
        self.axle_vehicle = np.array(getattr(config, "axle_vehicle", [0] * self.n_axles))
        # braking load transfer of each vehicle: its front axle vs the centroid of its rear
        # group (docs/model.md §2): (first axle, axles, mass, cg height, wheelbase) per vehicle
        members = getattr(config, "vehicles", (config,))
        self._load_groups = []
        for k, member in enumerate(members):
            idx = np.flatnonzero(self.axle_vehicle == k)
            rear = self.axle_offsets[idx[1:]] - self.axle_offsets[idx[0]]
            mass = (
                self.total_mass
                if len(members) == 1
                else float(sum(a.body_mass + a.axle_mass for a in member.axles))
            )
            wheelbase = float(rear.mean()) if rear.size else 0.0
            self._load_groups.append((int(idx[0]), idx.size, mass, member.cg_height, wheelbase))
        #: the (front) vehicle's load-transfer wheelbase (m)
        self.wheelbase = self._load_groups[0][4]

    # ------------------------------------------------------------------------------------
    def rigid_road_matrices(self) -> tuple[np.ndarray, np.ndarray]:
        """Stiffness and damping with the contact elements grounded (vehicle on a rigid road)."""
        K = self.stiffness.copy()
        C = self.damping.copy()
        K[self.contact_dof, self.contact_dof] += self.contact_stiffness
        C[self.contact_dof, self.contact_dof] += self.contact_damping
        return K, C

    def natural_frequencies(self) -> np.ndarray:
        """Undamped natural frequencies (Hz) on a rigid road, ascending."""
        K, _ = self.rigid_road_matrices()
        w2 = scipy.linalg.eigh(K, np.diag(self.dof_mass), eigvals_only=True)
        return np.sqrt(np.clip(w2, 0, None)) / (2 * np.pi)

    def engine_forces(self, t: np.ndarray) -> np.ndarray:
        """Engine excitation G_i sin(2 pi f t + phase_i) on each body (N, upward), (..., n)."""
        t = np.asarray(t, dtype=float)[..., None]
        return self.engine_amplitude * np.sin(
            2 * np.pi * self.engine_frequency * t + self.engine_phase
        )

    @property
    def has_engine(self) -> bool:
        """True when some engine excitation amplitude is non-zero."""
        return bool(np.any(self.engine_amplitude != 0.0))

    def load_transfer(self, acceleration: np.ndarray) -> np.ndarray:
        """Quasi-static longitudinal load transfer as vertical body forces (N, upward).

        With longitudinal acceleration a (m/s^2, negative when braking) the front axle gains
        dF = -m a h_cg / wheelbase of load, shared equally with opposite sign by the rear axles;
        in a platoon, each vehicle with its own m, h_cg and wheelbase. Shape (..., n_axles);
        zero for a single axle.
        """
        a = np.asarray(acceleration, dtype=float)[..., None]
        out = np.zeros((*a.shape[:-1], self.n_axles))
        for first, count, mass, height, wheelbase in self._load_groups:  # each vehicle
            if count < 2 or height == 0.0:
                continue
            dF = mass * a[..., 0] * height / wheelbase
            out[..., first] = dF  # front load grows by -dF: an upward force dF on the front body
            out[..., first + 1 : first + count] = -dF[..., None] / (count - 1)
        return out

    def horizontal_force(self, acceleration: np.ndarray) -> np.ndarray:
        """Total longitudinal tyre force m a (N) needed for the acceleration."""
        return self.total_mass * np.asarray(acceleration, dtype=float)

    def known_dof_forces(self, time, acceleration, lead: tuple[int, ...]) -> np.ndarray:
        """Return the engine excitation and load transfer on the body DOFs (N), (*lead, nv).

        :meth:`engine_forces` at ``time`` (s) and :meth:`load_transfer` of ``acceleration``
        (m/s^2; None or all zero: none), zero on the axle DOFs.
        """
        fv = np.zeros((*lead, self.n_dofs))
        body = self.body_dof
        if self.has_engine:
            fv[..., body] += self.engine_forces(time)
        if acceleration is not None and np.any(acceleration):
            fv[..., body] += self.load_transfer(acceleration)
        return fv

    def acceleration_forces(self) -> np.ndarray:
        """Return the load transfer of a unit acceleration on the body DOFs (N per m/s^2)."""
        f = np.zeros(self.n_dofs)
        f[self.body_dof] = self.load_transfer(1.0)
        return f

    def equilibrium_displacement(self, road_r: np.ndarray) -> np.ndarray:
        """Return the DOFs (m), (..., nv): every DOF of axle i at r(x_i) (docs/model.md §2).

        ``road_r`` (..., n): the road elevation under each axle (m).
        """
        road_r = np.asarray(road_r, dtype=float)
        z = np.zeros((*road_r.shape[:-1], self.n_dofs))
        for i in range(self.n_axles):
            for d in {int(self.body_dof[i]), int(self.contact_dof[i])}:
                z[..., d] = road_r[..., i]
        return z

    def logic_control_state(self, axle: int, contact_height) -> list[tuple[int, np.ndarray]]:
        """Return the contact DOF, then the body DOF (m) of axle ``axle`` entering at rest.

        The springs unstretched above the contact point at ``contact_height`` (m, (B,)):
        z_c = h + W_i / k_c, the body g m1 / k1 above it (paper Eqs. 3-5).
        """
        ax = self.config.axles[axle]
        cd = int(self.contact_dof[axle])
        bd = int(self.body_dof[axle])
        z_c = contact_height + self.static_axle_loads[axle] / self.contact_stiffness[axle]
        out = [(cd, z_c)]
        if bd != cd:
            out.append((bd, z_c + GRAVITY * ax.body_mass / ax.suspension_stiffness))
        return out

    def __repr__(self) -> str:
        """Return the name, axle count, mass (t) and axle offsets (m)."""
        return (
            f"IndependentAxleVehicle({self.config.name!r}, {self.n_axles} axles, "
            f"{self.total_mass / 1000:.3g} t, offsets={self.axle_offsets.tolist()})"
        )


# ------------------------------------------------------------------------------------------
# rigid-body vehicles (docs/model.md §6)
# ------------------------------------------------------------------------------------------


class RigidBodyVehicle(VehicleModel):
    """Rigid bodies with bounce and pitch on n axles (the 2D half-truck, docs/model.md §6).

    Degrees of freedom, upward from static equilibrium: the (tractor) body's bounce z (m) and
    pitch theta (rad, nose up positive) at its centre of gravity, for an articulated vehicle
    the trailer's pitch, then one hop DOF z_i (m) per axle, front to rear. Axle i lies
    d_i = cg_b - offset_i ahead of its body's centre of gravity (d_i > 0 in front of it), so
    the body above it moves z_b + d_i theta_b and its suspension deflects (extension
    positive) by z_b + d_i theta_b - z_i. Each axle is an unsprung mass on a tyre
    spring-dashpot bearing on the road (its contact element).

    A load-sharing group (a walking-beam or balanced leaf-spring tandem, an interconnected
    air-suspended tridem) carries the body on one suspension at the group's mean position, of
    the group's summed stiffness and damping, over the mean hop of its axles: the group's tyre
    loads are equal statically (for equal axle masses). Its beam's mass is lumped at the axles.

    An articulated vehicle (``trailer``) is a tractor and a semitrailer joined at the
    fifth-wheel pin: the vertical displacement is continuous there, z_2 + d_p2 theta_2 =
    z_1 + d_p1 theta_1 with d_pb the pin's distance ahead of body b's CG, which eliminates the
    trailer's bounce; the mass matrix in the remaining coordinates is then not diagonal.

    Its :class:`~vbi_env.core.vehicle_model.VehicleModel` maps are coupled
    (:class:`~vbi_env.core.vehicle_model.CoupledMaps`: M^-1 of the full mass matrix, the body
    point above each axle z_b + d_i theta_b), even where the mass matrix is diagonal.

    Parameters
    ----------
    body_mass : float
        Sprung (body) mass m (kg).
    pitch_inertia : float
        Body pitch moment of inertia about its centre of gravity I (kg m^2).
    cg_position : float
        Centre of gravity, m behind the front axle (strictly inside the wheelbase).
    cg_height : float
        Centre-of-gravity height above the road h (m): the longitudinal tyre forces act at
        the road, the inertia at the CG, so a longitudinal acceleration a loads the pitch DOF
        with the moment m_tot a h (no quasi-static load-transfer formula).
    axle_mass, suspension_stiffness, suspension_damping, tyre_stiffness, tyre_damping : \
sequence of float
        Per axle, front to rear: unsprung mass (kg, > 0), suspension k_s (N/m) and c_s
        (N s/m), tyre k_t (N/m, > 0) and c_t (N s/m).
    axle_spacing : sequence of float
        n - 1 distances (m) between consecutive axles, front to rear.
    load_sharing : sequence of sequence of int
        Groups of consecutive axle indices (0-based) on a load-sharing suspension.
    trailer : mapping, optional
        A semitrailer: ``mass`` (kg), ``pitch_inertia`` (kg m^2), ``cg_position`` and
        ``pin_position`` (m behind the front axle), ``cg_height`` and ``pin_height`` (m),
        ``first_axle`` (index of its first axle). The first body is then the tractor.
    name : str
        Label.
    config : object, optional
        The configuration the vehicle was built from (kept as ``config``).
    """

    rigid = True

    def __init__(
        self,
        *,
        body_mass: float,
        pitch_inertia: float,
        cg_position: float,
        cg_height: float,
        axle_mass,
        suspension_stiffness,
        suspension_damping,
        tyre_stiffness,
        tyre_damping,
        axle_spacing,
        load_sharing=(),
        trailer=None,
        name: str = "custom",
        config=None,
    ):
        self.config = config
        self.name = name
        m_u = np.asarray(axle_mass, dtype=float)
        n = m_u.size
        self.n_axles = n
        self.axle_offsets = np.concatenate([[0.0], np.cumsum(np.asarray(axle_spacing, float))])
        self.body_mass = float(body_mass)
        self.pitch_inertia = float(pitch_inertia)
        self.cg_position = float(cg_position)
        self.cg_height = float(cg_height)
        self.trailer = None if trailer is None else dict(trailer)
        self.load_sharing = tuple(tuple(int(i) for i in group) for group in load_sharing)
        # bodies: (mass, inertia, cg position behind the front axle, cg height); axle -> body
        bodies = [(self.body_mass, self.pitch_inertia, self.cg_position, self.cg_height)]
        owner = np.zeros(n, dtype=int)
        if self.trailer is not None:
            t = self.trailer
            bodies.append((t["mass"], t["pitch_inertia"], t["cg_position"], t["cg_height"]))
            owner[int(t["first_axle"]) :] = 1
        nb = len(bodies)
        self.n_bodies = nb
        self.axle_body = owner
        cg = np.array([b[2] for b in bodies])
        #: distances of the axles ahead of their body's centre of gravity (m)
        self.lever_arms = cg[owner] - self.axle_offsets
        ks = np.asarray(suspension_stiffness, dtype=float)
        cs = np.asarray(suspension_damping, dtype=float)
        #: each axle's unsprung mass (kg), suspension stiffness (N/m) and damping (N s/m), and
        #: the axle spacings as given (m, front to rear)
        self.axle_mass = m_u.copy()
        self.suspension_stiffness = ks.copy()
        self.suspension_damping = cs.copy()
        self.axle_spacing = np.asarray(axle_spacing, dtype=float).copy()
        # full coordinates: (z_b, theta_b) per body, then the axles' hops
        nf = 2 * nb + n
        m_full = np.concatenate([[v for b in bodies for v in (b[0], b[1])], m_u])
        # suspension elements: (body, body point d, axle weights w, k, c); the deflection is
        # z_b + d theta_b - sum w_i z_i
        grouped = {i for group in self.load_sharing for i in group}
        elements = [
            (owner[i], self.lever_arms[i], {i: 1.0}, ks[i], cs[i])
            for i in range(n)
            if i not in grouped
        ]
        for group in self.load_sharing:
            g = list(group)
            d = float(np.mean(self.lever_arms[g]))
            w = {i: 1.0 / len(g) for i in g}
            elements.append((owner[g[0]], d, w, ks[g].sum(), cs[g].sum()))
        K = np.zeros((nf, nf))
        C = np.zeros((nf, nf))
        for body, d, weights, k, c in elements:
            row = np.zeros(nf)
            row[2 * body], row[2 * body + 1] = 1.0, d
            for i, w in weights.items():
                row[2 * nb + i] = -w
            K += k * np.outer(row, row)
            C += c * np.outer(row, row)
        # independent coordinates q = T^-1 (full): the fifth-wheel pin eliminates the trailer's
        # bounce, z_2 = z_1 + d_p1 theta_1 - d_p2 theta_2 (vertical displacement continuous)
        if nb == 1:
            T = np.eye(nf)
        else:
            x_pin = float(self.trailer["pin_position"])
            T = np.zeros((nf, nf - 1))
            T[0, 0] = T[1, 1] = T[3, 2] = 1.0
            T[2, 0], T[2, 1], T[2, 2] = 1.0, cg[0] - x_pin, -(cg[1] - x_pin)
            T[2 * nb :, 3:] = np.eye(n)
        self.constraint = T
        nv = T.shape[1]
        self.n_dofs = nv
        self.mass_matrix = T.T @ (m_full[:, None] * T)
        diagonal = not np.any(self.mass_matrix - np.diag(np.diag(self.mass_matrix)))
        #: DOF masses (kg, kg m^2) when the mass matrix is diagonal (a single body), else None
        self.dof_mass = np.diag(self.mass_matrix).copy() if diagonal else None
        self.stiffness = T.T @ K @ T
        self.damping = T.T @ C @ T
        self.contact_dof = nv - n + np.arange(n)
        self.contact_stiffness = np.asarray(tyre_stiffness, dtype=float).copy()
        self.contact_damping = np.asarray(tyre_damping, dtype=float).copy()
        #: body displacement above each axle per unit DOF: z_b + d_i theta_b, (n, nv)
        P = np.zeros((n, nf))
        P[np.arange(n), 2 * owner] = 1.0
        P[np.arange(n), 2 * owner + 1] = self.lever_arms
        self.body_point_map = P @ T
        self.maps = CoupledMaps(self.mass_matrix, self.body_point_map)
        self.body_dof = np.arange(nv - n)
        self.axle_vehicle = np.zeros(n, dtype=int)  # one vehicle (no rigid-body platoons)
        self.total_mass = float(sum(b[0] for b in bodies) + m_u.sum())
        self.length = float(self.axle_offsets[-1])
        self.wheelbase = self.length
        self.engine_amplitude = np.zeros(n)
        self.engine_frequency = 0.0
        self.engine_phase = np.zeros(n)
        self._bodies = bodies
        self._body_axle_mass = np.array([m_u[owner == b].sum() for b in range(nb)])
        K_rr, _ = self.rigid_road_matrices()
        # static equilibrium: gravity on the bodies (at their CGs: no pitch moment), the axles
        g_full = np.zeros(nf)
        g_full[0 : 2 * nb : 2] = [-GRAVITY * b[0] for b in bodies]
        g_full[2 * nb :] = -GRAVITY * m_u
        u = np.linalg.solve(K_rr, T.T @ g_full)
        #: static tyre loads (N, front to rear, compression positive), statically
        #: indeterminate for three or more independent axles on a body: from K u = f
        self.static_axle_loads = -self.contact_stiffness * u[self.contact_dof]
        grounded = np.zeros((nv, n))
        grounded[self.contact_dof, np.arange(n)] = self.contact_stiffness
        #: vehicle DOFs at rest on a road of unit elevation under axle i, (nv, n)
        self.equilibrium_map = np.linalg.solve(K_rr, grounded)
        self._pitch_per_accel = self._pitch_moments_per_acceleration()

    def independent_axle_table(self) -> dict:
        """Return this vehicle as independent two-mass axles carrying its static axle loads.

        Each axle keeps its unsprung mass, suspension and tyre; its body mass is its static
        axle load / g less the axle mass, so that the vehicle weighs what this one does and
        loads each axle as it does. What is lost: the bodies' pitch, the load sharing and the
        articulation (independent axles interact only through the deck, docs/model.md §2).

        Returns
        -------
        dict
            A ``vehicle`` table of an independent-axle vehicle (kg, N/m, N s/m, m), named
            ``"<name>-independent-axles"``.
        """
        body = self.static_axle_loads / GRAVITY - self.axle_mass
        axles = [
            {
                "body_mass": float(body[i]),
                "axle_mass": float(self.axle_mass[i]),
                "suspension_stiffness": float(self.suspension_stiffness[i]),
                "suspension_damping": float(self.suspension_damping[i]),
                "tyre_stiffness": float(self.contact_stiffness[i]),
                "tyre_damping": float(self.contact_damping[i]),
            }
            for i in range(self.n_axles)
        ]
        return {
            "name": f"{self.name}-independent-axles",
            "axles": axles,
            "axle_spacing": [float(d) for d in self.axle_spacing],
        }

    @classmethod
    def from_config(cls, config) -> RigidBodyVehicle:
        """Build from a :class:`~vbi_env.config.RigidVehicleConfig` (kept as ``config``)."""
        b, axles, t = config.body, config.axles, config.trailer
        trailer = None
        if t is not None:
            trailer = {
                "mass": t.mass,
                "pitch_inertia": t.pitch_inertia,
                "cg_position": t.cg_position,
                "cg_height": t.cg_height,
                "pin_position": t.pin_position,
                "pin_height": t.pin_height,
                "first_axle": t.first_axle,
            }
        return cls(
            body_mass=b.mass,
            pitch_inertia=b.pitch_inertia,
            cg_position=b.cg_position,
            cg_height=b.cg_height,
            axle_mass=[a.axle_mass for a in axles],
            suspension_stiffness=[a.suspension_stiffness for a in axles],
            suspension_damping=[a.suspension_damping for a in axles],
            tyre_stiffness=[a.tyre_stiffness for a in axles],
            tyre_damping=[a.tyre_damping for a in axles],
            axle_spacing=config.axle_spacing,
            load_sharing=config.load_sharing,
            trailer=trailer,
            name=config.name,
            config=config,
        )

    def actuator(self) -> LongitudinalActuator:
        """Return the vehicle's longitudinal actuators, for its total mass.

        They are its config's ``actuator`` table, else the defaults of
        :mod:`vbi_env.core.actuator`.
        """
        a = getattr(self.config, "actuator", None)
        if a is None:
            return LongitudinalActuator(self.total_mass)
        return LongitudinalActuator(
            self.total_mass,
            a.drive_time_constant,
            a.brake_time_constant,
            a.max_jerk,
            rolling_resistance=a.rolling_resistance,
            drag_area=a.drag_area,
            grade=a.grade,
        )

    # ------------------------------------------------------------------------------------
    def rigid_road_matrices(self) -> tuple[np.ndarray, np.ndarray]:
        """Stiffness (N/m, N/rad) and damping with the tyres grounded (on a rigid road)."""
        K = self.stiffness.copy()
        C = self.damping.copy()
        K[self.contact_dof, self.contact_dof] += self.contact_stiffness
        C[self.contact_dof, self.contact_dof] += self.contact_damping
        return K, C

    def modes(self) -> tuple[np.ndarray, np.ndarray]:
        """Undamped rigid-road modes: frequencies (Hz, ascending) and mass-normalised shapes.

        Returns
        -------
        frequencies : numpy.ndarray
            (nv,) natural frequencies (Hz).
        shapes : numpy.ndarray
            (nv, nv) mode shapes as columns (DOF order z, theta, z_1..z_n), phi' M phi = I.
        """
        K, _ = self.rigid_road_matrices()
        w2, shapes = scipy.linalg.eigh(K, self.mass_matrix)
        return np.sqrt(np.clip(w2, 0, None)) / (2 * np.pi), shapes

    def natural_frequencies(self) -> np.ndarray:
        """Undamped natural frequencies (Hz) on a rigid road, ascending."""
        return self.modes()[0]

    def damping_ratios(self) -> np.ndarray:
        """Damping ratios of the damped rigid-road modes, in the order of their frequencies.

        From the eigenvalues lambda of the first-order system: zeta = -Re(lambda) / |lambda|
        (one per complex pair; overdamped modes give their real eigenvalues, zeta >= 1).
        """
        K, C = self.rigid_road_matrices()
        nv = self.n_dofs
        Minv = np.linalg.inv(self.mass_matrix)
        A = np.zeros((2 * nv, 2 * nv))
        A[:nv, nv:] = np.eye(nv)
        A[nv:, :nv] = -Minv @ K
        A[nv:, nv:] = -Minv @ C
        lam = np.linalg.eigvals(A)
        lam = lam[lam.imag >= 0]
        order = np.argsort(np.abs(lam))
        lam = lam[order][:nv]
        return -lam.real / np.abs(lam)

    @property
    def has_engine(self) -> bool:
        """Rigid-body vehicles carry no engine excitation (always False)."""
        return False

    def engine_forces(self, t: np.ndarray) -> np.ndarray:
        """Zero engine forces (N), shape (..., n_axles)."""
        return np.zeros((*np.shape(t), self.n_axles))

    def _pitch_moments_per_acceleration(self) -> np.ndarray:
        """Generalised forces (nv,) of a unit longitudinal acceleration (per m/s^2).

        Each body's tyres carry a longitudinal force in proportion to their static loads (brake
        and drive shared by axle load, docs/vehicles.md) at the road, its inertia acts at its
        CG: a force F at height y loads body b's pitch with (h_b - y) F, nose up positive. The
        fifth-wheel pin, at ``pin_height``, passes the trailer the rest of its inertia.
        """
        nb = self.n_bodies
        Q = np.zeros(2 * nb + self.n_axles)
        share = np.array(
            [self.static_axle_loads[self.axle_body == b].sum() / GRAVITY for b in range(nb)]
        )
        h = np.array([b[3] for b in self._bodies])
        if nb == 1:
            Q[1] = self.total_mass * h[0]
        else:
            trailer_mass = self._bodies[1][0] + self._body_axle_mass[1]
            pin = trailer_mass - share[1]  # forward force on the trailer at the pin
            hp = float(self.trailer["pin_height"])
            Q[1] = h[0] * share[0] - (h[0] - hp) * pin
            Q[3] = h[1] * share[1] + (h[1] - hp) * pin
        return self.constraint.T @ Q

    def pitch_moment(self, acceleration) -> np.ndarray:
        """Generalised pitch forces (N m, nose up positive) of a longitudinal acceleration.

        The tyres' longitudinal force acts at the road, the inertia at the centre of gravity:
        for one body the moment about the CG is m_tot a h (braking, a < 0, dives the nose).
        Returns (..., nv) for accelerations (...) (m/s^2).
        """
        return np.asarray(acceleration, dtype=float)[..., None] * self._pitch_per_accel

    def known_forces(self, time, acceleration) -> np.ndarray:
        """Generalised forces on the vehicle DOFs (N, N m) of the longitudinal acceleration.

        Parameters
        ----------
        time : array_like
            Time (s), shape (...); unused (no engine excitation).
        acceleration : array_like or None
            Longitudinal acceleration (m/s^2), broadcastable to ``time``.

        Returns
        -------
        numpy.ndarray
            (..., nv): the pitch moments of :meth:`pitch_moment`, zero on the other DOFs.
        """
        shape = np.shape(time)
        if acceleration is None:
            return np.zeros((*shape, self.n_dofs))
        a = np.broadcast_to(np.asarray(acceleration, dtype=float), shape)
        return self.pitch_moment(a)

    def horizontal_force(self, acceleration) -> np.ndarray:
        """Total longitudinal tyre force m_tot a (N) needed for the acceleration."""
        return self.total_mass * np.asarray(acceleration, dtype=float)

    def known_dof_forces(self, time, acceleration, lead: tuple[int, ...]) -> np.ndarray:
        """Return the pitch moments of ``acceleration`` (N m), (*lead, nv) (docs/model.md §6).

        ``time`` (s) is unused (no engine excitation); ``acceleration`` (m/s^2) None or all
        zero: zero forces.
        """
        fv = np.zeros((*lead, self.n_dofs))
        if acceleration is not None and np.any(acceleration):
            fv += self.pitch_moment(np.broadcast_to(acceleration, lead))
        return fv

    def acceleration_forces(self) -> np.ndarray:
        """Return the generalised pitch forces of a unit acceleration (N m per m/s^2), (nv,)."""
        return self.pitch_moment(1.0)

    def logic_control_state(self, axle: int, contact_height) -> list[tuple[int, np.ndarray]]:
        """Refuse (ConfigError): the logic-control entry is defined for independent axles."""
        raise ConfigError(
            "initial_state = 'logic-control' is not allowed for a rigid-body vehicle: "
            "the paper's logic-control entry is defined for independent axles (use "
            "'equilibrium')"
        )

    def equilibrium_displacement(self, road_r: np.ndarray) -> np.ndarray:
        """Return the vehicle DOFs (m, rad) at rest in static equilibrium on a road.

        ``road_r`` (..., n) are the road elevations under the axles (m); the DOFs, (..., nv),
        are measured from equilibrium on a flat road.
        """
        return np.asarray(road_r, dtype=float) @ self.equilibrium_map.T

    def energy(self, z: np.ndarray, zd: np.ndarray) -> np.ndarray:
        """Return the mechanical energy (J) on a rigid road.

        Kinetic plus the springs' strain energy, for displacements z and velocities zd
        (..., nv) from static equilibrium.
        """
        K, _ = self.rigid_road_matrices()
        kin = 0.5 * np.einsum("...i,ij,...j->...", zd, self.mass_matrix, zd)
        pot = 0.5 * np.einsum("...i,ij,...j->...", z, K, z)
        return kin + pot

    def __repr__(self) -> str:
        """Return the name, axle count, mass (t) and axle offsets (m)."""
        return (
            f"RigidBodyVehicle({self.name!r}, {self.n_axles} axles, "
            f"{self.total_mass / 1000:.3g} t, offsets={self.axle_offsets.tolist()})"
        )


def build_vehicle(config=None) -> IndependentAxleVehicle | RigidBodyVehicle:
    """Build a vehicle from a preset name, a dict or a config object.

    Parameters
    ----------
    config : str, dict, VehicleConfig, RigidVehicleConfig, a built vehicle or None
        A table with a ``body`` key (or such a preset) is a rigid-body vehicle
        (docs/model.md §6); anything else independent axles (§2); None is the paper's truck.
        A built vehicle is returned as it is. Keys and SI units: ``docs/envs.md``.

    Returns
    -------
    IndependentAxleVehicle or RigidBodyVehicle
        Both offer ``natural_frequencies()`` (Hz, ascending, rigid road, undamped) and
        ``static_axle_loads`` (N, front to rear, including the axle masses).

    Raises
    ------
    ConfigError
        If a key is unknown or a value is not allowed (the message names the key, the value
        and what is allowed).
    """
    if isinstance(config, IndependentAxleVehicle | RigidBodyVehicle):
        return config
    cfg = coerce_vehicle(config)
    if isinstance(cfg, RigidVehicleConfig):
        return RigidBodyVehicle.from_config(cfg)
    return IndependentAxleVehicle(cfg)


#: ``Vehicle``: the former name of :class:`IndependentAxleVehicle` (DeprecationWarning).
__getattr__ = deprecated_aliases(
    __name__, {"Vehicle": ("vbi_env.core.vehicle.IndependentAxleVehicle", IndependentAxleVehicle)}
)
