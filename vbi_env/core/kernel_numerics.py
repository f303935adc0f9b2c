"""The compiled numerics of the lock-step Newmark kernel (numba, optional).

The same scheme as :func:`vbi_env.core.integrators.newmark_chunk` (trapezoidal rule of the
first-order modal system, contact forces from an n x n solve each step), compiled for batches
whose crossings each have their own kinematics; :mod:`vbi_env.core.kernels` plans the blocks
and calls :func:`_lanes`, :mod:`vbi_env.core.kernel_pack` packs its per-model arguments.

Layout: structure of arrays. Every per-crossing quantity is a row of a ``(..., lanes)``
array and all crossings of a call advance in lock-step through each step, so the innermost
loops run over crossings and LLVM vectorises them (SIMD across crossings). A step is a few
dozen such passes: one per bridge mode for the shapes, one per mode for the predictor and the
contact system, one per mode for the update and the monitored outputs, and single passes for
the vehicle and the n x n solve. The lane and axle counts are compile-time constants (the
lengths of tuple arguments), so the loops over axles inside a pass unroll and their sums stay
in registers; everything else (the number of monitored outputs, of modes, of a dense
vehicle's states) is a run-time value, so that one compiled variant per (lanes, axles) serves
every bridge, monitor set and vehicle kind (a variant costs tens of seconds of compilation:
fewer of them is what a first use and the test suite wait for). Per-crossing branches become
per-lane scalar work, done only when it changes: each lane caches the cubic coefficients of
the element under each axle and the road-table cell under each axle, and refreshes them when
the axle leaves them (every ~20 and ~3 steps at 1 ms).

The vehicle step has two forms: per-axle 4-slot blocks (:func:`_vehicle_solve`, a vehicle
whose matrices are block diagonal per axle, the independent-axle vehicles) and dense maps
over the vehicle's 2 nv state slots (:func:`_vehicle_solve_dense`, a vehicle whose bodies
couple its axles, the rigid-body vehicles of docs/model.md §6), zero padded to
:func:`_dense_width_of` slots so that their loops have compile-time trip counts. The
``(I - E G)`` system is solved by elimination without pivoting: its matrix is the identity
plus a few per cent on the diagonal (tyre stiffness and damping against the unsprung mass
over dt) and far smaller bridge terms off it, i.e. strongly diagonally dominant.

Every compiled function is ``cache=True``: numba keys its on-disk cache on this file's path
and modification time, so the functions stay in this module (an edit recompiles every
variant; ``python -m vbi_env.warmup`` compiles the common ones ahead).
"""

from __future__ import annotations

import numpy as np

try:  # numba is an optional accelerator, never a requirement of the core
    import numba

    AVAILABLE = True
except ImportError:  # pragma: no cover - exercised where numba is absent
    numba = None
    AVAILABLE = False

__all__ = ["AVAILABLE", "ROW_PAD"]

#: contraction (FMA) and reassociation let LLVM vectorise; NaN/inf semantics are kept (and
#: numpy's error model: x / 0 is inf or nan, not an exception) so that a blow-up still reaches
#: the caller's finiteness check
_FASTMATH = {"reassoc", "contract"}


def _njit(**kw):
    def deco(fn):
        if AVAILABLE:
            return numba.njit(cache=True, fastmath=_FASTMATH, error_model="numpy", **kw)(fn)
        return fn  # pragma: no cover - without numba the simulator takes the numpy path

    return deco


def _dense_width_of(n: int) -> int:
    """Slots of the dense vehicle maps of an n-axle rigid-body vehicle, padded (a constant).

    A rigid-body vehicle has 2 nv <= 2 (n + 3) state slots (n axles, a body's bounce and pitch,
    an articulated trailer's pitch); the workspace holds 4 n (the per-axle blocks' four slots).
    """
    return min(4 * n, 2 * n + 6)


#: :func:`_dense_width_of` inside the kernel (the axle count is a compile-time constant there)
_dense_width = _njit(inline="always")(_dense_width_of)


@_njit(inline="always")
def _locate(X, e, nodes):
    """Return the index of the element under deck position X.

    It is the last node <= X (not the last node), walking from the previous element ``e``, or
    by bisection when there is none (e < 0).
    """
    ne = nodes.shape[0] - 1
    if e < 0:
        lo = 0
        hi = ne
        while hi - lo > 1:
            mid = (lo + hi) >> 1
            if nodes[mid] <= X:
                lo = mid
            else:
                hi = mid
        return lo
    while e < ne - 1 and nodes[e + 1] <= X:
        e += 1
    while e > 0 and nodes[e] > X:
        e -= 1
    return e


@_njit(inline="always")
def _deck_x(P, direction, L, L_up):
    """Return the deck coordinate of path position P, as ``CoupledModel.deck_position``.

    In reverse, off-deck path positions stay off the deck where L - P rounds onto it.
    """
    if direction == 1:
        return P
    xd = L - P
    if P < 0.0 and xd < L_up:
        return L_up
    if P > L and xd > -5e-324:  # pragma: no cover - L - P is exact (< 0) for P > L; kept
        return -5e-324  # as the mirror of CoupledModel.deck_position's guard
    return xd


@_njit(inline="always")
def _road_exact(P, b, amps, phases, wavenum):
    """Return r and r' of profile b at path position P by the harmonic sum (off the table)."""
    r = 0.0
    dr = 0.0
    for k in range(wavenum.shape[0]):
        arg = wavenum[k] * P + phases[b, k]
        r += amps[b, k] * np.cos(arg)
        dr -= amps[b, k] * wavenum[k] * np.sin(arg)
    return r, dr


@_njit(inline="always")
def _quintic(t, h, v0, d0, c0, v1, d1, c1):
    """Return r and r' of the quintic Hermite interpolant on a cell at local t in [0, 1]."""
    t2 = t * t
    t3 = t2 * t
    t4 = t3 * t
    t5 = t4 * t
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


