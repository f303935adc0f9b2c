"""Time integration of the coupled model over a chunk of steps.

- :func:`newmark_chunk`: Newmark average acceleration (the trapezoidal rule of the first-order
  form, see :mod:`vbi_env.core.model`), batched over crossings on the leading axis. When the
  batch shares its kinematics (one speed history for all crossings, as in the Monte Carlo
  study) every per-step matrix is shared and each step is a few BLAS calls on (B, S) arrays.
- :func:`rk_merson_chunk`: the paper's Runge-Kutta-Merson method, an adaptive 4th-order
  scheme with Merson's error estimate, on the same first-order system, for cross-checks.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

from vbi_env.core.model import CoupledModel, StepCoefficients

__all__ = ["NonFiniteStateError", "newmark_chunk", "rk_merson_chunk"]


class NonFiniteStateError(FloatingPointError):
    """The integration produced a non-finite state."""


def _unilateral_fix(
    T: np.ndarray,
    w: np.ndarray,
    E: np.ndarray,
    G: np.ndarray,
    e: np.ndarray,
    W: np.ndarray,
) -> np.ndarray:
    """Active-set correction: wheels whose contact force would be tensile carry zero force.

    T (B, n) trial forces with every wheel in contact; E (Bk, n, S), G (Bk, S, n), e (B, n).
    A wheel in the air has T_i = W_i (zero compression); the rest satisfy T = E (w + G T) + e.
    """
    airborne = T > W
    if not airborne.any():
        return T
    n = T.shape[1]
    for _ in range(n):
        rows = np.flatnonzero(airborne.any(axis=1))
        Eb = E[rows] if E.shape[0] > 1 else np.broadcast_to(E[0], (len(rows), *E.shape[1:]))
        Gb = G[rows] if G.shape[0] > 1 else np.broadcast_to(G[0], (len(rows), *G.shape[1:]))
        A = np.eye(n) - Eb @ Gb
        rhs = np.einsum("bns,bs->bn", Eb, w[rows]) + e[rows]
        air = airborne[rows]
        A = np.where(air[:, :, None], np.eye(n)[None], A)
        rhs = np.where(air, W, rhs)
        T[rows] = np.linalg.solve(A, rhs[..., None])[..., 0]
        new = (T > W * (1 + 1e-12)) & ~airborne
        if not new.any():
            break
        airborne |= new
    return T


def newmark_chunk(
    model: CoupledModel,
    coef: StepCoefficients,
    e: np.ndarray,
    s0: np.ndarray,
    T0: np.ndarray,
    *,
    unilateral: bool = False,
    events: Callable[[int, np.ndarray, np.ndarray], np.ndarray | None] | None = None,
) -> tuple[np.ndarray, np.ndarray]:
    """Advance states s0 (B, S) with contact forces T0 (B, n) by m steps.

    ``coef`` holds steps 0..m (step 0 is the current one), ``e`` (B, m+1, n) the road forcing.
    ``events(j, s, T)`` may modify states in place at step j and return the crossings whose
    forces must be recomputed (logic-control entries). Returns (s, T) histories of steps 1..m,
    shapes (m, B, S) and (m, B, n).
    """
    m = coef.g.shape[1]
    B, S = s0.shape
    n = model.n_axles
    shared = coef.LE.shape[0] == 1
    e_t = e.transpose(1, 0, 2)  # (m+1, B, n) view
    if shared:
        le_t = np.matmul(e_t, coef.inv[0].transpose(0, 2, 1))  # (m+1, B, n)
    else:
        le_t = np.einsum("bjik,bjk->jbi", coef.inv, e)
    W = model.static_loads
    s_hist = np.empty((m, B, S))
    T_hist = np.empty((m, B, n))
    GT = np.empty((B, S))
    phi = model.apply_phi
    dense = model.dense_phi
    PhiT = model.PhiT
    w = np.empty((B, S))
    if shared:
        LEt = np.ascontiguousarray(coef.LE[0].transpose(0, 2, 1))  # (m+1, S, n)
        Gt = np.ascontiguousarray(coef.G[0].transpose(0, 2, 1))  # (m+1, n, S)
        g = coef.g[0]
        w[:] = phi(s0) + T0 @ Gt[0] + g[0]
        for j in range(1, m + 1):
            T = T_hist[j - 1]
            np.matmul(w, LEt[j], out=T)
            T += le_t[j]
            if unilateral:
                T[:] = _unilateral_fix(T, w, coef.E[:, j], coef.G[:, j], e[:, j], W)
            np.matmul(T, Gt[j], out=GT)
            s = s_hist[j - 1]
            np.add(w, GT, out=s)
            if events is not None:
                hit = events(j, s, T)
                if hit is not None and len(hit):
                    T[hit] = s[hit] @ coef.E[0, j].T + e[hit, j]
                    GT[hit] = T[hit] @ Gt[j]
            if j < m:
                if dense:
                    np.matmul(s, PhiT, out=w)
                else:
                    w[:] = phi(s)
                w += GT
                w += g[j]
    else:
        LE = np.ascontiguousarray(coef.LE.transpose(1, 0, 2, 3))  # (m+1, B, n, S)
        Gm = np.ascontiguousarray(coef.G.transpose(1, 0, 2, 3))  # (m+1, B, S, n)
        g = np.ascontiguousarray(coef.g.transpose(1, 0, 2))  # (m, B, S)
        w[:] = phi(s0) + np.matmul(Gm[0], T0[..., None])[..., 0] + g[0]
        for j in range(1, m + 1):
            T = T_hist[j - 1]
            np.matmul(LE[j], w[..., None], out=T[..., None])
            T += le_t[j]
            if unilateral:
                T[:] = _unilateral_fix(T, w, coef.E[:, j], coef.G[:, j], e[:, j], W)
            np.matmul(Gm[j], T[..., None], out=GT[..., None])
            s = s_hist[j - 1]
            np.add(w, GT, out=s)
            if events is not None:
                hit = events(j, s, T)
                if hit is not None and len(hit):
                    T[hit] = np.einsum("bns,bs->bn", coef.E[hit, j], s[hit]) + e[hit, j]
                    GT[hit] = np.matmul(Gm[j, hit], T[hit][..., None])[..., 0]
            if j < m:
                if dense:
                    np.matmul(s, PhiT, out=w)
                else:
                    w[:] = phi(s)
                w += GT
                w += g[j]
    return s_hist, T_hist


# ------------------------------------------------------------------------------------------
# Runge-Kutta-Merson
# ------------------------------------------------------------------------------------------


def _first_order_rhs(
    model: CoupledModel, s: np.ndarray, kin, road
) -> tuple[np.ndarray, np.ndarray]:
    """ds/dt and T for states s (B, S) at one instant; ``kin`` = (x, v, t, a) arrays (Bk,)."""
    x, v, t, a = kin
    K, nv = model.n_modes, model.nv
    veh = model.vehicle
    X = x[:, None] - veh.axle_offsets  # (Bk, n)
    phi, dphi, _, _ = model.shapes_at(X)
    r, dr = road(X)
    q, qd = s[:, :K], s[:, K : 2 * K]
    z, zd = s[:, 2 * K : 2 * K + nv], s[:, 2 * K + nv :]
    vv = v[:, None]
    w_c = np.einsum("...nk,...k->...n", phi, q)
    wd_c = np.einsum("...nk,...k->...n", phi, qd) + vv * np.einsum("...nk,...k->...n", dphi, q)
    cd = veh.contact_dof
    T = model.contact_stiffness * (z[:, cd] - w_c - r) + model.contact_damping * (
        zd[:, cd] - wd_c - vv * dr
    )
    W = model.static_loads
    loads = (T - W) if model.interaction else np.broadcast_to(-W, T.shape)
    fb = np.einsum("...nk,...n->...k", phi, loads)
    ds = np.empty_like(s)
    ds[:, :K] = qd
    ds[:, K : 2 * K] = -(model.omega**2) * q - 2 * model.zeta * model.omega * qd + fb
    fv = np.zeros((s.shape[0], nv))
    body = veh.body_dof
    if veh.has_engine:
        fv[:, body] += veh.engine_forces(t)
    if a is not None:
        fv[:, body] += veh.load_transfer(a)
    np.subtract.at(fv, (slice(None), cd), T)
    dzv = s[:, 2 * K :] @ model.vehicle_A.T
    dzv[:, nv:] += fv / veh.dof_mass
    ds[:, 2 * K :] = dzv
    return ds, T


def rk_merson_chunk(
    model: CoupledModel,
    s0: np.ndarray,
    kinematics: Callable[[float], tuple],
    road: Callable[[np.ndarray], tuple[np.ndarray, np.ndarray]],
    m: int,
    *,
    h0: float | None = None,
) -> tuple[np.ndarray, np.ndarray, float]:
    """Integrate m output steps of length dt with adaptive Runge-Kutta-Merson sub-steps.

    ``kinematics(tau)`` gives (x, v, t, a) arrays (Bk,) at time tau (s) after the chunk start;
    ``road(X)`` gives r, r' at axle positions X (Bk|B, n). The step size is shared by the batch
    and controlled by the largest scaled error (``rk_rtol``, ``rk_atol``). Returns (s, T)
    histories (m, B, S), (m, B, n) and the last accepted sub-step.
    """
    rtol, atol = model.solver.rk_rtol, model.solver.rk_atol
    dt = model.dt
    h = dt if h0 is None else min(h0, dt)
    B, S = s0.shape
    s_hist = np.empty((m, B, S))
    T_hist = np.empty((m, B, model.n_axles))
    s = s0.copy()
    tau = 0.0
    for j in range(1, m + 1):
        t_end = j * dt
        while tau < t_end - 1e-15 * dt:
            h = min(h, t_end - tau)

            def f(dtau, y, t0=tau):
                return _first_order_rhs(model, y, kinematics(t0 + dtau), road)[0]

            k1 = h * f(0.0, s)
            k2 = h * f(h / 3, s + k1 / 3)
            k3 = h * f(h / 3, s + (k1 + k2) / 6)
            k4 = h * f(h / 2, s + (k1 + 3 * k3) / 8)
            k5 = h * f(h, s + 0.5 * k1 - 1.5 * k3 + 2 * k4)
            err = np.abs(2 * k1 - 9 * k3 + 8 * k4 - k5) / 30.0
            s_new = s + (k1 + 4 * k4 + k5) / 6.0
            scale = atol + rtol * np.maximum(np.abs(s), np.abs(s_new))
            ratio = float(np.max(err / scale))
            if not np.isfinite(ratio):
                raise NonFiniteStateError("RK-Merson produced a non-finite state")
            if ratio <= 1.0:
                s = s_new
                tau += h
                h = h * min(2.0, max(0.5, 0.9 * ratio ** (-0.2))) if ratio > 0 else 2 * h
            else:
                h = h * max(0.2, 0.9 * ratio ** (-0.2))
        s_hist[j - 1] = s
        _, T = _first_order_rhs(model, s, kinematics(t_end), road)
        T_hist[j - 1] = T
    return s_hist, T_hist, h
