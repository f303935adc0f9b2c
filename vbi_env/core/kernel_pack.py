"""The per-model constants of the compiled kernel, packed in the order of its parameters.

:func:`model_arrays` turns a :class:`~vbi_env.core.model.CoupledModel` into the arguments
of :func:`vbi_env.core.kernel_numerics._lanes` that do not change between calls: the per-mode
products of ``bridge_gamma`` and the contact coefficients, the element table in polynomial
form, and the vehicle's maps: per-axle blocks when the vehicle's matrices are block diagonal
per axle (the independent-axle vehicles), else the dense maps over its 2 nv state slots
(:func:`_dense_vehicle`, zero padded to
:func:`~vbi_env.core.kernel_numerics._dense_width_of` slots; the rigid-body vehicles of
docs/model.md §6, whose bodies couple their axles). Plain numpy, run once per model.
"""

from __future__ import annotations

import numpy as np

from vbi_env.core.kernel_numerics import _dense_width_of

__all__ = ["model_arrays"]


def _vehicle_blocks(model) -> tuple | None:
    """Return the per-axle 4-slot blocks of the vehicle maps, or None.

    The slots are (z_body, z_contact, z_body', z_contact'); None when the vehicle matrices
    are not block diagonal per axle.
    """
    v = model.vehicle
    nv, n = model.nv, model.n_axles
    body, cd = v.axle_dofs[:, 0], v.axle_dofs[:, 1]
    Phi, Gam, Gv = model.vehicle_phi, model.vehicle_gamma, model.G_vehicle
    idx = np.full((n, 4), -1, dtype=np.int64)  # vehicle-state index of each slot
    for i in range(n):
        b, c = int(body[i]), int(cd[i])
        idx[i] = [b, c, nv + b, nv + c] if b != c else [b, -1, nv + b, -1]
    phi4 = np.zeros((n, 4, 4))
    gb4 = np.zeros((n, 4))  # response to the known force on the body DOF
    gv4 = np.zeros((n, 4))  # response to the axle's tyre force T_i
    kb4 = np.zeros((n, 4))  # the body DOF's internal force per slot (stiffness | damping)
    Phi_r = np.zeros_like(Phi)
    Gam_r = np.zeros_like(Gam)
    Gv_r = np.zeros_like(Gv)
    Kb_r = np.zeros((n, 2 * nv))
    Kb = np.concatenate([v.stiffness[body], v.damping[body]], axis=1)
    for i in range(n):
        for s_ in range(4):
            r = idx[i, s_]
            if r < 0:
                continue
            gb4[i, s_] = Gam[r, body[i]]
            gv4[i, s_] = Gv[r, i]
            kb4[i, s_] = Kb[i, r]
            Gam_r[r, body[i]] = Gam[r, body[i]]
            if body[i] != cd[i]:
                Gam_r[r, cd[i]] = Gam[r, cd[i]]
            Gv_r[r, i] = Gv[r, i]
            Kb_r[i, r] = Kb[i, r]
            for t_ in range(4):
                c = idx[i, t_]
                if c >= 0:
                    phi4[i, s_, t_] = Phi[r, c]
                    Phi_r[r, c] = Phi[r, c]
    exact = (
        np.array_equal(Phi_r, Phi)
        and np.array_equal(Gam_r, Gam)
        and np.array_equal(Gv_r, Gv)
        and np.array_equal(Kb_r, Kb)
    )
    if not exact:  # pragma: no cover - axles are independent by construction
        return None
    contact_slot = np.array([1 if body[i] != cd[i] else 0 for i in range(n)], dtype=np.int64)
    t_on_body = np.array([1.0 if body[i] == cd[i] else 0.0 for i in range(n)])
    return idx, phi4, gb4, gv4, kb4, contact_slot, t_on_body


def _dense_vehicle(model) -> tuple:
    """Return the dense vehicle maps of a vehicle whose bodies couple its axles.

    Over 2 nv slots (the vehicle states, in order): Phi_v (S x S), the response to the known-force
    channels (S x n) and to the tyre forces (S x n), each axle's contact DOF, and the body
    accelerations above the axles from the slots (n x S), the tyre forces (n x n) and the channels
    (n x n). Channel 0 carries the longitudinal acceleration (its generalised forces, the
    vehicle's ``acceleration_forces``: a rigid body's pitch moments); the others are zero.
    """
    v = model.vehicle
    K, nv, n, nm = model.n_modes, model.nv, model.n_axles, model.n_monitor
    channels = np.zeros((nv, n))
    channels[:, 0] = v.acceleration_forces()
    gam = model.vehicle_gamma @ channels  # (S, n)
    body = slice(2 * nm, 2 * nm + n)
    by = model.output_state[2 * K :, body].T  # (n, S)
    bt = model.output_force[:, body].T  # (n_out, n_T)
    bf = (channels.T @ model.output_known[:, body]).T  # (n_out, n_channels)
    return model.vehicle_phi, gam, model.G_vehicle, v.contact_dof, by, bt, bf


def _element_polynomials(model) -> np.ndarray:
    """(n_elements, 4, C) coefficients c0..c3 of the cubic in xi of each element column."""
    ev = model.element_values  # nodal values (w1, theta1, w2, theta2) x columns
    Le = model.bridge.element_length[:, None]
    a0, a1, a2, a3 = ev[:, 0], ev[:, 1] * Le, ev[:, 2], ev[:, 3] * Le
    return np.ascontiguousarray(
        np.stack([a0, a1, -3 * a0 - 2 * a1 + 3 * a2 - a3, 2 * a0 + a1 - 2 * a2 + a3], axis=1)
    )