@_njit(inline="always")
def _horner(c0, c1, c2, c3, x):
    """Return c0 + c1 x + c2 x^2 + c3 x^3.

    Scalar arguments: no reference counting in the loops over lanes, which would stop their
    vectorisation.
    """
    return ((c3 * x + c2) * x + c1) * x + c0


# ------------------------------------------------------------------------------------------
# workspace layouts
#
# Three arrays hold everything the passes over lanes read and write, so that each pass
# touches at most three memory objects at offsets that are compile-time constants (LLVM then
# proves the rows independent instead of giving up on run-time alias checks):
#   MB (K, FM, NP) per mode: q, q', sum_i phi_i T_i, f_b, w, w', q_eff, phi at each axle and
#                  the cached cubic coefficients of the mode at each axle;
#   IB (nm2, FI, NP) per monitored output: IL at each axle, its cached coefficients, Y,
#                  max |Y|, max |static|;
#   AB (FA * NP) per lane: kinematics and per-axle values (below), flat: row r is
#                  AB[r * NP : r * NP + lanes]. NP is a compile-time constant, so every row's
#                  offset is one and LLVM proves the rows of a pass independent (with a 2-D
#                  array the row stride is a run-time value: the vehicle passes and the contact
#                  solve then needed too many run-time alias checks and stayed scalar).
# NP = lanes + ROW_PAD: rows a multiple of 4 KiB apart would alias in the load/store buffers.
# ------------------------------------------------------------------------------------------

#: padding of each workspace row past its lanes (row stride NP = lanes + ROW_PAD)
ROW_PAD = 8

M_Q = 0
M_QD = 1
M_PROJ = 2
M_FB = 3
M_WQ = 4
M_WQD = 5
M_QE = 6
M_SH = 7


@_njit(inline="always")
def _m_cf(n):
    """MB row of coefficient r of axle i: _m_cf(n) + 4 i + r."""
    return M_SH + n


@_njit(inline="always")
def _i_rows(n):
    """IB rows: IL at the axles, coefficients (+ 4 i + r), Y, max |Y|, max |static|, size."""
    cf = n
    y = cf + 4 * n
    return 0, cf, y, y + 1, y + 2, y + 3


A_X = 0
A_V = 1
A_TIME = 2
A_AEFF = 3


@_njit(inline="always")
def _a_rows(n):
    """AB rows of the per-axle blocks (each n rows; ZS, ZW 4 n; EG, MAT n^2) and the size."""
    xi = 4
    dl = xi + n
    tf = dl + n
    ld = tf + n
    rr = ld + n
    rdr = rr + n
    rhs = rdr + n
    cmin = rhs + n
    fvb = cmin + n
    fvn = fvb + n
    by = fvn + n
    bym = by + n
    zs = bym + n
    zw = zs + 4 * n
    eg = zw + 4 * n
    mat = eg + n * n
    return xi, dl, tf, ld, rr, rdr, rhs, cmin, fvb, fvn, by, bym, zs, zw, eg, mat, mat + n * n


# ------------------------------------------------------------------------------------------
# passes of one step (inlined into _lanes; ``nl`` lanes, all loops over lanes innermost)
# ------------------------------------------------------------------------------------------


@_njit(inline="always")
def _kinematics(nl, j, dt, controlled, x0, v0, acc, tstop, st0, AB):
    """Path position, speed, time and effective acceleration of every lane at step j."""
    NP = nl + ROW_PAD
    tau = j * dt
    if controlled:
        for ln in range(nl):
            te = tau if tau < tstop[ln] else tstop[ln]
            AB[A_X * NP + ln] = x0[ln] + v0[ln] * te + 0.5 * acc[ln] * te * te
            vv = v0[ln] + acc[ln] * te
            AB[A_V * NP + ln] = vv if vv > 0.0 else 0.0
            AB[A_TIME * NP + ln] = (st0[ln] + j) * dt
            AB[A_AEFF * NP + ln] = acc[ln] if tau < tstop[ln] else 0.0
    else:
        for ln in range(nl):
            t_ = (st0[ln] + j) * dt
            AB[A_TIME * NP + ln] = t_
            AB[A_X * NP + ln] = x0[ln] + v0[ln] * t_
            AB[A_V * NP + ln] = v0[ln]
            AB[A_AEFF * NP + ln] = 0.0


