"""docs/validation.md's tables recomputed where no other test pins them.

tests/test_docs_numbers.py pins the paper bridge's frequency table (§1) and the README's and
docs' Table 3 numbers; tests/core/test_paper_case.py the smooth-road and logic-control DAFs
(§8), tests/core/test_moving_force.py the Fryba table's vbi_env column (§3) and
tests/core/test_sprung_mass.py the Yang & Yau default peak (§4). Here: §1's simply supported
beam against its closed form, §5's default modal reduction, §7's target variances, §8's
literal-damping DAF and §10's rigid-vehicle table, lever-rule loads, two-axle DAF and braking
transfer. A printed value must be the recomputed one rounded as the doc rounds it.
"""

from __future__ import annotations

import numpy as np
import pytest

import vbi_env
from tests.test_docs_numbers import DOCS, close, text
from vbi_env.core.constants import GRAVITY
from vbi_env.core.reproducibility import REPRODUCIBILITY_RTOL, printed_matches

pytestmark = pytest.mark.pinned  # compares with stored results: the reproducibility policy


def validation() -> str:
    return text(DOCS / "validation.md")


def table(doc: str, header: str) -> list[list[str]]:
    """The data rows of the Markdown table whose header line starts with ``header``."""
    lines = doc.splitlines()
    start = next(i for i, line in enumerate(lines) if line.startswith(header))
    rows = []
    for line in lines[start + 2 :]:
        if not line.startswith("|"):
            break
        rows.append([c.strip() for c in line.strip().strip("|").split("|")])
    return rows


def close_sci(doc_value: str, value: float, atol: float = REPRODUCIBILITY_RTOL) -> bool:
    """``doc_value`` (like ``6.8e-05`` or ``+2.63e-08``) is ``value`` as printed, across machines.

    ``value`` is a relative error (a ratio minus one), so what it may move across machines is
    absolute: the ratio's ``REPRODUCIBILITY_RTOL`` unless the caller states a tighter bound.
    """
    return printed_matches(doc_value, value, rtol=0.0, atol=atol)


def test_simply_supported_frequencies_table():
    """§1: f_n = (n pi / L)^2 sqrt(EI / m) / 2 pi, and the FE values printed beside it."""
    L, E, inertia, rho, area = 20.0, 3.0e10, 0.5, 2500.0, 1.0
    bridge = vbi_env.build_bridge(
        {
            "spans": [L],
            "youngs_modulus": E,
            "density": rho,
            "area": area,
            "second_moment": inertia,
            "element_length": 0.5,
            "damping": {"ratio": 0.0},
        }
    )
    rows = table(validation(), "| mode | exact (Hz)")
    assert len(rows) == 5
    n = np.arange(1, 6)
    exact = (n * np.pi / L) ** 2 * np.sqrt(E * inertia / (rho * area)) / (2 * np.pi)
    fe = bridge.natural_frequencies(5)
    # what an FE frequency may move across machines: LAPACK's backward error of the generalized
    # eigenproblem is about eps * lambda_max for every eigenvalue, so eigenvalue i carries a
    # relative error up to eps * lambda_max / lambda_i (its frequency half of it): 7e-9 for
    # mode 1 here (measured between OpenBLAS kernel sets: 1e-10)
    eigenvalues = (2 * np.pi * bridge.natural_frequencies()) ** 2
    bound = np.finfo(float).eps * eigenvalues.max() / eigenvalues[:5]
    for row, fx, ff, tol in zip(rows, exact, fe, bound, strict=True):
        assert close(row[1], fx) and close(row[2], ff), row
        assert close_sci(row[3], ff / fx - 1, atol=tol), row
    # the doc's acceptance: within 0.1 %; measured at most 1.6e-5 (mode 5)
    np.testing.assert_allclose(fe, exact, rtol=5e-5)


def test_default_modal_reduction_rows():
    """§5: the smooth road's 'auto' rows (14 modes, static correction on and off). The smooth
    crossing is the same for every seed, so seed 0 stands for the doc's seeds 0-3 (the class C
    rows need four full-FE crossings, 2.6 s: tests/core/test_solver.py bounds them)."""
    rows = {(r[0], r[1], r[2]): r[3:] for r in table(validation(), "| road | modes (kept)")}
    full = vbi_env.simulate(modes=None, record=())
    for corr in (True, False):
        red = vbi_env.simulate(static_correction=corr, record=())
        assert red.model_info["modes"] == 14 and full.model_info["modes"] == 196
        err = abs(red.daf[0] / full.daf[0] - 1)
        err_m = abs(red.daf_moment[0, 0] / full.daf_moment[0, 0] - 1)
        printed = rows[("smooth", "auto (14)", str(corr))]
        # a ratio of two DAFs, each within REPRODUCIBILITY_RTOL across machines
        tol = 2 * REPRODUCIBILITY_RTOL
        assert close_sci(printed[0], err, tol) and close_sci(printed[1], err_m, tol), (corr, err)


