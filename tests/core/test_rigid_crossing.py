"""Rigid-body vehicles in the coupled model (docs/model.md §6): against an independent modal
solution, dt and mesh convergence, the compiled kernel against the numpy path, and braking
load transfer from the pitch dynamics."""

import numpy as np
import pytest

import vbi_env
from vbi_env.core import GRAVITY, build_road, kernels
from vbi_env.core.analytic import modal_crossing_deflection, static_midspan_deflection
from vbi_env.core.plan import build_model
from vbi_env.core.simulator import Simulator

L, E, RHO, A, INERTIA = 22.35, 36e9, 2500.0, 0.723, 0.097  # the simply-supported preset
BEAM = {"preset": "simply-supported", "damping": {"ratio": 0.0}}
SPEED = 20.0

# a two-axle rigid truck, its matrices written out below from Lagrange's equations
M_BODY, J_BODY, CG, H = 16200.0, 16200.0 * 2.0**2, 3.0, 1.4
MA = np.array([700.0, 1100.0])
KS, CS = np.array([4.0e5, 1.0e6]), np.array([2.0e4, 4.0e4])
KT, CT = np.array([1.75e6, 3.5e6]), np.array([1.0e4, 1.0e4])
WHEELBASE = 5.0
TRUCK = {
    "body": {"mass": M_BODY, "pitch_inertia": J_BODY, "cg_position": CG, "cg_height": H},
    "axles": [
        {
            "axle_mass": MA[i],
            "suspension_stiffness": KS[i],
            "suspension_damping": CS[i],
            "tyre_stiffness": KT[i],
            "tyre_damping": CT[i],
        }
        for i in range(2)
    ],
    "axle_spacing": [WHEELBASE],
}


def lagrange_matrices():
    """M, K, C (without the tyres) of DOFs (z, theta, z_1, z_2): suspension i deflects by
    z + d_i theta - z_i, d = (CG, CG - wheelbase) ahead of the centre of gravity."""
    d = np.array([CG, CG - WHEELBASE])
    M = np.diag([M_BODY, J_BODY, *MA])

    def assemble(k):
        return np.array(
            [
                [k.sum(), (k * d).sum(), -k[0], -k[1]],
                [(k * d).sum(), (k * d * d).sum(), -k[0] * d[0], -k[1] * d[1]],
                [-k[0], -k[0] * d[0], k[0], 0.0],
                [-k[1], -k[1] * d[1], 0.0, k[1]],
            ]
        )

    return M, assemble(KS), assemble(CS)


@pytest.mark.slow
def test_two_axle_rigid_truck_daf_against_an_independent_modal_solution():
    res = vbi_env.simulate(BEAM, TRUCK, None, SPEED, record=("deflection",))
    t = res.time
    M, K, C = lagrange_matrices()
    loads = GRAVITY * np.array(
        [M_BODY * (WHEELBASE - CG) / WHEELBASE + MA[0], M_BODY * CG / WHEELBASE + MA[1]]
    )
    offsets = np.array([0.0, WHEELBASE])
    # 4 modes (half the CPU time of 6): the reference moves by 1.2e-5 in the DAF and 1.0e-4
    # of the peak in the history from 6 modes; measured errors of the model against it: 1.7e-4
    # (DAF) and 5.3e-4 (history), asserted 2e-3
    ref = modal_crossing_deflection(
        length=L,
        flexural_rigidity=E * INERTIA,
        mass_per_length=RHO * A,
        n_modes=4,
        mass_matrix=M,
        stiffness_matrix=K,
        damping_matrix=C,
        contact_dof=[2, 3],
        tyre_stiffness=KT,
        tyre_damping=CT,
        axle_offsets=offsets,
        axle_loads=loads,
        speed=SPEED,
        times=t,
    )
    static = static_midspan_deflection(SPEED * t[:, None] - offsets, loads, L, E * INERTIA)
    daf_ref = ref.max() / static.max()
    assert res.max_static_deflection[0, 0] == pytest.approx(static.max(), rel=1e-6)
    assert res.daf[0] == pytest.approx(daf_ref, rel=2e-3)
    assert np.abs(res.deflection[0, :, 0] - ref).max() < 2e-3 * ref.max()


def test_rigid_truck_daf_converges_in_dt_and_mesh():
    def daf(dt, element):
        bridge = {**BEAM, "element_length": element}
        return vbi_env.simulate(bridge, TRUCK, None, SPEED, dt=dt).daf[0]

    base = daf(1e-3, 0.5)
    assert daf(5e-4, 0.5) == pytest.approx(base, rel=1e-3)
    assert daf(2.5e-4, 0.5) == pytest.approx(daf(5e-4, 0.5), rel=3e-4)
    assert daf(1e-3, 0.25) == pytest.approx(base, rel=1e-4)


@pytest.mark.skipif(not kernels.AVAILABLE, reason="numba not installed")
# batch 5: one-lane blocks; 9: one padded block of kernels.LANES lanes (the vector envs' path).
# The dense maps are padded to kernels._dense_width_of(n) slots: 8 of 8 (two axles), 12 of
# 10 and 12 of 12 (three), 16 of 16 (five: the 2 n + 6 bound, below the workspace's 4 n)
@pytest.mark.parametrize(
    ("name", "batch"),
    [
        ("two-axle-truck", 5),
        ("hs20-44", 5),
        ("foton-dumper-rigid", 9),
        ("five-axle-semitrailer", 5),
    ],
)
def test_kernel_matches_numpy_for_rigid_and_articulated_vehicles(name, batch):
    rm = build_road("C")
    out = {}
    for backend in ("numpy", "numba"):
        model = build_model(None, name, {"backend": backend})
        sim = Simulator(model, rm, batch, x_min=-80.0, x_max=200.0, controlled=True)
        assert type(sim.backend).__name__ == (
            "KernelBackend" if backend == "numba" else "NumpyBackend"
        )
        sim.reset(
            [rm.sample(np.random.default_rng(s)) for s in range(batch)],
            -20.0,
            np.linspace(10.0, 20.0, batch),
        )
        accel = np.resize([-2.0, -1.0, 0.0, 0.5, -3.0], batch)
        sim.advance(1500, accel=accel)
        sim.advance(1500, accel=-accel)
        out[backend] = sim
    a, b = out["numpy"], out["numba"]
    for name_ in ("s", "T", "monitored"):
        x, y = getattr(a, name_), getattr(b, name_)
        np.testing.assert_allclose(y, x, rtol=0, atol=1e-10 * np.abs(x).max())
    for name_ in ("dynamic_deflection", "max_body_acceleration", "min_contact_force"):
        x, y = getattr(a.running, name_), getattr(b.running, name_)
        np.testing.assert_allclose(y, x, rtol=1e-10, atol=1e-12)


def test_braking_load_transfer_comes_from_the_pitch_dynamics():
    model = build_model("nguyen-tri-phuong", TRUCK, {"dt": 1e-3})
    sim = Simulator(model, build_road(None), 1, x_min=-500, x_max=10, controlled=True)
    sim.reset([build_road(None).sample(np.random.default_rng(0))], -450.0, 25.0)
    sim.advance(8000, accel=[-1.5])  # the pitch transient decays (zeta ~ 0.15)
    resp = sim.advance(2000, accel=[-1.5], record=frozenset({"contact_force"}))
    assert sim.x[0] < 0  # still on the approach
    comp = resp.contact_force[:, 0].mean(axis=0) - model.static_loads
    m = M_BODY + MA.sum()
    expected = m * 1.5 * H / WHEELBASE  # the front gains what the rear loses
    np.testing.assert_allclose(comp, [expected, -expected], rtol=2e-3)
