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
from dataclasses import dataclass

import numpy as np

from vbi_env.core.model import CoupledModel, StepCoefficients

__all__ = [
    "ChunkStates",
    "NonFiniteStateError",
    "newmark_chunk",
    "outputs_from_states",
    "rk_merson_chunk",
]


class NonFiniteStateError(FloatingPointError):
    """The integration produced a non-finite state.

    ``crossings``: indices (in the batch) of the crossings whose state is not finite (all of
    the batch when they cannot be told apart, as with RK-Merson's shared step size).
    """

    def __init__(self, message: str, crossings=()):
        super().__init__(message)
        self.crossings = np.asarray(crossings, dtype=np.intp)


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
    # a wheel in the air carries exactly zero compression (W - T = 0), which the running
    # minimum of the tyre compression reports as a separation (``lift_off``)
    return np.where(airborne, W, T)


@dataclass
class ChunkStates:
    """What an integrator returns for steps 1..m of a chunk.

    ``s_last`` (B, S) final states and ``w_last`` (B, S) the predictor that continues from
    them (w_{m-1}, see :func:`newmark_chunk`); ``T`` (m, B, n) dynamic tyre forces; ``Y_max``
    (B, c) max |outputs| over the chunk and ``Y`` (m, B, c) the outputs (deflection | bending
    moment at the monitors | body accelerations, ``CoupledModel.output_columns``) when kept;
    ``s`` (m, B, S) the states when kept.
    """

    s_last: np.ndarray
    w_last: np.ndarray | None
    T: np.ndarray
    Y_max: np.ndarray
    Y: np.ndarray | None = None
    s: np.ndarray | None = None
    monitored: np.ndarray | None = None  # (B, 2 n_mon) outputs of the last step


def newmark_chunk(
    model: CoupledModel,
    coef: StepCoefficients,
    e: np.ndarray,
    w_prev: np.ndarray,
    T0: np.ndarray,
    *,
    unilateral: bool = False,
    events=None,
    keep_outputs: bool = False,
    keep_states: bool = False,
) -> ChunkStates:
    """Advance a batch by the m steps of ``coef`` (steps 0..m; step 0 is the current one).

    The recursion runs on the predictor w_j = Phi s_j + G_j T_j + g_j (model docstring):
    T_j = LE_j w_{j-1} + le_j and s_j = w_{j-1} + G_j T_j. A chunk starts from the carried
    (w_{-1}, T_0) with s_0 = w_{-1} + G_0 T_0, so results do not depend on how a run is cut
    into chunks. ``e`` (B, m+1, n): road forcing. ``events``: logic-control entries, an object
    with ``steps`` (set of j) and ``__call__(j, s, T)`` that edits states s (B, S) in place and
    returns the crossings it changed. The monitored outputs are formed in the same pass.
    """
    shared = coef.LE.shape[0] == 1
    RT, const = model.output_terms(coef)  # (Bk, m+1, n, c), (Bk, m+1, c)
    if shared and model.dense_phi:
        return _newmark_shared(
            model,
            coef,
            e,
            w_prev,
            T0,
            RT[0],
            const[0],
            unilateral,
            events,
            keep_outputs,
            keep_states,
        )
    return _newmark_general(
        model, coef, e, w_prev, T0, RT, const, unilateral, events, keep_outputs, keep_states
    )


