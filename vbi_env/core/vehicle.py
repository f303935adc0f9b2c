"""The n-axle vehicle: independent two-mass axles (paper Fig. 2, Eqs. 1-2, Table 2).

Vertical coordinates are measured upward from static equilibrium, so gravity appears only as
the static axle loads W_i = (m1_i + m2_i) g carried by the deck. Each axle contributes a body
DOF (sprung mass m1 on the suspension k1, d1) and, unless it is a degenerate sprung mass, an
axle DOF (unsprung mass m2 on the tyre k2, d2). The "contact element" of an axle is its tyre,
or for a degenerate axle its suspension, bearing on the road/deck contact point.
"""

from __future__ import annotations

import numpy as np
import scipy.linalg

from vbi_env.config import VehicleConfig

__all__ = ["GRAVITY", "Vehicle", "build_vehicle"]

#: Standard gravity (m/s^2).
GRAVITY = 9.81


class Vehicle:
    """Matrices and loads of an n-axle vehicle (SI units).

    Attributes: ``axle_offsets`` (m behind the front axle), ``dof_mass`` (kg), ``stiffness``
    and ``damping`` (internal, suspension only; N/m, N s/m), ``contact_dof``,
    ``contact_stiffness``/``contact_damping`` of the element bearing on the road, ``body_dof``
    and ``static_axle_loads`` (N).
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
        self.static_axle_loads = GRAVITY * np.array([ax.body_mass + ax.axle_mass for ax in axles])
        self.total_mass = float(self.dof_mass.sum())
        self.length = float(self.axle_offsets[-1])
        eng = config.engine
        self.engine_amplitude = np.asarray(eng.amplitude, dtype=float)
        self.engine_frequency = float(eng.frequency)
        self.engine_phase = np.asarray(eng.phase, dtype=float)
        # braking load transfer: front axle vs the centroid of the rear group (MODEL.md Sec. 2)
        if self.n_axles > 1:
            self.wheelbase = float(self.axle_offsets[1:].mean())
        else:
            self.wheelbase = 0.0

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
        return bool(np.any(self.engine_amplitude != 0.0))

    def load_transfer(self, acceleration: np.ndarray) -> np.ndarray:
        """Quasi-static longitudinal load transfer as vertical body forces (N, upward).

        With longitudinal acceleration a (m/s^2, negative when braking) the front axle gains
        dF = -m a h_cg / wheelbase of load, shared equally with opposite sign by the rear axles.
        Shape (..., n_axles); zero for a single axle.
        """
        a = np.asarray(acceleration, dtype=float)[..., None]
        out = np.zeros((*a.shape[:-1], self.n_axles))
        if self.n_axles < 2 or self.config.cg_height == 0.0:
            return out
        dF = self.total_mass * a[..., 0] * self.config.cg_height / self.wheelbase
        out[..., 0] = dF  # front load grows by -dF: an upward force dF on the front body
        out[..., 1:] = -dF[..., None] / (self.n_axles - 1)
        return out

    def horizontal_force(self, acceleration: np.ndarray) -> np.ndarray:
        """Total longitudinal tyre force m a (N) needed for the acceleration."""
        return self.total_mass * np.asarray(acceleration, dtype=float)

    def __repr__(self) -> str:
        return (
            f"Vehicle({self.config.name!r}, {self.n_axles} axles, "
            f"{self.total_mass / 1000:.3g} t, offsets={self.axle_offsets.tolist()})"
        )


def build_vehicle(config=None) -> Vehicle:
    """Build a :class:`Vehicle` from a preset name, a dict or a :class:`VehicleConfig`."""
    if isinstance(config, Vehicle):
        return config
    return Vehicle(VehicleConfig.coerce(config))
