"""Optional compiled kernel of the Newmark step for per-crossing kinematics (numba).

The same scheme as :func:`vbi_env.core.integrators.newmark_chunk` (trapezoidal rule of the
first-order modal system, contact forces from an n x n solve each step), written as scalar
loops over crossings (in parallel), steps, modes and axles, so that small and desynchronised
batches (a single RL env, a vector env) do not pay numpy's per-call overhead on tiny arrays.
Results agree with the numpy path to rounding (tests). Used when numba is installed
(``pip install vbi-env[fast]``) and ``solver.backend`` is ``"auto"`` or ``"numba"``; linear
contact and the equilibrium start only (other options take the numpy path).
"""

from __future__ import annotations

import types

import numpy as np

try:  # numba is an optional accelerator, never a requirement of the core
    import numba

    AVAILABLE = True
except ImportError:  # pragma: no cover - exercised where numba is absent
    numba = None
    AVAILABLE = False

__all__ = ["AVAILABLE", "csr", "newmark_kernel"]


def csr(a: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Row pointers, column indices and values of the non-zeros of a dense matrix."""
    mask = a != 0.0
    ptr = np.concatenate([[0], np.cumsum(mask.sum(axis=1))]).astype(np.int64)
    cols = np.nonzero(mask)[1].astype(np.int64)
    return ptr, cols, a[mask].astype(np.float64)


#: reassociation lets LLVM vectorise the short reductions; NaN/inf semantics are kept so that
#: a blow-up still reaches the caller's finiteness check
_FASTMATH = {"reassoc", "contract"}


def _jit_inline(fn):
    if AVAILABLE:
        return numba.njit(cache=True, fastmath=_FASTMATH, inline="always")(fn)
    return fn


_prange = numba.prange if AVAILABLE else range


@_jit_inline
def _road(P, b, road_vals, road_x0, road_h, road_n, amps, phases, wavenum):
    """r and r' of profile b at path position P (quintic Hermite on the exact table)."""
    s = (P - road_x0) / road_h
    if s < 0.0 or s > road_n - 1:
        r = 0.0
        dr = 0.0
        for k in range(wavenum.shape[0]):
            arg = wavenum[k] * P + phases[b, k]
            r += amps[b, k] * np.cos(arg)
            dr -= amps[b, k] * wavenum[k] * np.sin(arg)
        return r, dr
    j = int(np.floor(s))
    if j > road_n - 2:
        j = road_n - 2
    t = s - j
    if t < 0.0:
        t = 0.0
    if t > 1.0:
        t = 1.0
    h = road_h
    t2 = t * t
    t3 = t2 * t
    t4 = t3 * t
    t5 = t4 * t
    v0 = road_vals[b, j, 0]
    d0 = road_vals[b, j, 1]
    c0 = road_vals[b, j, 2]
    v1 = road_vals[b, j + 1, 0]
    d1 = road_vals[b, j + 1, 1]
    c1 = road_vals[b, j + 1, 2]
    r = (
        v0 * (1 - 10 * t3 + 15 * t4 - 6 * t5)
        + d0 * (h * (t - 6 * t3 + 8 * t4 - 3 * t5))
        + c0 * (h * h * 0.5 * (t2 - 3 * t3 + 3 * t4 - t5))
        + v1 * (10 * t3 - 15 * t4 + 6 * t5)
        + d1 * (h * (-4 * t3 + 7 * t4 - 3 * t5))
        + c1 * (h * h * 0.5 * (t3 - 2 * t4 + t5))
    )
    dr = (
        v0 * ((-30 * t2 + 60 * t3 - 30 * t4) / h)
        + d0 * (1 - 18 * t2 + 32 * t3 - 15 * t4)
        + c0 * (h * 0.5 * (2 * t - 9 * t2 + 12 * t3 - 5 * t4))
        + v1 * ((30 * t2 - 60 * t3 + 30 * t4) / h)
        + d1 * (-12 * t2 + 28 * t3 - 15 * t4)
        + c1 * (h * 0.5 * (3 * t2 - 8 * t3 + 5 * t4))
    )
    return r, dr


@_jit_inline
def _shapes(X, nodes, elem_len, elem_vals, K, C, direction, phi, dphi, il, i):
    """Fill row i of phi (K), dphi (K) and il (C - K) at deck position X; False off the deck."""
    L = nodes[-1]
    if X < 0.0 or X > L:
        for k in range(K):
            phi[i, k] = 0.0
            dphi[i, k] = 0.0
        for c in range(C - K):
            il[i, c] = 0.0
        return False
    # element containing X: the last node <= X (binary search)
    lo = 0
    hi = nodes.shape[0] - 1
    while hi - lo > 1:
        mid = (lo + hi) >> 1
        if nodes[mid] <= X:
            lo = mid
        else:
            hi = mid
    e = lo
    Le = elem_len[e]
    xi = (X - nodes[e]) / Le
    xi2 = xi * xi
    xi3 = xi2 * xi
    n0 = 1 - 3 * xi2 + 2 * xi3
    n1 = Le * (xi - 2 * xi2 + xi3)
    n2 = 3 * xi2 - 2 * xi3
    n3 = Le * (xi3 - xi2)
    m0 = (6 * xi2 - 6 * xi) / Le
    m1 = 1 - 4 * xi + 3 * xi2
    m2 = (6 * xi - 6 * xi2) / Le
    m3 = 3 * xi2 - 2 * xi
    for k in range(K):
        a0 = elem_vals[e, 0, k]
        a1 = elem_vals[e, 1, k]
        a2 = elem_vals[e, 2, k]
        a3 = elem_vals[e, 3, k]
        phi[i, k] = n0 * a0 + n1 * a1 + n2 * a2 + n3 * a3
        dphi[i, k] = (m0 * a0 + m1 * a1 + m2 * a2 + m3 * a3) * direction
    for c in range(K, C):
        il[i, c - K] = (
            n0 * elem_vals[e, 0, c]
            + n1 * elem_vals[e, 1, c]
            + n2 * elem_vals[e, 2, c]
            + n3 * elem_vals[e, 3, c]
        )
    return True


@_jit_inline
def _kin(controlled, x_start, v_start, a, step0, j, dt):
    """Path position, speed, time and effective acceleration at step j of the chunk."""
    t = (step0 + j) * dt
    if not controlled:
        return x_start + v_start * t, v_start, t, 0.0
    tau = j * dt
    t_stop = -v_start / a if a < 0.0 else np.inf
    te = tau if tau < t_stop else t_stop
    x = x_start + v_start * te + 0.5 * a * te * te
    v = v_start + a * te
    if v < 0.0:
        v = 0.0
    a_eff = a if tau < t_stop else 0.0
    return x, v, t, a_eff


@_jit_inline
def _step_shapes(x, n, offsets, direction, L, nodes, elem_len, elem_vals, K, C, phi, dphi, il, P):
    for i in range(n):
        P[i] = x - offsets[i]
        X = P[i] if direction == 1 else L - P[i]
        _shapes(X, nodes, elem_len, elem_vals, K, C, direction, phi, dphi, il, i)


@_jit_inline
def _known_forces(
    n, K, nv, phi, W, body_dof, eng_amp, eng_freq, eng_phase, lt_coef, t, a_eff, fb, fv
):
    for k in range(K):
        acc = 0.0
        for i in range(n):
            acc -= W[i] * phi[i, k]
        fb[k] = acc
    for d in range(nv):
        fv[d] = 0.0
    for i in range(n):
        if eng_amp[i] != 0.0:
            fv[body_dof[i]] += eng_amp[i] * np.sin(2 * np.pi * eng_freq * t + eng_phase[i])
        if a_eff != 0.0:
            fv[body_dof[i]] += lt_coef[i] * a_eff


def _newmark_kernel(
    controlled,
    x_start,
    v_start,
    accel,
    step0,
    dt,
    m,
    direction,
    nodes,
    elem_len,
    elem_vals,
    K,
    nm,
    bridge_phi,
    bridge_gamma,
    interaction,
    phi_ptr,
    phi_col,
    phi_val,
    gam_ptr,
    gam_col,
    gam_val,
    Gv,
    veh_K,
    veh_C,
    dof_mass,
    contact_dof,
    body_dof,
    kc,
    cc,
    W,
    offsets,
    eng_amp,
    eng_freq,
    eng_phase,
    lt_coef,
    defl_rows,
    mom_rows,
    inv_omega2,
    static_corr,
    road_vals,
    road_x0,
    road_h,
    road_smooth,
    amps,
    phases,
    wavenum,
    rows,
    w_prev,
    T_state,
    s_out,
    mon_out,
    chunk_max,
    chunk_static,
    chunk_mincomp,
    Y_hist,
    T_hist,
    s_hist,
    keep_outputs,
    keep_states,
):
    """Advance the crossings ``rows`` by m steps (see module docstring). Arrays are updated
    in place for those rows: w_prev, T_state (carried predictor and forces), s_out (final
    states), mon_out (B, 2 nm) last monitored outputs, chunk_max (B, c) max |Y|, chunk_static
    (B, 2 nm) max |static deflection / moment|, chunk_mincomp (B, n) min tyre compression,
    and the histories when kept."""
    B = w_prev.shape[0]
    S = w_prev.shape[1]
    n = offsets.shape[0]
    nv = dof_mass.shape[0]
    C = elem_vals.shape[2]
    c_out = 2 * nm + n
    L = nodes[-1]
    road_n = road_vals.shape[1]
    # scratch buffers, one slice per crossing (allocations inside a parallel loop would
    # themselves become nested parallel regions)
    phi_b = np.zeros((B, n, K))
    dphi_b = np.zeros((B, n, K))
    il_b = np.zeros((B, n, C - K))
    phin_b = np.zeros((B, n, K))
    dphin_b = np.zeros((B, n, K))
    iln_b = np.zeros((B, n, C - K))
    mat_b = np.zeros((B, n, n))
    vec_b = np.zeros((B, 6, max(n, c_out)))
    big_b = np.zeros((B, 9, max(S, K, nv)))
    for bi in _prange(rows.shape[0]):
        b = rows[bi]
        phi = phi_b[b]
        dphi = dphi_b[b]
        il = il_b[b]
        phi_n = phin_b[b]
        dphi_n = dphin_b[b]
        il_n = iln_b[b]
        Mat = mat_b[b]
        work = vec_b[b]
        P = work[0, :n]
        P_n = work[1, :n]
        T = work[2, :n]
        rhs = work[3, :n]
        loads = work[4, :n]
        Y = work[5, :c_out]
        big = big_b[b]
        fb = big[0, :K]
        fv = big[1, :nv]
        fb_n = big[2, :K]
        fv_n = big[3, :nv]
        GT = big[4, :S]
        s = big[5, :S]
        w = big[6, :S]
        proj = big[7, :K]
        q_eff = big[8, :K]
        # ---- step 0: s_0 = w_{-1} + G_0 T_0, then w_0 = Phi s_0 + G_0 T_0 + g_0
        x, _, t, a_eff = _kin(controlled, x_start[b], v_start[b], accel[b], step0[b], 0, dt)
        _step_shapes(
            x, n, offsets, direction, L, nodes, elem_len, elem_vals, K, C, phi, dphi, il, P
        )
        _known_forces(
            n, K, nv, phi, W, body_dof, eng_amp, eng_freq, eng_phase, lt_coef, t, a_eff, fb, fv
        )
        for i in range(n):
            T[i] = T_state[b, i]
        for r_ in range(S):
            w[r_] = w_prev[b, r_]
        # G T
        for k in range(K):
            acc = 0.0
            if interaction:
                for i in range(n):
                    acc += phi[i, k] * T[i]
            proj[k] = acc
        for k in range(K):
            GT[k] = bridge_gamma[k, 0] * proj[k]
            GT[K + k] = bridge_gamma[k, 1] * proj[k]
        for r_ in range(2 * nv):
            acc = 0.0
            for i in range(n):
                acc += Gv[r_, i] * T[i]
            GT[2 * K + r_] = acc
        for r_ in range(S):
            s[r_] = w[r_] + GT[r_]
        for j in range(1, m + 1):
            # kinematics and shapes at step j (the "next" step of the previous iteration)
            xj, vj, tj, aj = _kin(controlled, x_start[b], v_start[b], accel[b], step0[b], j, dt)
            _step_shapes(
                xj,
                n,
                offsets,
                direction,
                L,
                nodes,
                elem_len,
                elem_vals,
                K,
                C,
                phi_n,
                dphi_n,
                il_n,
                P_n,
            )
            _known_forces(
                n,
                K,
                nv,
                phi_n,
                W,
                body_dof,
                eng_amp,
                eng_freq,
                eng_phase,
                lt_coef,
                tj,
                aj,
                fb_n,
                fv_n,
            )
            # w_{j-1} = Phi s_{j-1} + G_{j-1} T_{j-1} + Gamma (f_{j-1} + f_j)
            for k in range(K):
                q = s[k]
                qd = s[K + k]
                f = fb[k] + fb_n[k]
                w[k] = (
                    bridge_phi[k, 0, 0] * q
                    + bridge_phi[k, 0, 1] * qd
                    + GT[k]
                    + bridge_gamma[k, 0] * f
                )
                w[K + k] = (
                    bridge_phi[k, 1, 0] * q
                    + bridge_phi[k, 1, 1] * qd
                    + GT[K + k]
                    + bridge_gamma[k, 1] * f
                )
            # vehicle block: the axles are independent, so Phi_v and Gamma_v are sparse
            for r_ in range(2 * nv):
                acc = 0.0
                for p_ in range(phi_ptr[r_], phi_ptr[r_ + 1]):
                    acc += phi_val[p_] * s[2 * K + phi_col[p_]]
                for p_ in range(gam_ptr[r_], gam_ptr[r_ + 1]):
                    d = gam_col[p_]
                    acc += gam_val[p_] * (fv[d] + fv_n[d])
                w[2 * K + r_] = acc + GT[2 * K + r_]
            # advance the per-step buffers: step j becomes current
            for i in range(n):
                P[i] = P_n[i]
                for k in range(K):
                    phi[i, k] = phi_n[i, k]
                    dphi[i, k] = dphi_n[i, k]
                for c_ in range(C - K):
                    il[i, c_] = il_n[i, c_]
            for k in range(K):
                fb[k] = fb_n[k]
            for d in range(nv):
                fv[d] = fv_n[d]
            if j == m:
                for r_ in range(S):
                    w_prev[b, r_] = w[r_]
            # contact forces: (I - E G) T = E w + e, with E_i = [-k phi - c v phi', -c phi, ..]
            # and the bridge rows of G_l = [gamma_q phi_l, gamma_v phi_l]
            for i in range(n):
                aq = 0.0
                bq = 0.0
                cq = 0.0
                for k in range(K):
                    aq += phi[i, k] * w[k]
                    bq += dphi[i, k] * w[k]
                    cq += phi[i, k] * w[K + k]
                cd = contact_dof[i]
                if road_smooth:
                    rr = 0.0
                    drr = 0.0
                else:
                    rr, drr = _road(
                        P[i], b, road_vals, road_x0, road_h, road_n, amps, phases, wavenum
                    )
                rhs[i] = (
                    -kc[i] * aq
                    - cc[i] * vj * bq
                    - cc[i] * cq
                    + kc[i] * w[2 * K + cd]
                    + cc[i] * w[2 * K + nv + cd]
                    - kc[i] * rr
                    - cc[i] * vj * drr
                )
                if interaction:
                    for k in range(K):
                        proj[k] = (-kc[i] * phi[i, k] - cc[i] * vj * dphi[i, k]) * bridge_gamma[
                            k, 0
                        ] - cc[i] * phi[i, k] * bridge_gamma[k, 1]
                for l_ in range(n):
                    acc = kc[i] * Gv[cd, l_] + cc[i] * Gv[nv + cd, l_]
                    if interaction:
                        for k in range(K):
                            acc += proj[k] * phi[l_, k]
                    Mat[i, l_] = (1.0 if i == l_ else 0.0) - acc
            # solve the n x n system (Gaussian elimination, partial pivoting)
            for col in range(n):
                piv = col
                best = abs(Mat[col, col])
                for r_ in range(col + 1, n):
                    if abs(Mat[r_, col]) > best:
                        best = abs(Mat[r_, col])
                        piv = r_
                if piv != col:
                    for c_ in range(n):
                        tmp = Mat[col, c_]
                        Mat[col, c_] = Mat[piv, c_]
                        Mat[piv, c_] = tmp
                    tmp = rhs[col]
                    rhs[col] = rhs[piv]
                    rhs[piv] = tmp
                for r_ in range(col + 1, n):
                    fac = Mat[r_, col] / Mat[col, col]
                    for c_ in range(col, n):
                        Mat[r_, c_] -= fac * Mat[col, c_]
                    rhs[r_] -= fac * rhs[col]
            for r_ in range(n - 1, -1, -1):
                acc = rhs[r_]
                for c_ in range(r_ + 1, n):
                    acc -= Mat[r_, c_] * T[c_]
                T[r_] = acc / Mat[r_, r_]
            # s_j = w_{j-1} + G_j T_j
            for k in range(K):
                acc = 0.0
                if interaction:
                    for i in range(n):
                        acc += phi[i, k] * T[i]
                proj[k] = acc
            for k in range(K):
                GT[k] = bridge_gamma[k, 0] * proj[k]
                GT[K + k] = bridge_gamma[k, 1] * proj[k]
            for r_ in range(2 * nv):
                acc = 0.0
                for i in range(n):
                    acc += Gv[r_, i] * T[i]
                GT[2 * K + r_] = acc
            for r_ in range(S):
                s[r_] = w[r_] + GT[r_]
            # outputs: deflection | moment at the monitors (statically corrected) | body acc.
            # The dropped modes' quasi-static share: sum_i (IL_i + phi_i . residual) load_i,
            # with residual = rows / omega^2, i.e. rows . (q + p / omega^2) + sum_i IL_i load_i
            for k in range(K):
                q_eff[k] = s[k]
            if static_corr:
                for i in range(n):
                    loads[i] = W[i] - T[i] if interaction else W[i]
                for k in range(K):
                    acc = 0.0
                    for i in range(n):
                        acc += phi[i, k] * loads[i]
                    q_eff[k] += acc * inv_omega2[k]
            for mo in range(nm):
                dsum = 0.0
                msum = 0.0
                for k in range(K):
                    dsum += defl_rows[mo, k] * q_eff[k]
                    msum += mom_rows[mo, k] * q_eff[k]
                Y[mo] = dsum
                Y[nm + mo] = msum
            if static_corr:
                for i in range(n):
                    for col in range(2 * nm):
                        Y[col] += il[i, col] * loads[i]
            for a_ in range(n):
                bd = body_dof[a_]
                f = fv[bd]
                for d in range(nv):
                    f -= veh_K[bd, d] * s[2 * K + d] + veh_C[bd, d] * s[2 * K + nv + d]
                for i in range(n):
                    if contact_dof[i] == bd:
                        f -= T[i]
                Y[2 * nm + a_] = f / dof_mass[bd]
            for col in range(c_out):
                ay = abs(Y[col])
                if ay > chunk_max[b, col]:
                    chunk_max[b, col] = ay
            for col in range(2 * nm):
                st = 0.0
                for i in range(n):
                    st += W[i] * il[i, col]
                st = abs(st)
                if st > chunk_static[b, col]:
                    chunk_static[b, col] = st
            for i in range(n):
                comp = W[i] - T[i]
                if comp < chunk_mincomp[b, i]:
                    chunk_mincomp[b, i] = comp
            if keep_outputs:
                for col in range(c_out):
                    Y_hist[j - 1, b, col] = Y[col]
            if keep_outputs or keep_states:
                for i in range(n):
                    T_hist[j - 1, b, i] = T[i]
            if keep_states:
                for r_ in range(S):
                    s_hist[j - 1, b, r_] = s[r_]
        for r_ in range(S):
            s_out[b, r_] = s[r_]
        for i in range(n):
            T_state[b, i] = T[i]
        for col in range(2 * nm):
            mon_out[b, col] = Y[col]


def _compiled(name: str, parallel: bool):
    """A numba compilation of the kernel under its own name (separate on-disk cache)."""
    fn = types.FunctionType(
        _newmark_kernel.__code__.replace(co_name=name, co_qualname=name),
        _newmark_kernel.__globals__,
        name,
    )
    fn.__qualname__ = name
    return numba.njit(cache=True, fastmath=_FASTMATH, parallel=parallel)(fn)


if AVAILABLE:
    _serial = _compiled("newmark_kernel_serial", False)
    _parallel = _compiled("newmark_kernel_parallel", True)
else:  # pragma: no cover
    _serial = _parallel = _newmark_kernel

#: batches at least this large use every core (numba's thread pool)
PARALLEL_BATCH = 32


def newmark_kernel(*args) -> None:
    """Run the kernel, serial for small batches, multi-threaded for large ones."""
    batch = args[47].shape[0]  # rows
    (_parallel if batch >= PARALLEL_BATCH else _serial)(*args)