@_njit(inline="always")
def _track_elements(
    lay,
    n,
    nl,
    K,
    off_t,
    direction,
    nodes,
    elem_len,
    poly,
    ecur,
    elo,
    ehi,
    xb,
    le,
    moved,
    MB,
    IB,
    AB,
):
    """Set the local coordinate xi and direction / element length of each axle.

    A lane's cached cubic coefficients of the element under an axle are refreshed when the
    axle has left the element (or the deck: zero coefficients, zero shapes).
    """
    NP = nl + ROW_PAD
    C = poly.shape[2]
    nm2 = C - K
    L = nodes[-1]
    L_up = np.nextafter(L, np.inf)
    cf_m = lay[2]
    _, cf_i, _, _, _, _ = lay[1]
    XI, DL = lay[0][:2]
    for i in range(n):
        off = off_t[i]
        any_moved = False
        for ln in range(nl):
            P = AB[A_X * NP + ln] - off
            xd = _deck_x(P, direction, L, L_up)
            mv = (xd < elo[i, ln]) | (xd >= ehi[i, ln])
            moved[ln] = mv
            any_moved |= mv
        if any_moved:
            for ln in range(nl):
                if not moved[ln]:
                    continue
                P = AB[A_X * NP + ln] - off
                xd = _deck_x(P, direction, L, L_up)
                if xd < 0.0 or xd > L:
                    if ecur[i, ln] >= 0:
                        for r_ in range(4):
                            for k in range(K):
                                MB[k, cf_m + 4 * i + r_, ln] = 0.0
                            for mo in range(nm2):
                                IB[mo, cf_i + 4 * i + r_, ln] = 0.0
                    ecur[i, ln] = -1
                    xb[i, ln] = 0.0
                    le[i, ln] = 1.0
                    if xd < 0.0:
                        elo[i, ln] = -np.inf
                        ehi[i, ln] = 0.0
                    else:
                        elo[i, ln] = L_up
                        ehi[i, ln] = np.inf
                    continue
                e = _locate(xd, ecur[i, ln], nodes)
                for r_ in range(4):
                    for k in range(K):
                        MB[k, cf_m + 4 * i + r_, ln] = poly[e, r_, k]
                    for mo in range(nm2):
                        IB[mo, cf_i + 4 * i + r_, ln] = poly[e, r_, K + mo]
                ecur[i, ln] = e
                xb[i, ln] = nodes[e]
                le[i, ln] = elem_len[e]
                elo[i, ln] = nodes[e]
                ehi[i, ln] = nodes[e + 1] if e < nodes.shape[0] - 2 else L_up
        for ln in range(nl):
            P = AB[A_X * NP + ln] - off
            xd = _deck_x(P, direction, L, L_up)
            AB[(XI + i) * NP + ln] = (xd - xb[i, ln]) / le[i, ln]
            AB[(DL + i) * NP + ln] = direction / le[i, ln]


@_njit(inline="always")
def _road(
    lay,
    n,
    nl,
    off_t,
    lane_row,
    road_vals,
    road_x0,
    road_h,
    amps,
    phases,
    wavenum,
    rcell,
    rv,
    roff,
    AB,
):
    """Set the road elevation and slope under each axle.

    Quintic Hermite on the lane's cached table cell (refreshed when the axle leaves it), the
    exact harmonic sum off the table.
    """
    NP = nl + ROW_PAD
    road_n = road_vals.shape[1]
    top = road_n - 1.0
    rows = lay[0]
    RR = rows[4]
    RDR = rows[5]
    for i in range(n):
        off = off_t[i]
        refresh = False
        for ln in range(nl):
            sc = (AB[A_X * NP + ln] - off - road_x0) / road_h
            jf = rcell[i, ln]
            refresh |= ~((sc >= jf) & (sc < jf + 1.0))
        if refresh:
            for ln in range(nl):
                sc = (AB[A_X * NP + ln] - off - road_x0) / road_h
                jf = rcell[i, ln]
                if (sc >= jf) & (sc < jf + 1.0):
                    continue
                b = lane_row[ln]
                if sc < 0.0 or sc > top:
                    roff[i, ln] = True
                    rcell[i, ln] = np.nan  # never valid: re-examined every step
                    continue
                roff[i, ln] = False
                jc = int(np.floor(sc))
                if jc > road_n - 2:
                    jc = road_n - 2
                rcell[i, ln] = jc
                for q in range(3):
                    rv[q, i, ln] = road_vals[b, jc, q]
                    rv[3 + q, i, ln] = road_vals[b, jc + 1, q]
        for ln in range(nl):
            sc = (AB[A_X * NP + ln] - off - road_x0) / road_h
            t = sc - rcell[i, ln]
            t = 0.0 if t < 0.0 else (1.0 if t > 1.0 else t)
            r, dr = _quintic(
                t,
                road_h,
                rv[0, i, ln],
                rv[1, i, ln],
                rv[2, i, ln],
                rv[3, i, ln],
                rv[4, i, ln],
                rv[5, i, ln],
            )
            AB[(RR + i) * NP + ln] = r
            AB[(RDR + i) * NP + ln] = dr
        if refresh:
            for ln in range(nl):
                if roff[i, ln]:
                    r, dr = _road_exact(
                        AB[A_X * NP + ln] - off, lane_row[ln], amps, phases, wavenum
                    )
                    AB[(RR + i) * NP + ln] = r
                    AB[(RDR + i) * NP + ln] = dr


@_njit(inline="always")
def _body_forces(lay, n, nl, engine, ea_t, two_pi_f, ep_t, controlled, lt_t, AB):
    """Known vertical forces on each axle's body: engine excitation and load transfer."""
    NP = nl + ROW_PAD
    FVN = lay[0][9]
    for i in range(n):
        for ln in range(nl):
            AB[(FVN + i) * NP + ln] = 0.0
        ea = ea_t[i]
        if engine and ea != 0.0:
            ep = ep_t[i]
            for ln in range(nl):
                AB[(FVN + i) * NP + ln] += ea * np.sin(two_pi_f * AB[A_TIME * NP + ln] + ep)
        if controlled:
            lt = lt_t[i]
            for ln in range(nl):
                AB[(FVN + i) * NP + ln] += lt * AB[A_AEFF * NP + ln]


@_njit(inline="always")
def _start(lay, n, nl, K, W_t, g0, g1, gfac, gv4_t, MB, AB):
    """Start step 0: shapes and modal static loads, then s_0 = w_{-1} + G_0 T_0.

    From the carried predictor (in the w rows) and forces.
    """
    NP = nl + ROW_PAD
    cf = lay[2]
    XI, _, TF = lay[0][:3]
    ZS = lay[0][12]
    ZW = lay[0][13]
    for k in range(K):
        ga = g0[k]
        gb = g1[k]
        for ln in range(nl):
            fb = 0.0
            p = 0.0
            for i in range(n):
                phi = _horner(
                    MB[k, cf + 4 * i, ln],
                    MB[k, cf + 4 * i + 1, ln],
                    MB[k, cf + 4 * i + 2, ln],
                    MB[k, cf + 4 * i + 3, ln],
                    AB[(XI + i) * NP + ln],
                )
                fb -= W_t[i] * phi
                p += phi * AB[(TF + i) * NP + ln]
            p *= gfac
            MB[k, M_FB, ln] = fb
            MB[k, M_PROJ, ln] = p
            MB[k, M_Q, ln] = MB[k, M_WQ, ln] + ga * p
            MB[k, M_QD, ln] = MB[k, M_WQD, ln] + gb * p
    for i in range(n):
        for s_ in range(4):
            g = gv4_t[4 * i + s_]
            for ln in range(nl):
                AB[(ZS + 4 * i + s_) * NP + ln] = (
                    AB[(ZW + 4 * i + s_) * NP + ln] + g * AB[(TF + i) * NP + ln]
                )


