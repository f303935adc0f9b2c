"""A straightforward reference solver: dense assembly and solve of the coupled system every step.

This is the textbook formulation of the paper (Eqs. 10-30): physical FE DOFs of the deck plus
the vehicle DOFs, the coupled mass, damping and stiffness matrices assembled densely at every
time step from the Hermite shape functions under the axles, and a dense Newmark
(average-acceleration) solve. It is independent of the modal, first-order, batched solver of
:mod:`vbi_env.core.model` and serves two purposes: validation (both must agree to rounding
and road-table interpolation) and the baseline of ``scripts/bench_core.py``. One crossing at
a time, slow by design.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from vbi_env.core.bridge import Bridge
from vbi_env.core.reproducibility import DEFAULT_BLAS_THREADS, blas_limit
from vbi_env.core.road import RoadProfile
from vbi_env.core.vehicle import IndependentAxleVehicle

__all__ = ["ReferenceResult", "reference_crossing"]


@dataclass
class ReferenceResult:
    """Histories of one reference crossing on ``time`` (s).

    ``deflection`` (N+1, n_mon; m, downward), ``contact_force`` (N+1, n; tyre compression, N),
    ``static_deflection`` (N+1, n_mon), and ``daf`` at the first monitored point.
    """

    time: np.ndarray
    deflection: np.ndarray
    contact_force: np.ndarray
    static_deflection: np.ndarray
    daf: float


def reference_crossing(
    bridge: Bridge,
    vehicle: IndependentAxleVehicle,
    profile: RoadProfile | None,
    speed: float,
    *,
    dt: float = 1e-3,
    n_steps: int | None = None,
    approach_length: float = 0.0,
    monitor=None,
    interaction: bool = True,
    blas_threads: int | None = DEFAULT_BLAS_THREADS,
) -> ReferenceResult:
    """Integrate one constant-speed crossing with the dense coupled Newmark scheme.

    Vehicle at rest in static equilibrium on the road at t = 0 with its front axle at
    -``approach_length`` (m); exact harmonic road evaluation; Rayleigh damping of the deck.
    ``blas_threads`` bounds the BLAS threads of its dense solves as ``simulate``'s does (one by
    default: the matrices are a few hundred rows, so more threads only spin beside other busy
    processes; None leaves the library's setting).
    """
    with blas_limit(blas_threads):
        return _reference_crossing(
            bridge, vehicle, profile, speed, dt, n_steps, approach_length, monitor, interaction
        )


def _reference_crossing(
    bridge: Bridge,
    vehicle: IndependentAxleVehicle,
    profile: RoadProfile | None,
    speed: float,
    dt: float,
    n_steps: int | None,
    approach_length: float,
    monitor,
    interaction: bool,
) -> ReferenceResult:
    free = bridge.free_dofs
    nb = len(free)
    nv = vehicle.n_dofs
    n_tot = nb + nv
    mon = np.atleast_1d(np.asarray(monitor if monitor is not None else [bridge.length / 2]))
    Nmon = bridge.field_rows(mon, "deflection")[:, free]
    Mb, Kb, Cb = bridge.mass_matrix, bridge.stiffness_matrix, bridge.damping_matrix
    M = np.zeros((n_tot, n_tot))
    M[:nb, :nb] = Mb
    M[nb:, nb:] = np.diag(vehicle.dof_mass)
    K0 = np.zeros((n_tot, n_tot))
    C0 = np.zeros((n_tot, n_tot))
    K0[:nb, :nb], C0[:nb, :nb] = Kb, Cb
    K0[nb:, nb:], C0[nb:, nb:] = vehicle.stiffness, vehicle.damping
    W = vehicle.static_axle_loads
    offsets = vehicle.axle_offsets
    if n_steps is None:
        dist = approach_length + bridge.length + vehicle.length
        n_steps = int(np.ceil(dist / (speed * dt) - 1e-9))
    il = bridge.influence_vectors(mon, "deflection")

    def road(x):
        if profile is None:
            return np.zeros_like(x), np.zeros_like(x)
        return profile.elevation(x), profile.slope(x)

    def assemble(t):
        """Coupled K, C and load F at time t (paper Eqs. 13-30 with convective terms)."""
        x = -approach_length + speed * t - offsets
        r, dr = road(x)
        K, C = K0.copy(), C0.copy()
        F = np.zeros(n_tot)
        body = nb + vehicle.body_dof
        F[body] += vehicle.engine_forces(t)
        for i in range(vehicle.n_axles):
            c = nb + vehicle.contact_dof[i]
            k, d = vehicle.contact_stiffness[i], vehicle.contact_damping[i]
            on = 0.0 <= x[i] <= bridge.length
            N = bridge.field_rows([x[i]], "displacement")[0, free] if on else np.zeros(nb)
            dN = bridge.field_rows([x[i]], "slope")[0, free] if on else np.zeros(nb)
            # tyre force T = k (u_c - N.u - r) + d (u_c' - N.u' - v dN.u - v r')
            K[c, c] += k
            K[c, :nb] -= k * N + d * speed * dN
            C[c, c] += d
            C[c, :nb] -= d * N
            F[c] += k * r[i] + d * speed * dr[i]
            if on:
                # deck: M u'' + C u' + K u = N (T - W)
                if interaction:
                    K[:nb, c] -= k * N
                    K[:nb, :nb] += np.outer(N, k * N + d * speed * dN)
                    C[:nb, c] -= d * N
                    C[:nb, :nb] += d * np.outer(N, N)
                    F[:nb] -= N * (W[i] + k * r[i] + d * speed * dr[i])
                else:
                    F[:nb] -= N * W[i]
        return K, C, F, x

    u = np.zeros(n_tot)
    x0 = -approach_length - offsets
    r0, _ = road(x0)
    for i in range(vehicle.n_axles):
        for dof in {vehicle.body_dof[i], vehicle.contact_dof[i]}:
            u[nb + dof] = r0[i]
    ud = np.zeros(n_tot)
    K, C, F, x = assemble(0.0)
    udd = np.linalg.solve(M, F - C @ ud - K @ u)
    a0, a1, a2 = 4.0 / dt**2, 2.0 / dt, 4.0 / dt

    def outputs(x, u, ud):
        defl = Nmon @ u[:nb]
        r, dr = road(x)
        on = (x >= 0) & (x <= bridge.length)
        T = np.empty(vehicle.n_axles)
        st = np.zeros(len(mon))
        for i in range(vehicle.n_axles):
            c = nb + vehicle.contact_dof[i]
            k, d = vehicle.contact_stiffness[i], vehicle.contact_damping[i]
            w = wd = 0.0
            if on[i]:
                N = bridge.field_rows([x[i]], "displacement")[0, free]
                dN = bridge.field_rows([x[i]], "slope")[0, free]
                w = N @ u[:nb]
                wd = N @ ud[:nb] + speed * (dN @ u[:nb])
                st += W[i] * (bridge.field_rows([x[i]], "displacement")[0] @ il)
            T[i] = k * (u[c] - w - r[i]) + d * (ud[c] - wd - speed * dr[i])
        return defl, W - T, st

    defl_h = np.empty((n_steps + 1, len(mon)))
    cf_h = np.empty((n_steps + 1, vehicle.n_axles))
    st_h = np.empty((n_steps + 1, len(mon)))
    defl_h[0], cf_h[0], st_h[0] = outputs(x, u, ud)
    for n in range(1, n_steps + 1):
        t = n * dt
        K, C, F, x = assemble(t)
        Khat = K + a0 * M + a1 * C
        Fhat = F + M @ (a0 * u + a2 * ud + udd) + C @ (a1 * u + ud)
        u_new = np.linalg.solve(Khat, Fhat)
        udd_new = a0 * (u_new - u) - a2 * ud - udd
        ud = ud + 0.5 * dt * (udd + udd_new)
        u, udd = u_new, udd_new
        defl_h[n], cf_h[n], st_h[n] = outputs(x, u, ud)
    daf = float(np.abs(defl_h[:, 0]).max() / np.abs(st_h[:, 0]).max())
    return ReferenceResult(np.arange(n_steps + 1) * dt, defl_h, cf_h, st_h, daf)