def _newmark_shared(
    model, coef, e, w_prev, T0, RT, const, unilateral, events, keep_outputs, keep_states
) -> ChunkStates:
    """Advance one kinematic history shared by the whole batch, one dense product a step.

    Every step is

        [w_j ; Y_j] = A_j [w_{j-1} ; T_j ; 1],   A_j = [[Phi, (Phi+I) G_j, g_j],
                                                        [R^T, R^T G_j + RT_j^T, const_j]]

    on (S+n+1, B) column-major batch arrays, after T_j = LE_j w_{j-1} + le_j.
    """
    m = coef.g.shape[1]
    B, S = w_prev.shape
    n = model.n_axles
    c = RT.shape[-1]
    G = coef.G[0]  # (m+1, S, n)
    Rt = model.output_state.T  # (c, S)
    A = np.empty((m + 1, S + c, S + n + 1))
    A[:, :S, :S] = model.Phi
    A[:, :S, S : S + n] = np.matmul(model.Phi + np.eye(S), G)
    A[:m, :S, -1] = coef.g[0]
    A[m, :S, -1] = 0.0
    A[:, S:, :S] = Rt
    A[:, S:, S : S + n] = np.matmul(Rt, G) + RT.transpose(0, 2, 1)
    A[:, S:, -1] = const
    LE = coef.LE[0]  # (m+1, n, S)
    le = np.matmul(coef.inv[0], e.transpose(1, 2, 0))  # (m+1, n, B)
    W = model.static_loads
    X = np.empty((S + n + 1, B))
    X[:S] = w_prev.T
    X[S : S + n] = T0.T
    X[-1] = 1.0
    out = np.empty((S + c, B))
    T_hist = np.empty((m, n, B))
    Y_hist = np.empty((m, c, B)) if keep_outputs else None
    w_hist = np.empty((m, S, B)) if keep_states else None
    y_abs = np.empty((c, B))
    y_max = np.zeros((c, B))
    wX, TX = X[:S], X[S : S + n]
    ev_steps = events.steps if events is not None else ()
    np.matmul(A[0], X, out=out)  # w_0
    for j in range(1, m + 1):
        wX[:] = out[:S]
        if keep_states:
            w_hist[j - 1] = wX
        np.matmul(LE[j], wX, out=TX)
        TX += le[j]
        if unilateral and np.any(W[:, None] < TX):
            TX[:] = _unilateral_fix(
                TX.T.copy(), wX.T.copy(), coef.E[:, j], coef.G[:, j], e[:, j], W
            ).T
        if j in ev_steps:
            s_full = (wX + G[j] @ TX).T.copy()
            T_full = TX.T.copy()
            hit = events(j, s_full, T_full)
            if hit is not None and len(hit):
                T_new = s_full[hit] @ coef.E[0, j].T + e[hit, j]
                TX[:, hit] = T_new.T
                wX[:, hit] = (s_full[hit] - T_new @ G[j].T).T
        np.matmul(A[j], X, out=out)
        T_hist[j - 1] = TX
        Y = out[S:]
        if keep_outputs:
            Y_hist[j - 1] = Y
        np.abs(Y, out=y_abs)
        np.maximum(y_max, y_abs, out=y_max)
    w_last = wX.T.copy()
    T_last = TX.T
    s_last = w_last + T_last @ G[m].T
    monitored = out[S : S + 2 * model.n_monitor].T.copy()
    T_out = T_hist.transpose(0, 2, 1)
    s_hist = None
    if keep_states:
        s_hist = w_hist.transpose(0, 2, 1) + np.matmul(T_out, G[1:].transpose(0, 2, 1))
    return ChunkStates(
        s_last=s_last,
        w_last=w_last,
        T=np.ascontiguousarray(T_out),
        Y_max=y_max.T.copy(),
        Y=None if Y_hist is None else np.ascontiguousarray(Y_hist.transpose(0, 2, 1)),
        s=s_hist,
        monitored=monitored,
    )


def _newmark_general(
    model, coef, e, w_prev, T0, RT, const, unilateral, events, keep_outputs, keep_states
) -> ChunkStates:
    """Per-crossing kinematics (or a structured Phi): batched small products per step."""
    m = coef.g.shape[1]
    B, S = w_prev.shape
    n = model.n_axles
    shared = coef.LE.shape[0] == 1
    if shared:
        le_t = np.matmul(e.transpose(1, 0, 2), coef.inv[0].transpose(0, 2, 1))  # (m+1, B, n)
    else:
        le_t = np.einsum("bjik,bjk->jbi", coef.inv, e)
    c = RT.shape[-1]
    W = model.static_loads
    # per step j: [G_j^T | RT_j] maps T to (state increment | output part), and
    # [g_j | const_j] holds the known terms (g_m is unused: no step beyond the chunk)
    GR = np.concatenate([np.swapaxes(coef.G, -1, -2), RT], axis=-1)  # (Bk, m+1, n, S+c)
    gc = np.zeros((*coef.g.shape[:1], m + 1, S + c))
    gc[:, :m, :S] = coef.g
    gc[..., S:] = const
    if shared:
        LEt = np.ascontiguousarray(coef.LE[0].transpose(0, 2, 1))  # (m+1, S, n)
        GR, gc = np.ascontiguousarray(GR[0]), gc[0]
    else:
        LE = np.ascontiguousarray(coef.LE.transpose(1, 0, 2, 3))  # (m+1, B, n, S)
        GR = np.ascontiguousarray(GR.transpose(1, 0, 2, 3))  # (m+1, B, n, S+c)
        gc = np.ascontiguousarray(gc.transpose(1, 0, 2))  # (m+1, B, S+c)
    T_hist = np.empty((m, B, n))
    Y_hist = np.empty((m, B, c)) if keep_outputs else None
    s_hist = np.empty((m, B, S)) if keep_states else None
    s_buf = np.empty((B, S))
    y_abs = np.empty((B, c))
    y_max = np.zeros((B, c))
    big = np.empty((B, S + c))
    TG = np.empty((B, S + c))
    dense = model.dense_phi
    PhiR = model.phi_and_outputs if dense else None
    ev_steps = events.steps if events is not None else ()

    def propagate(s, j):
        """Set big = [Phi s | s R] + [G T | T RT]_j + [g | const]_j; return (w, Y) views."""
        if dense:
            np.matmul(s, PhiR, out=big)
        else:
            big[:, :S] = model.apply_phi(s)
            np.matmul(s, model.output_state, out=big[:, S:])
        np.add(big, TG, out=big)
        np.add(big, gc[j], out=big)
        return big[:, :S], big[:, S:]

    def force_terms(T, j):
        if shared:
            np.matmul(T, GR[j], out=TG)
        else:
            np.matmul(T[:, None, :], GR[j], out=TG[:, None, :])

    # step 0: s_0 = w_{-1} + G_0 T_0, then w_0
    force_terms(T0, 0)
    np.add(w_prev, TG[:, :S], out=s_buf)
    w, _ = propagate(s_buf, 0)
    w_last = w_prev
    for j in range(1, m + 1):
        if j == m:
            w_last = w.copy()
        T = T_hist[j - 1]
        if shared:
            np.matmul(w, LEt[j], out=T)
        else:
            np.matmul(LE[j], w[..., None], out=T[..., None])
        T += le_t[j]
        if unilateral and np.any(T > W):
            T[:] = _unilateral_fix(T, w, coef.E[:, j], coef.G[:, j], e[:, j], W)
        force_terms(T, j)
        s = s_hist[j - 1] if keep_states else s_buf
        np.add(w, TG[:, :S], out=s)
        if j in ev_steps:
            hit = events(j, s, T)
            if hit is not None and len(hit):
                # (n, S) shared or (h, n, S) per crossing, against (h, S): a batched matmul
                Ej = coef.E[0, j] if shared else coef.E[hit, j]
                T[hit] = (Ej @ s[hit][..., None])[..., 0] + e[hit, j]
                force_terms(T, j)
                if j == m:
                    Gj = coef.G[0, j] if shared else coef.G[hit, j]
                    w_last[hit] = s[hit] - (Gj @ T[hit][..., None])[..., 0]
        w, Y = propagate(s, j)
        if keep_outputs:
            Y_hist[j - 1] = Y
        np.abs(Y, out=y_abs)
        np.maximum(y_max, y_abs, out=y_max)
    s_last = (s_hist[-1] if keep_states else s_buf).copy()
    return ChunkStates(
        s_last=s_last,
        w_last=w_last,
        T=T_hist,
        Y_max=y_max,
        Y=Y_hist,
        s=s_hist,
        monitored=Y[:, : 2 * model.n_monitor].copy(),
    )