@_njit(inline="always")
def _predict_contact(lay, n, nl, K, bphi, g0, g1, W_t, kc_t, cc_t, gfac, MB, AB):
    """Predict the bridge and set up the contact system, one pass per mode.

    The pass computes the shapes phi, phi' at the axles and the modal static loads of
    step j, the bridge predictor w_{j-1} = Phi s_{j-1} + G_{j-1} T_{j-1} + Gamma (f_{j-1} +
    f_j), and the bridge parts of E w and E G of the contact system (``gfac`` 0.0 without
    interaction: the deck then feels no tyre forces, G has no bridge rows).
    """
    NP = nl + ROW_PAD
    cf = lay[2]
    rows = lay[0]
    XI = rows[0]
    DL = rows[1]
    RHS = rows[6]
    EG = rows[14]
    for i in range(n):
        for ln in range(nl):
            AB[(RHS + i) * NP + ln] = 0.0
        for i2 in range(n):
            for ln in range(nl):
                AB[(EG + n * i + i2) * NP + ln] = 0.0
    for k in range(K):
        p00 = bphi[k, 0]
        p01 = bphi[k, 1]
        p10 = bphi[k, 2]
        p11 = bphi[k, 3]
        ga = g0[k]
        gb = g1[k]
        for ln in range(nl):
            fn = 0.0
            for i in range(n):
                phi = _horner(
                    MB[k, cf + 4 * i, ln],
                    MB[k, cf + 4 * i + 1, ln],
                    MB[k, cf + 4 * i + 2, ln],
                    MB[k, cf + 4 * i + 3, ln],
                    AB[(XI + i) * NP + ln],
                )
                MB[k, M_SH + i, ln] = phi
                fn -= W_t[i] * phi
            f = MB[k, M_FB, ln] + fn
            MB[k, M_FB, ln] = fn
            qk = MB[k, M_Q, ln]
            qdk = MB[k, M_QD, ln]
            pr = MB[k, M_PROJ, ln]  # sum_i phi_i T_i of step j-1 (zero without interaction)
            w0 = p00 * qk + p01 * qdk + ga * pr + ga * f
            w1 = p10 * qk + p11 * qdk + gb * pr + gb * f
            MB[k, M_WQ, ln] = w0
            MB[k, M_WQD, ln] = w1
            v = AB[A_V * NP + ln]
            for i in range(n):
                x = AB[(XI + i) * NP + ln]
                phi = MB[k, M_SH + i, ln]
                c1 = MB[k, cf + 4 * i + 1, ln]
                c2 = MB[k, cf + 4 * i + 2, ln]
                c3 = MB[k, cf + 4 * i + 3, ln]
                dphi = ((3.0 * c3 * x + 2.0 * c2) * x + c1) * AB[(DL + i) * NP + ln]
                al = -kc_t[i] * phi - cc_t[i] * v * dphi
                be = -cc_t[i] * phi
                AB[(RHS + i) * NP + ln] += al * w0 + be * w1
                e = (al * ga + be * gb) * gfac
                for i2 in range(n):
                    AB[(EG + n * i + i2) * NP + ln] += e * MB[k, M_SH + i2, ln]


@_njit(inline="always")
def _static_shapes(lay, n, nl, nm2, W_t, IB, AB):
    """Set the static influence lines at the axles and the running static maxima.

    The influence lines of deflection | moment at the monitors, and the running max |static
    deflection / moment| under the static axle loads.
    """
    NP = nl + ROW_PAD
    IL, CF, _, _, ST, _ = lay[1]
    XI = lay[0][0]
    for mo in range(nm2):
        for ln in range(nl):
            st = 0.0
            for i in range(n):
                p = _horner(
                    IB[mo, CF + 4 * i, ln],
                    IB[mo, CF + 4 * i + 1, ln],
                    IB[mo, CF + 4 * i + 2, ln],
                    IB[mo, CF + 4 * i + 3, ln],
                    AB[(XI + i) * NP + ln],
                )
                IB[mo, IL + i, ln] = p
                st += W_t[i] * p
            a_ = abs(st)
            IB[mo, ST, ln] = a_ if a_ > IB[mo, ST, ln] else IB[mo, ST, ln]


