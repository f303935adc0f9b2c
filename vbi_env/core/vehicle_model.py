"""The one interface of every vehicle kind to the coupled model (docs/model.md §2, §6, §13).

The coupled model (:class:`~vbi_env.core.model.CoupledModel`), its integrators, responses
and the kernel's packing see a vehicle only through :class:`VehicleModel`: its DOFs'
stiffness and damping, its mass matrix and the body points above its axles as
:class:`VehicleMaps` onto the coupled system, its contact points (the DOF, stiffness and
damping bearing on the road under each axle) and static axle loads, the known forces on its
DOFs (engine excitation, the load transfer or pitch moments of a longitudinal acceleration)
and its static equilibrium on a road. The kinds implement it in
:mod:`vbi_env.core.vehicle` (independent axles, rigid bodies, articulated rigid bodies) and
:mod:`vbi_env.core.traffic` (several vehicles, their DOFs stacked block-diagonally).

The maps come in two forms, each applying M^-1 as the kind always has (so that a vehicle's
floats do not depend on the path that asks for them):

- :class:`LumpedMaps`: a diagonal (lumped) mass matrix whose body point above each axle is one
  DOF, the independent-axle vehicle (each axle's DOFs a block of their own: the block-diagonal
  case, which the compiled kernel advances axle by axle, :attr:`VehicleModel.axle_dofs`);
- :class:`CoupledMaps`: a full mass matrix (inverted once) and body points that combine DOFs
  (bounce and pitch of a rigid body, an articulated trailer's constraint).

A traffic of vehicles stacks its members' maps (:func:`stack_maps`): lumped if every member's
are, else coupled over the block-diagonal mass matrix.
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from collections.abc import Sequence

import numpy as np

__all__ = ["CoupledMaps", "LumpedMaps", "VehicleMaps", "VehicleModel", "stack_maps"]


class VehicleMaps(ABC):
    """A vehicle's mass matrix and body points as the coupled system applies them.

    Attributes
    ----------
    mass_matrix : numpy.ndarray
        Mass matrix M (kg, kg m^2), shape (nv, nv).
    body_point_map : numpy.ndarray
        Body displacement above each axle per unit DOF, shape (n, nv).
    """

    mass_matrix: np.ndarray
    body_point_map: np.ndarray

    @abstractmethod
    def first_order_rows(
        self, stiffness: np.ndarray, damping: np.ndarray
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Return -M^-1 K (1/s^2), -M^-1 C (1/s) and M^-1 (1/kg), each (nv, nv).

        The acceleration rows of the vehicle's first-order system z'' = M^-1 (f - K z - C z').

        Parameters
        ----------
        stiffness, damping : numpy.ndarray
            K (N/m, N m/rad) and C (N s/m), shape (nv, nv).
        """

    @abstractmethod
    def accelerations(self, forces: np.ndarray) -> np.ndarray:
        """Return the DOF accelerations M^-1 f (m/s^2, rad/s^2) of forces (..., nv) (N, N m)."""

    @abstractmethod
    def body_points(self, dof_values: np.ndarray) -> np.ndarray:
        """Return the body point above each axle, (..., n), of DOF values (..., nv).

        Displacements (m), velocities (m/s) or accelerations (m/s^2) alike: the map is linear.
        """

    @abstractmethod
    def body_acceleration_maps(
        self, stiffness: np.ndarray, damping: np.ndarray, contact_dof: np.ndarray
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """Return the maps of the body accelerations above the axles, P M^-1 (f - K z - C z' - T).

        Returns
        -------
        from_z, from_zd : numpy.ndarray
            Per unit DOF displacement (1/s^2) and velocity (1/s), shape (nv, n).
        from_T : numpy.ndarray
            Per unit tyre force (extension positive) on each contact DOF (1/kg), shape (n, n).
        from_f : numpy.ndarray
            Per unit known DOF force (1/kg), shape (nv, n).
        """


class LumpedMaps(VehicleMaps):
    """A diagonal mass matrix; the body above axle i is DOF ``body_dof[i]``.

    Parameters
    ----------
    dof_mass : array_like
        Mass of each DOF (kg), shape (nv,).
    body_dof : array_like
        The body DOF of each axle, shape (n,).
    """

    def __init__(self, dof_mass, body_dof):
        self.dof_mass = np.asarray(dof_mass, dtype=float)
        self.body_dof = np.asarray(body_dof, dtype=int)
        n, nv = self.body_dof.size, self.dof_mass.size
        self.mass_matrix = np.diag(self.dof_mass)
        self.body_point_map = np.zeros((n, nv))
        self.body_point_map[np.arange(n), self.body_dof] = 1.0

    def first_order_rows(self, stiffness, damping):
        """Return -K / m, -C / m and diag(1 / m) (rows divided by the DOF masses)."""
        Mv = self.dof_mass
        return -stiffness / Mv[:, None], -damping / Mv[:, None], np.diag(1.0 / Mv)

    def accelerations(self, forces):
        """Return f / m per DOF (m/s^2)."""
        return forces / self.dof_mass

    def body_points(self, dof_values):
        """Return the body DOFs' values, (..., n)."""
        return dof_values[..., self.body_dof]

    def body_acceleration_maps(self, stiffness, damping, contact_dof):
        """Return the body rows of -K / m, -C / m, -1 / m and 1 / m (transposed)."""
        body = self.body_dof
        n, nv = body.size, self.dof_mass.size
        mb = self.dof_mass[body]
        from_T = np.zeros((n, n))
        for i in range(n):
            for a in range(n):
                if contact_dof[i] == body[a]:
                    from_T[i, a] = -1.0 / mb[a]
        from_f = np.zeros((nv, n))
        from_f[body, np.arange(n)] = 1.0 / mb
        return -stiffness[body].T / mb, -damping[body].T / mb, from_T, from_f


class CoupledMaps(VehicleMaps):
    """A full mass matrix, inverted once; body points that combine DOFs.

    Parameters
    ----------
    mass_matrix : array_like
        M (kg, kg m^2), shape (nv, nv), symmetric positive definite.
    body_point_map : array_like
        Body displacement above each axle per unit DOF (z_b + d_i theta_b), shape (n, nv).
    """

    def __init__(self, mass_matrix, body_point_map):
        self.mass_matrix = np.asarray(mass_matrix, dtype=float)
        self.body_point_map = np.asarray(body_point_map, dtype=float)
        #: M^-1 (1/kg, 1/(kg m^2)), shape (nv, nv)
        self.mass_inverse = np.linalg.inv(self.mass_matrix)

    def first_order_rows(self, stiffness, damping):
        """Return -M^-1 K, -M^-1 C and M^-1 (matrix products)."""
        Minv = self.mass_inverse
        return -Minv @ stiffness, -Minv @ damping, Minv

    def accelerations(self, forces):
        """Return f M^-T (m/s^2, rad/s^2)."""
        return forces @ self.mass_inverse.T

    def body_points(self, dof_values):
        """Return P z for DOF values z (..., nv)."""
        return dof_values @ self.body_point_map.T

    def body_acceleration_maps(self, stiffness, damping, contact_dof):
        """Return -(P M^-1 K)^T, -(P M^-1 C)^T, -(P M^-1)[:, contact]^T and (P M^-1)^T."""
        PM = self.body_point_map @ self.mass_inverse  # (n, nv)
        return -(PM @ stiffness).T, -(PM @ damping).T, -PM[:, contact_dof].T, PM.T


def stack_maps(
    maps: Sequence[VehicleMaps], dof_slices: Sequence[slice], axle_slices: Sequence[slice]
) -> VehicleMaps:
    """Return the maps of vehicles whose DOFs and axles are stacked block-diagonally.

    Lumped if every member's maps are (its DOF masses and body DOFs concatenated), else
    coupled over the block-diagonal mass matrix and body-point map.

    Parameters
    ----------
    maps : sequence of VehicleMaps
        Each member's maps, in order.
    dof_slices, axle_slices : sequence of slice
        Each member's DOFs and axles in the stacked vehicle.
    """
    if all(isinstance(m, LumpedMaps) for m in maps):
        return LumpedMaps(
            np.concatenate([m.dof_mass for m in maps]),
            np.concatenate([d.start + m.body_dof for m, d in zip(maps, dof_slices, strict=True)]),
        )
    nv = dof_slices[-1].stop
    n = axle_slices[-1].stop
    M, P = np.zeros((nv, nv)), np.zeros((n, nv))
    for m, dofs, axles in zip(maps, dof_slices, axle_slices, strict=True):
        M[dofs, dofs] = m.mass_matrix
        P[axles, dofs] = m.body_point_map
    return CoupledMaps(M, P)


class VehicleModel(ABC):
    """What the coupled model needs of a vehicle (SI units; upward from static equilibrium).

    Attributes
    ----------
    n_axles, n_dofs : int
        Axles n and DOFs nv.
    axle_offsets : numpy.ndarray
        Axle positions (m behind the front axle), shape (n,).
    axle_vehicle : numpy.ndarray
        Index of the vehicle of each axle, shape (n,).
    stiffness, damping : numpy.ndarray
        Internal matrices without the contact elements (N/m, N s/m), shape (nv, nv).
    maps : VehicleMaps
        The mass matrix and body points onto the coupled system.
    contact_dof : numpy.ndarray
        DOF of the element bearing on the road under each axle, shape (n,).
    contact_stiffness, contact_damping : numpy.ndarray
        Stiffness (N/m) and damping (N s/m) of that element, shape (n,).
    static_axle_loads : numpy.ndarray
        Static axle loads (N, compression positive), shape (n,).
    total_mass, length : float
        Total mass (kg); front-to-rear-axle distance (m).
    engine_frequency : float
        Engine excitation frequency (Hz; 0 without one).
    equilibrium_map : numpy.ndarray
        Vehicle DOFs at rest on a road of unit elevation under each axle, shape (nv, n).
    """

    #: (n, 2) body and contact DOF of each axle when each axle's DOFs form a block of their own
    #: (the matrices block diagonal per axle, the mass lumped), else None
    axle_dofs: np.ndarray | None = None

    @property
    @abstractmethod
    def has_engine(self) -> bool:
        """Whether some engine excitation amplitude is non-zero."""

    @abstractmethod
    def natural_frequencies(self) -> np.ndarray:
        """Undamped natural frequencies (Hz) on a rigid road, ascending."""

    @abstractmethod
    def known_dof_forces(self, time, acceleration, lead: tuple[int, ...]) -> np.ndarray:
        """Return the known forces on the DOFs (N, N m), shape (*lead, nv).

        Parameters
        ----------
        time : array_like
            Time (s), broadcasting against ``lead`` (the engine excitation's phase).
        acceleration : array_like or None
            Longitudinal acceleration (m/s^2) broadcasting against ``lead`` (for a traffic:
            one per entry on a last axis); None or all zero: no load transfer.
        lead : tuple of int
            The leading shape.
        """

    @abstractmethod
    def acceleration_forces(self) -> np.ndarray:
        """Return the known DOF forces (N, N m) per unit longitudinal acceleration, (nv,)."""

    @abstractmethod
    def equilibrium_displacement(self, road_r: np.ndarray) -> np.ndarray:
        """Return the DOFs (m, rad), (..., nv), at rest on the road ``road_r`` (..., n) (m)."""

    @abstractmethod
    def logic_control_state(self, axle: int, contact_height) -> list[tuple[int, np.ndarray]]:
        """Return the (DOF, displacement (m)) pairs of axle ``axle`` entering the deck at rest.

        The paper's logic-control entry (Eqs. 3-5): springs unstretched above the contact
        point at ``contact_height`` (m, shape (B,)). Raises ConfigError where the kind has
        none.
        """
