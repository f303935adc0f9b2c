"""Independent closed-form and semi-analytic reference solutions of a simply supported beam.

Written from the textbook equations of an Euler-Bernoulli beam, simply supported and undamped:
its exact modes phi_n(x) = sin(n pi x / L) with omega_n = (n pi / L)^2 sqrt(EI / m), the exact
static deflection of point loads, Frýba's modal series of a moving constant force, and a modal
solution of a vehicle crossing the beam. This module imports nothing from ``vbi_env`` (numpy
and scipy only) and must stay so: its independence from the finite-element model (Hermite
elements, FE modes, the coupled solvers of :mod:`vbi_env.core.model` and
:mod:`vbi_env.core.reference`) is the point, since a check of the FE model against code it
shares proves nothing. Validation only: ``tests/core`` and ``scripts/make_validation_docs.py``
(``docs/validation.md`` §3 and §10) use it; no simulation path does.

It also defines Frýba's validation case once (:data:`FRYBA_BEAM`, :func:`fryba_vehicle`), as
plain config dicts in the schema a user passes to ``vbi_env.simulate``.
"""

from __future__ import annotations

import itertools
from typing import Any

import numpy as np
from scipy.integrate import solve_ivp

__all__ = [
    "FRYBA_AREA",
    "FRYBA_BEAM",
    "FRYBA_DENSITY",
    "FRYBA_FLEXURAL_RIGIDITY",
    "FRYBA_FORCE",
    "FRYBA_LENGTH",
    "FRYBA_MASS_PER_LENGTH",
    "FRYBA_SECOND_MOMENT",
    "FRYBA_YOUNGS_MODULUS",
    "fryba_vehicle",
    "modal_crossing_deflection",
    "modal_series_daf",
    "natural_frequency",
    "static_midspan_deflection",
]

# ------------------------------------------------------------------ Frýba's validation case
#: Span of Frýba's validation beam (m).
FRYBA_LENGTH = 20.0
#: Young's modulus (Pa), second moment of area (m^4), density (kg/m^3), area (m^2).
FRYBA_YOUNGS_MODULUS, FRYBA_SECOND_MOMENT, FRYBA_DENSITY, FRYBA_AREA = 3.0e10, 0.4, 2500.0, 1.0
#: Flexural rigidity EI (N m^2).
FRYBA_FLEXURAL_RIGIDITY = FRYBA_YOUNGS_MODULUS * FRYBA_SECOND_MOMENT
#: Mass per unit length (kg/m).
FRYBA_MASS_PER_LENGTH = FRYBA_DENSITY * FRYBA_AREA
#: The moving force (N); the DAF does not depend on it.
FRYBA_FORCE = 1.0e5

#: The beam as a bridge config: 40 Hermite elements of 0.5 m, undamped.
FRYBA_BEAM: dict[str, Any] = {
    "spans": [FRYBA_LENGTH],
    "youngs_modulus": FRYBA_YOUNGS_MODULUS,
    "density": FRYBA_DENSITY,
    "area": FRYBA_AREA,
    "second_moment": FRYBA_SECOND_MOMENT,
    "element_length": 0.5,
    "damping": {"ratio": 0.0},
}


def fryba_vehicle(gravity: float) -> dict[str, Any]:
    """Return the moving force of Frýba's case as a vehicle config (a fresh dict).

    A single sprung mass whose weight is :data:`FRYBA_FORCE`; with ``interaction=False`` only
    that weight matters. The gravity is the caller's (``vbi_env.core.constants.GRAVITY``), so
    that this module imports nothing from the package.

    Parameters
    ----------
    gravity : float
        Acceleration of gravity (m/s^2) that turns the mass into the weight.

    Returns
    -------
    dict
        A vehicle config: one axle, body mass ``FRYBA_FORCE / gravity`` (kg), no axle mass.
    """
    return {
        "axles": [
            {
                "body_mass": FRYBA_FORCE / gravity,
                "axle_mass": 0.0,
                "suspension_stiffness": 1.0e6,
                "suspension_damping": 0.0,
                "tyre_stiffness": None,
                "tyre_damping": None,
            }
        ],
        "axle_spacing": [],
    }


# ------------------------------------------------------------------------- the beam's modes
def natural_frequency(
    mode: int, *, length: float, flexural_rigidity: float, mass_per_length: float
) -> float:
    """Return the n-th natural frequency of the beam, f_n = (n pi / L)^2 sqrt(EI / m) / (2 pi).

    Parameters
    ----------
    mode : int
        Mode number n >= 1.
    length : float
        Span L (m).
    flexural_rigidity : float
        EI (N m^2).
    mass_per_length : float
        m (kg/m).

    Returns
    -------
    float
        f_n (Hz).
    """
    return (mode * np.pi / length) ** 2 * np.sqrt(flexural_rigidity / mass_per_length) / (2 * np.pi)