@_njit(inline="always")
def _vehicle_solve(
    lay, n, nl, phi4_t, gb4_t, gv4_t, kb4_t, cs_t, tb_t, ibm_t, a0_t, kc_t, cc_t, W_t, tl, AB
):
    """Solve the vehicle step: predictor, contact forces, states, accelerations.

    The vehicle predictor, the contact forces T_j from (I - E G) T = E w + e, the vehicle
    states s_j = w + G T, body accelerations and tyre compressions. ``tl``: 1.0 when the
    deck carries W - T (interaction), 0.0 when it carries W.
    """
    NP = nl + ROW_PAD
    _, _, TF, LD, RR, RDR, RHS, CMIN, FVB, FVN, BY, BYM, ZS, ZW, EG, MAT, _ = lay[0]
    # the vehicle predictor, one pass per state slot: its constants are read from the tuples
    # outside the pass (a tuple read at an index that is not a constant inside the loop over
    # lanes becomes a branch table, which keeps the loop scalar)
    for i in range(n):
        for s_ in range(4):
            ga = gb4_t[4 * i + s_]
            gt = gv4_t[4 * i + s_]
            p0 = phi4_t[16 * i + 4 * s_]
            p1 = phi4_t[16 * i + 4 * s_ + 1]
            p2 = phi4_t[16 * i + 4 * s_ + 2]
            p3 = phi4_t[16 * i + 4 * s_ + 3]
            for ln in range(nl):
                AB[(ZW + 4 * i + s_) * NP + ln] = (
                    p0 * AB[(ZS + 4 * i) * NP + ln]
                    + p1 * AB[(ZS + 4 * i + 1) * NP + ln]
                    + p2 * AB[(ZS + 4 * i + 2) * NP + ln]
                    + p3 * AB[(ZS + 4 * i + 3) * NP + ln]
                    + ga * (AB[(FVB + i) * NP + ln] + AB[(FVN + i) * NP + ln])
                    + gt * AB[(TF + i) * NP + ln]
                )
    for ln in range(nl):  # axles inside: their loop unrolls and the tuple indices are constants
        for i in range(n):
            cs = cs_t[i]
            kci = kc_t[i]
            cci = cc_t[i]
            AB[(RHS + i) * NP + ln] += (
                kci * AB[(ZW + 4 * i + cs) * NP + ln]
                + cci * AB[(ZW + 4 * i + cs + 2) * NP + ln]
                - kci * AB[(RR + i) * NP + ln]
                - cci * AB[A_V * NP + ln] * AB[(RDR + i) * NP + ln]
            )
    # (I - E G) T = E w + e by elimination without pivoting (diagonally dominant) and back
    # substitution, assembled and solved in registers: every loop has a constant trip count
    # and unrolls inside the pass over lanes
    for ln in range(nl):
        for r_ in range(n * n):
            AB[(MAT + r_) * NP + ln] = a0_t[r_] - AB[(EG + r_) * NP + ln]
        for col in range(n):
            inv = 1.0 / AB[(MAT + n * col + col) * NP + ln]
            AB[(MAT + n * col + col) * NP + ln] = inv
            for r_ in range(n):
                if r_ > col:
                    fac = AB[(MAT + n * r_ + col) * NP + ln] * inv
                    for c_ in range(n):
                        if c_ > col:
                            AB[(MAT + n * r_ + c_) * NP + ln] -= (
                                fac * AB[(MAT + n * col + c_) * NP + ln]
                            )
                    AB[(RHS + r_) * NP + ln] -= fac * AB[(RHS + col) * NP + ln]
        for rr_ in range(n):
            r_ = n - 1 - rr_
            acc = AB[(RHS + r_) * NP + ln]
            for c_ in range(n):
                if c_ > r_:
                    acc -= AB[(MAT + n * r_ + c_) * NP + ln] * AB[(TF + c_) * NP + ln]
            AB[(TF + r_) * NP + ln] = acc * AB[(MAT + n * r_ + r_) * NP + ln]
    for ln in range(nl):  # as above: axles inside
        for i in range(n):
            Wi = W_t[i]
            tb = tb_t[i]
            ibm = ibm_t[i]
            Ti = AB[(TF + i) * NP + ln]
            comp = Wi - Ti
            AB[(LD + i) * NP + ln] = Wi - tl * Ti
            AB[(CMIN + i) * NP + ln] = (
                comp if comp < AB[(CMIN + i) * NP + ln] else AB[(CMIN + i) * NP + ln]
            )
            f = AB[(FVN + i) * NP + ln]
            for s_ in range(4):
                z = AB[(ZW + 4 * i + s_) * NP + ln] + gv4_t[4 * i + s_] * Ti
                AB[(ZS + 4 * i + s_) * NP + ln] = z
                f -= kb4_t[4 * i + s_] * z
            f -= tb * Ti
            y = f * ibm
            AB[(BY + i) * NP + ln] = y
            ay = abs(y)
            AB[(BYM + i) * NP + ln] = (
                ay if ay > AB[(BYM + i) * NP + ln] else AB[(BYM + i) * NP + ln]
            )
            AB[(FVB + i) * NP + ln] = AB[(FVN + i) * NP + ln]


@_njit(inline="always")
def _start_dense(lay, n, nl, S, dgv, AB):
    """Step 0 of a dense vehicle: its states s_0 = w_{-1} + G_v T_0 (after :func:`_start`)."""
    NP = nl + ROW_PAD
    TF = lay[0][2]
    ZS = lay[0][12]
    ZW = lay[0][13]
    for r in range(S):
        for ln in range(nl):
            AB[(ZS + r) * NP + ln] = AB[(ZW + r) * NP + ln]
        for i in range(n):
            g = dgv[n * r + i]
            if g != 0.0:
                for ln in range(nl):
                    AB[(ZS + r) * NP + ln] += g * AB[(TF + i) * NP + ln]


