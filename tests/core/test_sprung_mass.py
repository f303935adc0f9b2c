"""Moving sprung mass on a simply supported beam (Yang & Yau 1997): convergence, integrators."""

import numpy as np
import pytest

import vbi_env
from tests.test_docs_numbers import close
from tests.test_validation_numbers import table, validation
from vbi_env.core.analytic import modal_crossing_deflection, static_midspan_deflection
from vbi_env.core.constants import GRAVITY
from vbi_env.core.reproducibility import REPRODUCIBILITY_RTOL

CASE = {"bridge": "yang-yau-1997", "vehicle": "yang-yau-sprung-mass", "speed": 100 / 3.6}


#: the numpy integrators: these tests are about the physics; the compiled kernel's agreement with
#: them is tests/core/test_kernel.py's (in the kernel variants the envs and the study use)
NUMPY = {"backend": "numpy"}


#: Yang & Yau's beam and sprung mass written out: L (m), EI (N m^2), m (kg/m), M_v (kg),
#: k_v (N/m), v (m/s)
L, EI, MASS, M_V, K_V, V = 25.0, 2.943e10 * 2.9, 2303.0, 5750.0, 1.595e6, 100 / 3.6

#: The independent modal solution (vbi_env/core/analytic.py: exact sine modes, DOP853 at
#: rtol 1e-9, mode-acceleration correction) of the crossing, sampled every 1 ms: peak midspan
#: deflection (m) and DAF. 4 and 8 modes agree to 6e-8 (these are the 8-mode values); it costs
#: 15-60 s, so it is written out here; recompute with ``python tests/core/test_sprung_mass.py``.
REFERENCE_PEAK = 2.2308190744564383e-4
REFERENCE_DAF = 1.03690022454874


def modal_reference_crossing(t, n_modes=8):
    """Midspan deflection (m, downward) at times ``t`` (s) from the independent solution."""
    return modal_crossing_deflection(
        length=L,
        flexural_rigidity=EI,
        mass_per_length=MASS,
        n_modes=n_modes,
        mass_matrix=np.array([[M_V]]),
        stiffness_matrix=np.zeros((1, 1)),
        damping_matrix=np.zeros((1, 1)),
        contact_dof=[0],  # the suspension spring couples the mass to the deck directly
        tyre_stiffness=np.array([K_V]),
        tyre_damping=np.array([0.0]),
        axle_offsets=np.array([0.0]),
        axle_loads=np.array([M_V * GRAVITY]),
        speed=V,
        times=t,
    )


def peak(**kw):
    opts = {"record": (), "monitor": [12.5], **NUMPY}
    opts.update(kw)
    return vbi_env.simulate(**CASE, **opts).max_dynamic_deflection[0, 0]


def test_converged_in_dt():
    for modes in ("auto", None):
        a, b = peak(modes=modes), peak(modes=modes, dt=5e-4)
        assert abs(b / a - 1) < 5e-4, (modes, a, b)


def test_converged_in_mesh():
    fine = {"preset": "yang-yau-1997", "element_length": 0.25}
    a = peak(modes=None)
    b = vbi_env.simulate(
        fine, CASE["vehicle"], None, CASE["speed"], record=(), monitor=[12.5], modes=None, **NUMPY
    ).max_dynamic_deflection[0, 0]
    assert abs(b / a - 1) < 5e-4


@pytest.mark.pinned
def test_static_reference_and_amplification_against_the_independent_modal_solution():
    res = vbi_env.simulate(**CASE, record=("deflection",), monitor=[12.5], **NUMPY)
    static = M_V * GRAVITY * L**3 / (48 * EI)  # P L^3 / 48 EI
    assert res.max_static_deflection[0, 0] == pytest.approx(static, rel=1e-4)
    exact_static = static_midspan_deflection(
        V * res.time[:, None], np.array([M_V * GRAVITY]), L, EI
    ).max()
    assert REFERENCE_PEAK / exact_static == pytest.approx(REFERENCE_DAF, rel=REPRODUCIBILITY_RTOL)
    # measured: Newmark at dt 1 ms is 3.05e-4 above the reference in the peak and the DAF
    # (RK-Merson at rtol 1e-7 gives 0.22308 mm, docs/validation.md §4: the reference to 1e-5)
    assert res.max_dynamic_deflection[0, 0] == pytest.approx(REFERENCE_PEAK, rel=5e-4)
    assert res.daf[0] == pytest.approx(REFERENCE_DAF, rel=5e-4)
    # docs/validation.md §4 publishes the default run's peak as 0.22315 mm: pinned
    assert res.max_dynamic_deflection[0, 0] == pytest.approx(
        2.2315017967205344e-4, rel=REPRODUCIBILITY_RTOL
    )
    rows = {r[0]: r[1] for r in table(validation(), "| run | peak deflection (mm)")}
    assert close(
        rows["default (auto modes, dt 1 ms, 0.5 m)"], res.max_dynamic_deflection[0, 0] * 1e3
    )


@pytest.mark.slow
def test_newmark_and_rk_merson_agree():
    nm = vbi_env.simulate(**CASE, record=("deflection", "contact_force"), monitor=[12.5])
    # rk_rtol 1e-4: RK-Merson's own error (measured against its 1e-7 run: 8.8e-8 of the DAF,
    # the histories' differences from Newmark unchanged to 2e-7) is far below the Newmark
    # differences checked here (3.05e-4), at a fifth of the 1e-7 run's CPU time
    rk = vbi_env.simulate(
        **CASE,
        record=("deflection", "contact_force"),
        monitor=[12.5],
        integrator="rk-merson",
        rk_rtol=1e-4,
    )
    assert rk.max_dynamic_deflection[0, 0] == pytest.approx(
        nm.max_dynamic_deflection[0, 0], rel=1e-3
    )
    assert rk.daf[0] == pytest.approx(nm.daf[0], rel=1e-3)
    # whole histories: Newmark's O(dt^2) period error (~8e-4 at 15 Hz, dt 1 ms) accumulates
    # in the free vibration, hence the looser bound than for the peak (measured 2.45e-3 of the
    # peak deflection; the contact force 2.1e-5 of its peak, asserted 1e-4)
    scale = np.abs(nm.deflection).max()
    assert np.abs(rk.deflection - nm.deflection).max() < 5e-3 * scale
    cf = np.abs(nm.contact_force).max()
    assert np.abs(rk.contact_force - nm.contact_force).max() < 1e-4 * cf


if __name__ == "__main__":  # recompute REFERENCE_PEAK and REFERENCE_DAF
    t = np.arange(0.0, L / V + 5e-4, 1e-3)
    ref = modal_reference_crossing(t)
    print(
        repr(ref.max()),
        repr(ref.max() / static_midspan_deflection(V * t[:, None], [M_V * GRAVITY], L, EI).max()),
    )