def outputs_from_states(
    model: CoupledModel, coef: StepCoefficients, s_hist: np.ndarray, T_hist: np.ndarray
) -> np.ndarray:
    """Return the monitored outputs Y (m, B, c) of state and force histories of steps 1..m."""
    RT, const = model.output_terms(coef)
    Y = s_hist @ model.output_state
    if RT.shape[0] == 1:
        Y += np.einsum("jbn,jnc->jbc", T_hist, RT[0, 1:]) + const[0, 1:, None, :]
    else:
        Y += np.einsum("jbn,bjnc->jbc", T_hist, RT[:, 1:]) + np.swapaxes(const[:, 1:], 0, 1)
    return Y


# ------------------------------------------------------------------------------------------
# Runge-Kutta-Merson
# ------------------------------------------------------------------------------------------


def _first_order_rhs(
    model: CoupledModel, s: np.ndarray, kin, road, direction: int = 1
) -> tuple[np.ndarray, np.ndarray]:
    """ds/dt and T for states s (B, S) at one instant; ``kin`` = (x, v, t, a) arrays (Bk,)."""
    x, v, t, a = kin
    K, nv = model.n_modes, model.nv
    veh = model.vehicle
    P = x[:, None] - veh.axle_offsets  # (Bk, n) path coordinates
    phi, dphi, _, _ = model.shapes_at(model.deck_position(P, direction))
    dphi = dphi * direction
    r, dr = road(P)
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
    # known forces (engine, load transfer or pitch moments) and the tyre forces, through the
    # vehicle's mass (vbi_env.core.vehicle_model)
    fv = model.known_vehicle_forces(t, a, (s.shape[0],))
    np.subtract.at(fv, (slice(None), cd), T)
    dzv = s[:, 2 * K :] @ model.vehicle_A.T
    dzv[:, nv:] += veh.maps.accelerations(fv)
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
    direction: int = 1,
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
                return _first_order_rhs(model, y, kinematics(t0 + dtau), road, direction)[0]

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
                bad = np.flatnonzero(~np.all(np.isfinite(s_new), axis=1))
                raise NonFiniteStateError(
                    f"RK-Merson produced a non-finite state in crossing(s) {bad.tolist()}",
                    bad if len(bad) else np.arange(B),
                )
            if ratio <= 1.0:
                s = s_new
                tau += h
                h = h * min(2.0, max(0.5, 0.9 * ratio ** (-0.2))) if ratio > 0 else 2 * h
            else:
                h = h * max(0.2, 0.9 * ratio ** (-0.2))
        s_hist[j - 1] = s
        _, T = _first_order_rhs(model, s, kinematics(t_end), road, direction)
        T_hist[j - 1] = T
    return s_hist, T_hist, h