@_njit(inline="always")
def _vehicle_solve_dense(
    lay, n, nl, S, dphi, dgam, dgv, dcz_t, dby, dbt, dbf, a0_t, kc_t, cc_t, W_t, tl, AB
):
    """Solve the vehicle step as :func:`_vehicle_solve`, for a dense vehicle block.

    A dense block is a rigid-body vehicle's: the vehicle predictor w = Phi_v s + Gamma_v
    (f_{j-1} + f_j) + G_v T_{j-1} over its S = 2 nv state slots, the contact forces T_j, the
    states s_j = w + G_v T_j and the body accelerations above the axles. The maps are padded
    with zeros to :func:`_dense_width_of` slots (:func:`model_arrays`), so that every loop
    over slots has a compile-time trip count: LLVM can unroll them, and where it does each
    output row is one pass over the lanes at constant row offsets, which it proves
    independent and vectorises. With a run-time slot count the offsets were run-time values,
    the alias checks exceeded LLVM's budget and the passes stayed scalar (3-4x slower). At 16
    slots (five axles) LLVM keeps part of the loop over rows rolled (docs/envs.md, Speed).
    """
    NP = nl + ROW_PAD
    _, _, TF, LD, RR, RDR, RHS, CMIN, FVB, FVN, BY, BYM, ZS, ZW, EG, MAT, _ = lay[0]
    nv = S // 2
    NS = _dense_width(n)
    for r in range(NS):
        for ln in range(nl):
            acc = 0.0
            for c in range(NS):
                acc += dphi[NS * r + c] * AB[(ZS + c) * NP + ln]
            for f in range(n):
                acc += dgam[n * r + f] * (AB[(FVB + f) * NP + ln] + AB[(FVN + f) * NP + ln])
                acc += dgv[n * r + f] * AB[(TF + f) * NP + ln]
            AB[(ZW + r) * NP + ln] = acc
    for ln in range(nl):  # axles inside: their loop unrolls and the tuple indices are constants
        for i in range(n):
            c = dcz_t[i]
            kci = kc_t[i]
            cci = cc_t[i]
            AB[(RHS + i) * NP + ln] += (
                kci * AB[(ZW + c) * NP + ln]
                + cci * AB[(ZW + nv + c) * NP + ln]
                - kci * AB[(RR + i) * NP + ln]
                - cci * AB[A_V * NP + ln] * AB[(RDR + i) * NP + ln]
            )
    # (I - E G) T = E w + e: as in _vehicle_solve
    for ln in range(nl):
        for r_ in range(n * n):
            AB[(MAT + r_) * NP + ln] = a0_t[r_] - AB[(EG + r_) * NP + ln]
        for col in range(n):
            inv = 1.0 / AB[(MAT + n * col + col) * NP + ln]
            AB[(MAT + n * col + col) * NP + ln] = inv
            for r_ in range(n):
                if r_ > col:
                    fac = AB[(MAT + n * r_ + col) * NP + ln] * inv
                    for c_ in range(n):
                        if c_ > col:
                            AB[(MAT + n * r_ + c_) * NP + ln] -= (
                                fac * AB[(MAT + n * col + c_) * NP + ln]
                            )
                    AB[(RHS + r_) * NP + ln] -= fac * AB[(RHS + col) * NP + ln]
        for rr_ in range(n):
            r_ = n - 1 - rr_
            acc = AB[(RHS + r_) * NP + ln]
            for c_ in range(n):
                if c_ > r_:
                    acc -= AB[(MAT + n * r_ + c_) * NP + ln] * AB[(TF + c_) * NP + ln]
            AB[(TF + r_) * NP + ln] = acc * AB[(MAT + n * r_ + r_) * NP + ln]
    for ln in range(nl):
        for i in range(n):
            Wi = W_t[i]
            Ti = AB[(TF + i) * NP + ln]
            comp = Wi - Ti
            AB[(LD + i) * NP + ln] = Wi - tl * Ti
            AB[(CMIN + i) * NP + ln] = (
                comp if comp < AB[(CMIN + i) * NP + ln] else AB[(CMIN + i) * NP + ln]
            )
    for r in range(NS):
        for ln in range(nl):
            acc = AB[(ZW + r) * NP + ln]
            for i in range(n):
                acc += dgv[n * r + i] * AB[(TF + i) * NP + ln]
            AB[(ZS + r) * NP + ln] = acc
    for a in range(n):
        for ln in range(nl):
            acc = 0.0
            for c in range(NS):
                acc += dby[NS * a + c] * AB[(ZS + c) * NP + ln]
            for i in range(n):
                acc += dbt[n * a + i] * AB[(TF + i) * NP + ln]
                acc += dbf[n * a + i] * AB[(FVN + i) * NP + ln]
            AB[(BY + a) * NP + ln] = acc
            ay = abs(acc)
            AB[(BYM + a) * NP + ln] = (
                ay if ay > AB[(BYM + a) * NP + ln] else AB[(BYM + a) * NP + ln]
            )
    for f in range(n):
        for ln in range(nl):
            AB[(FVB + f) * NP + ln] = AB[(FVN + f) * NP + ln]


@_njit(inline="always")
def _update_outputs(lay, n, nl, K, nm2, g0, g1, inv_omega2, out_rows, gfac, sfac, MB, IB, AB):
    """Set the bridge states and the modal part of the monitored outputs.

    Bridge states s_j = w + G_j T_j; outputs Y = rows . q_eff with the statically corrected
    q_eff = q + (phi . loads) / omega^2 (``sfac`` 1.0, or 0.0 without the correction), four
    modes per pass so that the sums stay in registers.
    """
    NP = nl + ROW_PAD
    Y = lay[1][2]
    TF = lay[0][2]
    LD = lay[0][3]
    for mo in range(nm2):
        for ln in range(nl):
            IB[mo, Y, ln] = 0.0
    for k in range(K):
        ga = g0[k]
        gb = g1[k]
        io2 = inv_omega2[k] * sfac
        for ln in range(nl):
            p = 0.0
            u = 0.0
            for i in range(n):
                phi = MB[k, M_SH + i, ln]
                p += phi * AB[(TF + i) * NP + ln]
                u += phi * AB[(LD + i) * NP + ln]
            p *= gfac
            MB[k, M_PROJ, ln] = p
            qk = MB[k, M_WQ, ln] + ga * p
            MB[k, M_Q, ln] = qk
            MB[k, M_QD, ln] = MB[k, M_WQD, ln] + gb * p
            MB[k, M_QE, ln] = qk + u * io2
    K4 = K - K % 4
    for k in range(0, K4, 4):
        for mo in range(nm2):
            r0 = out_rows[mo, k]
            r1 = out_rows[mo, k + 1]
            r2 = out_rows[mo, k + 2]
            r3 = out_rows[mo, k + 3]
            for ln in range(nl):
                IB[mo, Y, ln] += (
                    r0 * MB[k, M_QE, ln]
                    + r1 * MB[k + 1, M_QE, ln]
                    + r2 * MB[k + 2, M_QE, ln]
                    + r3 * MB[k + 3, M_QE, ln]
                )
    for k in range(K4, K):
        for mo in range(nm2):
            r0 = out_rows[mo, k]
            for ln in range(nl):
                IB[mo, Y, ln] += r0 * MB[k, M_QE, ln]