def static_midspan_deflection(
    positions: np.ndarray, loads: np.ndarray, length: float, flexural_rigidity: float
) -> np.ndarray:
    """Return the exact static midspan deflection of point loads on the simply supported beam.

    A load P at distance a from the nearer support deflects the midspan by
    P a (3 L^2 - 4 a^2) / (48 EI); loads off the beam (outside [0, L]) contribute nothing.

    Parameters
    ----------
    positions : array_like
        Load positions x (m) from the left support, shape (..., n_loads).
    loads : array_like
        Downward point loads (N), broadcastable to ``positions``.
    length : float
        Span L (m).
    flexural_rigidity : float
        EI (N m^2).

    Returns
    -------
    numpy.ndarray
        Midspan deflection (m, downward), the sum over the last axis, shape (...).
    """
    positions = np.asarray(positions, dtype=float)
    a = np.minimum(positions, length - positions)
    on = (positions >= 0) & (positions <= length)
    share = loads * a * (3 * length**2 - 4 * a**2) / (48 * flexural_rigidity)
    return np.sum(np.where(on, share, 0.0), axis=-1)


# --------------------------------------------------------------- Frýba's moving force series
def modal_series_daf(
    speed_parameter: float,
    *,
    length: float,
    flexural_rigidity: float,
    mass_per_length: float,
    n_modes: int = 200,
    n_times: int = 40001,
) -> float:
    """Return the DAF of a constant force crossing the undamped beam, by Frýba's modal series.

    Frýba (*Vibration of Solids and Structures under Moving Loads*, 1972, ch. 1): the force P
    enters at t = 0 and crosses at v = alpha 2 f_1 L; mode n responds with
    q_n(t) = 2 P / (m L omega_n^2) (sin(n Omega t) - a_n sin(omega_n t)) / (1 - a_n^2),
    Omega = pi v / L, a_n = n Omega / omega_n (its limit at resonance, a_n = 1). The DAF is the
    largest midspan deflection while the force is on the beam (``n_times`` instants over
    [0, L / v]) over the exact static one, P L^3 / (48 EI); it does not depend on P.

    Parameters
    ----------
    speed_parameter : float
        alpha = v / (2 f_1 L) (dimensionless), > 0.
    length : float
        Span L (m).
    flexural_rigidity : float
        EI (N m^2).
    mass_per_length : float
        m (kg/m).
    n_modes : int
        Number of modes of the series.
    n_times : int
        Number of instants sampled over the passage.

    Returns
    -------
    float
        The dynamic amplification factor (dimensionless).
    """
    first_frequency = natural_frequency(
        1, length=length, flexural_rigidity=flexural_rigidity, mass_per_length=mass_per_length
    )
    speed = speed_parameter * 2 * first_frequency * length
    t = np.linspace(0.0, length / speed, n_times)
    first_omega = 2 * np.pi * first_frequency
    forcing_omega = np.pi * speed / length
    deflection = np.zeros_like(t)  # per unit force (m/N)
    for n in range(1, n_modes + 1):
        omega = n * n * first_omega
        ratio = n * forcing_omega / omega
        if abs(ratio - 1.0) < 1e-9:
            term = 0.5 * (np.sin(omega * t) - omega * t * np.cos(omega * t))
        else:
            term = (np.sin(n * forcing_omega * t) - ratio * np.sin(omega * t)) / (1 - ratio**2)
        deflection += 2 / (mass_per_length * length * omega**2) * term * np.sin(n * np.pi / 2)
    static = length**3 / (48 * flexural_rigidity)
    return float(np.abs(deflection).max() / static)