def test_road_target_variances():
    """§7: the target variances, G_d n0^2 (1 / n_lo - 1 / n_hi) to the midpoint rule."""
    rows = table(validation(), "| road | target variance")
    assert [r[0] for r in rows] == [
        "{'class': 'C'}",
        "{'gd': 0.000256, 'convention': 'paper-angular'}",
    ]
    for row, cfg in zip(
        rows, ({"class": "C"}, {"gd": 256e-6, "convention": "paper-angular"}), strict=True
    ):
        assert printed_matches(row[1], vbi_env.build_road(cfg).variance), row
    # class C (G_d = 256e-6 m^3, n0 = 0.1 cycle/m, w = 2) over 0.011-2.83 cycle/m: 2.318e-4
    # exact; the 1000-band midpoint sum is 5.4e-3 below it (tests/core/test_road.py)
    exact = 256e-6 * 0.1**2 * (1 / 0.011 - 1 / 2.83)
    assert float(rows[0][1]) == pytest.approx(exact, rel=6e-3)


def test_literal_damping_daf():
    """§8: the literal reading of Table 2's damping (beta = 0.01 1/s, theta = 0.027 s)."""
    rows = {r[0]: r[1] for r in table(validation(), "| case | 1 + IM |")}
    lit = vbi_env.simulate(
        bridge={
            "preset": "nguyen-tri-phuong",
            "damping": {"mass_coeff": 0.01, "stiffness_coeff": 0.027},
        },
        record=(),
        backend="numpy",
    )
    assert close(rows["literal damping reading (β = 0.01, θ = 0.027 s)"], lit.daf[0])
    assert rows["paper, Table 3 (smooth)"] == "1.1200"


def test_rigid_vehicle_table_and_two_axle_numbers():
    """§10: the library's rigid vehicles, the two-axle truck's lever-rule loads, its DAF on
    the undamped span (dt 1 ms, 0.5 m elements) and its steady braking transfer."""
    doc = validation()
    rows = {r[0]: r[1:] for r in table(doc, "| preset | axle loads")}
    assert set(rows) == {"foton-dumper-rigid", "two-axle-truck", "hs20-44", "five-axle-semitrailer"}
    for name, (loads, freqs, zetas) in rows.items():
        v = vbi_env.build_vehicle(name)
        assert all_printed(loads, v.static_axle_loads / 1000), name
        assert all_printed(freqs, v.natural_frequencies()[:3]), name
        assert all_printed(zetas, v.damping_ratios()[:2]), name
    # two-axle truck: lever rule of the 16.2 t body (6.3 t of it on the front axle) plus the
    # axle masses 0.7 t and 1.1 t
    assert loads_of("two-axle-truck") == pytest.approx(
        [(6300 + 700) * GRAVITY, (9900 + 1100) * GRAVITY], rel=1e-12
    )
    assert rows["two-axle-truck"][0] == "68.7, 107.9"
    # steady braking at 2 m/s^2: m a h / wheelbase = 18 t x 2 x 1.4 / 5 = 10.080 kN
    assert "moves 10.080 kN onto the front axle" in " ".join(doc.split())
    assert pytest.approx(10_080.0) == 18_000 * 2.0 * 1.4 / 5.0
    # the DAF table's first row: dt 1 ms, 0.5 m elements (the modal reference is
    # tests/core/test_rigid_crossing.py's)
    conv = table(doc, "| dt (s) | element (m) | DAF |")
    assert conv[0][:2] == ["0.001", "0.5"]
    beam = {"preset": "simply-supported", "damping": {"ratio": 0.0}}
    daf = vbi_env.simulate(beam, "two-axle-truck", None, 20.0, record=(), backend="numpy").daf[0]
    assert close(conv[0][2], daf)


def all_printed(cell: str, values: np.ndarray) -> bool:
    """A cell like ``"68.7, 107.9"`` prints ``values``, one number each (``printed_matches``)."""
    printed = cell.split(", ")
    return len(printed) == len(values) and all(map(printed_matches, printed, values))


def loads_of(name: str) -> np.ndarray:
    return vbi_env.build_vehicle(name).static_axle_loads