@_njit(inline="always")
def _finish_outputs(lay, n, nl, nm2, sfac, IB, AB):
    """Add the influence-line part of the statically corrected outputs; the running max."""
    NP = nl + ROW_PAD
    IL, _, Y, YM, _, _ = lay[1]
    LD = lay[0][3]
    for mo in range(nm2):
        for ln in range(nl):
            y = IB[mo, Y, ln]
            u = 0.0
            for i in range(n):
                u += IB[mo, IL + i, ln] * AB[(LD + i) * NP + ln]
            y += u * sfac
            IB[mo, Y, ln] = y
            ay = abs(y)
            IB[mo, YM, ln] = ay if ay > IB[mo, YM, ln] else IB[mo, YM, ln]


# ------------------------------------------------------------------------------------------
# the lock-step kernel
# ------------------------------------------------------------------------------------------


@_njit(nogil=True)
def _lanes(
    lane_t,
    rows,
    controlled,
    x_start,
    v_start,
    accel,
    step0,
    dt,
    seg_steps,
    direction,
    nodes,
    elem_len,
    poly,
    K,
    bphi,
    g0,
    g1,
    interaction,
    slot_idx,
    phi4_t,
    gb4_t,
    gv4_t,
    kb4_t,
    cs_t,
    tb_t,
    ibm_t,
    a0_t,
    kc_t,
    cc_t,
    W_t,
    off_t,
    ea_t,
    eng_freq,
    ep_t,
    lt_t,
    dense,
    S_dense,
    dphi,
    dgam,
    dgv,
    dcz_t,
    dby,
    dbt,
    dbf,
    out_rows,
    nm2,
    inv_omega2,
    static_corr,
    road_vals,
    road_x0,
    road_h,
    road_smooth,
    amps,
    phases,
    wavenum,
    w_prev,
    T_state,
    s_out,
    mon_out,
    chunk_max,
    chunk_static,
    chunk_mincomp,
    finite,
):
    """Advance the crossings ``rows`` by segments of steps, in lock-step blocks (module docstring).

    ``seg_steps`` (n_seg,) gives the steps of each segment (a 0 ends the list); ``x_start``,
    ``v_start`` and ``accel`` are (n_seg, B): each crossing's position, speed and held
    acceleration at the start of each segment. Each segment runs exactly as a call of its own
    would (its workspaces set up from the carried state and written back at its end), so a call
    of several segments gives bit for bit what one call per segment gives; the chunk extremes
    are taken over all of them.

    Blocks of ``len(lane_t)`` lanes, a compile-time constant like the axle count (tuple
    lengths), so that LLVM sees fixed strides and trip counts, one after the other; in the
    last block, lanes beyond the remaining crossings repeat its last crossing and are not
    written back. One compiled function, no compiled caller: a caller would optimise this
    body a second time when it links it (twice the compilation).
    """
    nl = len(lane_t)
    nrows = rows.shape[0]
    for lo in range(0, nrows, nl):
        hi = min(lo + nl, nrows)
        nb = hi - lo
        n = len(W_t)
        NP = nl + ROW_PAD
        two_pi_f = 2.0 * np.pi * eng_freq
        gfac = 1.0 if interaction else 0.0
        sfac = 1.0 if static_corr else 0.0
        tl = gfac
        engine = False
        for i in range(n):
            if ea_t[i] != 0.0:
                engine = True
        lay = (_a_rows(n), _i_rows(n), _m_cf(n))  # workspace row offsets, passed to the passes
        ab = lay[0]
        TF, CMIN, FVB, FVN, BYM, ZS, ZW, FA = (
            ab[2],
            ab[7],
            ab[8],
            ab[9],
            ab[11],
            ab[12],
            ab[13],
            ab[16],
        )
        _, _, I_Y, I_YM, I_ST, FI = lay[1]
        FM = lay[2] + 4 * n
        steps_before = 0
        for seg in range(seg_steps.shape[0]):
            m = seg_steps[seg]
            if m == 0:
                break
            # ---- per-lane inputs (lanes beyond the block repeat its last crossing)
            lane_row = np.empty(nl, dtype=np.int64)
            x0 = np.empty(nl)
            v0 = np.empty(nl)
            acc = np.empty(nl)
            tstop = np.empty(nl)
            st0 = np.empty(nl)
            for ln in range(nl):
                b = rows[lo + min(ln, nb - 1)]
                lane_row[ln] = b
                x0[ln] = x_start[seg, b]
                v0[ln] = v_start[seg, b]
                acc[ln] = accel[seg, b]
                st0[ln] = step0[b] + steps_before
                tstop[ln] = -v0[ln] / acc[ln] if acc[ln] < 0.0 else np.inf
            # ---- workspaces (zero: off-deck coefficients, zero maxima) and lane caches
            MB = np.zeros((K, FM, NP))
            IB = np.zeros((nm2, FI, NP))
            AB = np.zeros(FA * NP)
            ecur = np.full((n, nl), -1, dtype=np.int64)
            # the element (or off-deck range) an axle is in: [elo, ehi)
            elo = np.full((n, nl), np.inf)
            ehi = np.full((n, nl), -np.inf)
            xb = np.zeros((n, nl))
            le = np.ones((n, nl))
            moved = np.zeros(nl, dtype=np.bool_)
            # road-table cell under each axle (as float), nan = none
            rcell = np.full((n, nl), np.nan)
            rv = np.zeros((6, n, nl))
            roff = np.zeros((n, nl), dtype=np.bool_)
            for ln in range(nl):
                b = lane_row[ln]
                for k in range(K):
                    MB[k, M_WQ, ln] = w_prev[b, k]
                    MB[k, M_WQD, ln] = w_prev[b, K + k]
                for i in range(n):
                    AB[(TF + i) * NP + ln] = T_state[b, i]
                    AB[(CMIN + i) * NP + ln] = np.inf
                    for s_ in range(4):
                        r_ = slot_idx[i, s_]
                        if r_ >= 0:
                            AB[(ZW + 4 * i + s_) * NP + ln] = w_prev[b, 2 * K + r_]

            for j in range(m + 1):
                _kinematics(nl, j, dt, controlled, x0, v0, acc, tstop, st0, AB)
                _track_elements(
                    lay,
                    n,
                    nl,
                    K,
                    off_t,
                    direction,
                    nodes,
                    elem_len,
                    poly,
                    ecur,
                    elo,
                    ehi,
                    xb,
                    le,
                    moved,
                    MB,
                    IB,
                    AB,
                )
                _body_forces(lay, n, nl, engine, ea_t, two_pi_f, ep_t, controlled, lt_t, AB)
                if j == 0:
                    _start(lay, n, nl, K, W_t, g0, g1, gfac, gv4_t, MB, AB)
                    if dense:
                        _start_dense(lay, n, nl, S_dense, dgv, AB)
                    for i in range(n):
                        for ln in range(nl):
                            AB[(FVB + i) * NP + ln] = AB[(FVN + i) * NP + ln]
                    continue
                if not road_smooth:
                    _road(
                        lay,
                        n,
                        nl,
                        off_t,
                        lane_row,
                        road_vals,
                        road_x0,
                        road_h,
                        amps,
                        phases,
                        wavenum,
                        rcell,
                        rv,
                        roff,
                        AB,
                    )
                _predict_contact(lay, n, nl, K, bphi, g0, g1, W_t, kc_t, cc_t, gfac, MB, AB)
                _static_shapes(lay, n, nl, nm2, W_t, IB, AB)
                if dense:
                    _vehicle_solve_dense(
                        lay,
                        n,
                        nl,
                        S_dense,
                        dphi,
                        dgam,
                        dgv,
                        dcz_t,
                        dby,
                        dbt,
                        dbf,
                        a0_t,
                        kc_t,
                        cc_t,
                        W_t,
                        tl,
                        AB,
                    )
                else:
                    _vehicle_solve(
                        lay,
                        n,
                        nl,
                        phi4_t,
                        gb4_t,
                        gv4_t,
                        kb4_t,
                        cs_t,
                        tb_t,
                        ibm_t,
                        a0_t,
                        kc_t,
                        cc_t,
                        W_t,
                        tl,
                        AB,
                    )
                if j == m:  # the predictor that continues from s_m is w_{m-1}
                    for ln in range(nb):
                        b = lane_row[ln]
                        for k in range(K):
                            w_prev[b, k] = MB[k, M_WQ, ln]
                            w_prev[b, K + k] = MB[k, M_WQD, ln]
                        for i in range(n):
                            for s_ in range(4):
                                r_ = slot_idx[i, s_]
                                if r_ >= 0:
                                    w_prev[b, 2 * K + r_] = AB[(ZW + 4 * i + s_) * NP + ln]
                _update_outputs(
                    lay, n, nl, K, nm2, g0, g1, inv_omega2, out_rows, gfac, sfac, MB, IB, AB
                )
                _finish_outputs(lay, n, nl, nm2, sfac, IB, AB)
            # ---- results: states by row, chunk extremes by position in ``rows``
            for ln in range(nb):
                b = lane_row[ln]
                pos = lo + ln
                ok = True
                for k in range(K):
                    q = MB[k, M_Q, ln]
                    qd = MB[k, M_QD, ln]
                    s_out[b, k] = q
                    s_out[b, K + k] = qd
                    ok &= np.isfinite(q) & np.isfinite(qd)
                for i in range(n):
                    for s_ in range(4):
                        r_ = slot_idx[i, s_]
                        if r_ >= 0:
                            z = AB[(ZS + 4 * i + s_) * NP + ln]
                            s_out[b, 2 * K + r_] = z
                            ok &= np.isfinite(z)
                    t_ = AB[(TF + i) * NP + ln]
                    T_state[b, i] = t_
                    ok &= np.isfinite(t_)
                    c_min = AB[(CMIN + i) * NP + ln]
                    c_body = AB[(BYM + i) * NP + ln]
                    if seg == 0:
                        chunk_mincomp[pos, i] = c_min
                        chunk_max[pos, nm2 + i] = c_body
                    else:  # the extremes over every segment of the call
                        chunk_mincomp[pos, i] = min(chunk_mincomp[pos, i], c_min)
                        chunk_max[pos, nm2 + i] = max(chunk_max[pos, nm2 + i], c_body)
                for mo in range(nm2):
                    mon_out[b, mo] = IB[mo, I_Y, ln]
                    if seg == 0:
                        chunk_static[pos, mo] = IB[mo, I_ST, ln]
                        chunk_max[pos, mo] = IB[mo, I_YM, ln]
                    else:
                        chunk_static[pos, mo] = max(chunk_static[pos, mo], IB[mo, I_ST, ln])
                        chunk_max[pos, mo] = max(chunk_max[pos, mo], IB[mo, I_YM, ln])
                finite[pos] = ok if seg == 0 else finite[pos] and ok
            steps_before += m