# ---------------------------------------------------------------- a vehicle crossing the beam
def modal_crossing_deflection(
    *,
    length: float,
    flexural_rigidity: float,
    mass_per_length: float,
    n_modes: int,
    mass_matrix: np.ndarray,
    stiffness_matrix: np.ndarray,
    damping_matrix: np.ndarray,
    contact_dof: np.ndarray,
    tyre_stiffness: np.ndarray,
    tyre_damping: np.ndarray,
    axle_offsets: np.ndarray,
    axle_loads: np.ndarray,
    speed: float,
    times: np.ndarray,
    rtol: float = 1e-9,
) -> np.ndarray:
    """Return the midspan deflection of a vehicle crossing the beam, by a modal solution.

    The beam's first ``n_modes`` exact modes (undamped) and the vehicle's DOFs, coupled by the
    tyres at the axles (the deck velocity under an axle includes its convective part
    v dw/dx), integrated by scipy's DOP853 between the instants at which an axle enters or
    leaves the beam. The modes left out contribute their quasi-static share of the midspan
    deflection (mode acceleration), from :func:`static_midspan_deflection`. The front axle
    enters at t = 0; vehicle coordinates are measured from static equilibrium on a flat rigid
    road, where the vehicle starts at rest, the beam at rest.

    Parameters
    ----------
    length : float
        Span L (m).
    flexural_rigidity : float
        EI (N m^2).
    mass_per_length : float
        m (kg/m).
    n_modes : int
        Number of beam modes integrated.
    mass_matrix, stiffness_matrix, damping_matrix : numpy.ndarray
        The vehicle's mass (kg, kg m^2), stiffness (N/m, N m/rad) and damping (N s/m) matrices
        without the tyres, shape (n_dofs, n_dofs).
    contact_dof : array_like of int
        The vehicle DOF on each axle's tyre, shape (n_axles,).
    tyre_stiffness, tyre_damping : array_like
        Each tyre's stiffness (N/m) and damping (N s/m), shape (n_axles,).
    axle_offsets : numpy.ndarray
        Each axle's distance behind the front axle (m), shape (n_axles,).
    axle_loads : numpy.ndarray
        Static axle loads (N), shape (n_axles,).
    speed : float
        Constant speed v (m/s).
    times : numpy.ndarray
        Ascending instants (s) at which to return the deflection, from 0.
    rtol : float
        DOP853's relative tolerance.

    Returns
    -------
    numpy.ndarray
        Midspan deflection (m, downward) at ``times``, shape (n_times,).
    """
    n = np.arange(1, n_modes + 1)
    wavenumber = n * np.pi / length
    omega = wavenumber**2 * np.sqrt(flexural_rigidity / mass_per_length)
    modal_mass = mass_per_length * length / 2
    n_dofs = mass_matrix.shape[0]
    inverse_mass = np.linalg.inv(mass_matrix)
    contact_dof = np.asarray(contact_dof)

    def forces(t, y):
        q, qd = y[:n_modes], y[n_modes : 2 * n_modes]
        z, zd = y[2 * n_modes : 2 * n_modes + n_dofs], y[2 * n_modes + n_dofs :]
        x = speed * t - axle_offsets
        on = (x >= 0) & (x <= length)
        phi = np.where(on[:, None], np.sin(np.outer(x, wavenumber)), 0.0)  # (axles, modes)
        dphi = np.where(on[:, None], wavenumber * np.cos(np.outer(x, wavenumber)), 0.0)
        w = phi @ q
        wd = phi @ qd + speed * (dphi @ q)
        # tyre compression beyond static (upward on the axle): kt (w - z_c) + ct (w' - z_c')
        dynamic = tyre_stiffness * (w - z[contact_dof]) + tyre_damping * (wd - zd[contact_dof])
        deck = np.where(on, axle_loads + dynamic, 0.0)  # downward forces on the deck
        return x, phi, dynamic, deck

    def rhs(t, y):
        q, qd = y[:n_modes], y[n_modes : 2 * n_modes]
        z, zd = y[2 * n_modes : 2 * n_modes + n_dofs], y[2 * n_modes + n_dofs :]
        _, phi, dynamic, deck = forces(t, y)
        vehicle_force = np.zeros(n_dofs)
        np.add.at(vehicle_force, contact_dof, dynamic)
        zdd = inverse_mass @ (vehicle_force - stiffness_matrix @ z - damping_matrix @ zd)
        qdd = -(omega**2) * q - (phi.T @ deck) / modal_mass
        return np.concatenate([qd, qdd, zd, zdd])

    mid = np.sin(wavenumber * length / 2)
    events = sorted({0.0, *(axle_offsets / speed), *((axle_offsets + length) / speed)})
    events = [e for e in events if e < times[-1]] + [times[-1]]
    y = np.zeros(2 * n_modes + 2 * n_dofs)
    out = np.zeros(times.size)
    for t0, t1 in itertools.pairwise(events):
        sel = np.flatnonzero((times >= t0) & (times <= t1))
        sol = solve_ivp(rhs, (t0, t1), y, method="DOP853", rtol=rtol, atol=1e-14, dense_output=True)
        for k in sel:
            yk = sol.sol(times[k])
            x, phi, _, deck = forces(times[k], yk)
            # mode acceleration: the dropped modes' quasi-static share of the deflection
            modal_static = (mid / (modal_mass * omega**2)) @ (phi.T @ deck)
            exact_static = static_midspan_deflection(x, deck, length, flexural_rigidity)
            out[k] = -(mid @ yk[:n_modes]) + exact_static - modal_static
        y = sol.y[:, -1]
    return out