def _padded_block(a: np.ndarray, rows: int, cols: int) -> np.ndarray:
    """Return ``a`` zero padded to ``rows`` x ``cols``, flat (row-major)."""
    out = np.zeros((rows, cols))
    out[: a.shape[0], : a.shape[1]] = a
    return out.ravel()


def model_arrays(model, moments: bool = True) -> tuple | None:
    """Return the per-model constants of the kernel, in the order of its parameters, or None.

    None when the kernel does not cover the model (the simulator then takes the numpy
    path): a traffic of several vehicles with their own kinematics (:mod:`vbi_env.core.traffic`)
    is one, and so is a vehicle of coupled DOFs with an engine excitation (the dense maps
    carry one known-force channel, the acceleration's). The vehicle's form follows its
    structure: per-axle blocks where each axle's DOFs form a block of their own
    (``axle_dofs``: the independent axles), else the dense maps (rigid bodies). Small
    per-axle constants are tuples: their length (the axle count) is a compile-time constant
    of the kernel, and their values stay in registers. ``moments=False``: the monitored
    outputs are the deflections only (n_mon instead of 2 n_mon), a smaller kernel for callers
    that never read the bending moments (the envs).
    """
    v = model.vehicle
    n = model.n_axles
    if getattr(v, "traffic", False):  # per-vehicle kinematics: the numpy path only
        return None
    dense = v.axle_dofs is None  # the kernel's two vehicle forms (kernel_numerics)
    if dense:
        if v.has_engine:  # pragma: no cover - no coupled-DOF vehicle carries an engine
            return None
        dphi, dgam, dgv, dcz, dby, dbt, dbf = _dense_vehicle(model)
        S = dense_slots = dphi.shape[0]
        NS = _dense_width_of(n)
        if S > NS:  # pragma: no cover - 2 nv <= 2 n + 6 for every rigid-body vehicle
            return None
        # the slots padded with zero rows and columns to NS: the kernel's loops over slots
        # then have a compile-time trip count
        dphi = _padded_block(dphi, NS, NS)
        dgam, dgv = _padded_block(dgam, NS, n), _padded_block(dgv, NS, n)
        dby = _padded_block(dby, n, NS)
        dbt, dbf = (np.ascontiguousarray(a, dtype=np.float64).ravel() for a in (dbt, dbf))
        idx = np.full((n, 4), -1, dtype=np.int64)  # slot r = 4 i + s holds vehicle state r
        for r in range(S):
            idx[r // 4, r % 4] = r
        phi4, gb4, gv4, kb4 = (np.zeros(16 * n), np.zeros(4 * n), np.zeros(4 * n), np.zeros(4 * n))
        contact_slot, t_on_body = np.zeros(n, dtype=np.int64), np.zeros(n)
        inv_body_mass = np.zeros(n)
        transfer = np.eye(1, n)[0]  # channel 0 = the acceleration
    else:
        blocks = _vehicle_blocks(model)
        if blocks is None:  # pragma: no cover
            return None
        idx, phi4, gb4, gv4, kb4, contact_slot, t_on_body = blocks
        body = v.axle_dofs[:, 0]
        inv_body_mass = 1.0 / np.diag(v.maps.mass_matrix)[body]
        transfer = v.acceleration_forces()[body]
        # placeholders: the dense vehicle path is not taken (the same types as a dense
        # vehicle's, so that both share one compiled kernel per axle count)
        dense_slots = 0
        dphi, dgam, dgv, dby, dbt, dbf = (np.zeros(1) for _ in range(6))
        dcz = np.zeros(n, dtype=np.int64)
    kc, cc = model.contact_stiffness, model.contact_damping
    cd = v.contact_dof
    nv = model.nv
    Gv = model.G_vehicle
    a0 = np.eye(model.n_axles) - (kc[:, None] * Gv[cd] + cc[:, None] * Gv[nv + cd])
    f64 = np.ascontiguousarray

    def tup(a):
        return tuple(float(x) for x in np.ravel(a))

    nm, K = model.n_monitor, int(model.n_modes)
    poly = _element_polynomials(model)  # columns: modes | deflection ILs | moment ILs
    rows = [model.deflection_rows, model.moment_rows] if moments else [model.deflection_rows]
    if not moments:
        poly = np.ascontiguousarray(poly[:, :, : K + nm])
    return (
        f64(model.bridge.nodes, dtype=np.float64),
        f64(model.bridge.element_length, dtype=np.float64),
        poly,
        int(model.n_modes),
        f64(model.bridge_phi.reshape(-1, 4)),
        f64(model.bridge_gamma[:, 0]),
        f64(model.bridge_gamma[:, 1]),
        bool(model.interaction),
        idx,
        tup(phi4),
        tup(gb4),
        tup(gv4),
        tup(kb4),
        tuple(int(c) for c in contact_slot),
        tup(t_on_body),
        tup(inv_body_mass),
        tup(a0),
        tup(kc),
        tup(cc),
        tup(model.static_loads),
        tup(v.axle_offsets),
        tup(v.engine_amplitude),
        float(v.engine_frequency),
        tup(v.engine_phase),
        tup(transfer),
        bool(dense),
        int(dense_slots),
        dphi,
        dgam,
        dgv,
        tuple(int(c) for c in np.ravel(dcz)),
        dby,
        dbt,
        dbf,
        f64(np.concatenate(rows)),
        int(len(rows) * nm),
        f64(1.0 / model.omega**2),
        bool(model.static_correction),
    )
