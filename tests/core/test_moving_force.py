"""Moving constant force on an undamped simply supported beam (Fryba) - analytic checks.

``vbi_env/data/fryba_moving_force.csv`` is *computed* (the exact 200-mode series of Fryba's
formula, ``vbi_env.core.analytic.modal_series_daf``, rounded to 4 decimals), not transcribed from
a publication: checking the series against it only pins the file. The independent published
checks are the single-mode closed form's values: its maximum, 1.743 at alpha = 0.617 (Fryba,
*Vibration of Solids and Structures under Moving Loads*, 1972, ch. 1: the largest dynamic
coefficient of the first mode while the force is on the beam, relative to the exact static
deflection P L^3 / 48 EI), and sqrt(3) at alpha = 0.5 (relative to the first mode's own static
deflection 2 P L^3 / pi^4 EI).
"""

import numpy as np
import pytest
from scipy.optimize import minimize_scalar

import vbi_env
from tests.test_docs_numbers import close
from tests.test_validation_numbers import table, validation
from vbi_env.core.analytic import (
    FRYBA_BEAM,
    FRYBA_FLEXURAL_RIGIDITY,
    FRYBA_FORCE,
    FRYBA_LENGTH,
    FRYBA_MASS_PER_LENGTH,
    fryba_vehicle,
    modal_series_daf,
    natural_frequency,
)
from vbi_env.core.constants import GRAVITY
from vbi_env.study_data import reference_table

#: Frýba's case (vbi_env/core/analytic.py, shared with scripts/make_validation_docs.py)
BEAM_PROPERTIES = {
    "length": FRYBA_LENGTH,
    "flexural_rigidity": FRYBA_FLEXURAL_RIGIDITY,
    "mass_per_length": FRYBA_MASS_PER_LENGTH,
}
FORCE = fryba_vehicle(GRAVITY)
FIRST_FREQUENCY = natural_frequency(1, **BEAM_PROPERTIES)


def speed_of(alpha: float) -> float:
    """The force's speed (m/s) at speed parameter alpha = v / (2 f_1 L)."""
    return alpha * 2 * FIRST_FREQUENCY * FRYBA_LENGTH


@pytest.mark.pinned
@pytest.mark.parametrize("row", list(reference_table("fryba_moving_force").itertuples()), ids=str)
def test_moving_force_daf_matches_fryba(row):
    alpha, ref = row.alpha, row.daf
    own = modal_series_daf(alpha, **BEAM_PROPERTIES)
    # the committed table is this series rounded to 4 decimals (measured: within 5e-5)
    assert own == pytest.approx(ref, abs=5.1e-5)
    v = speed_of(alpha)
    dt = (FRYBA_LENGTH / v) / 4000
    res = vbi_env.simulate(
        FRYBA_BEAM,
        FORCE,
        None,
        v,
        dt=dt,
        modes=None,
        interaction=False,
        monitor=[FRYBA_LENGTH / 2],
        record=(),
        backend="numpy",  # the physics; the kernel's agreement is tests/core/test_kernel.py's
    )
    static = FRYBA_FORCE * FRYBA_LENGTH**3 / (48 * FRYBA_FLEXURAL_RIGIDITY)
    assert res.max_static_deflection[0, 0] == pytest.approx(static, rel=1e-6)
    # measured (docs/validation.md §3): FE against the series within 3e-5 for every alpha
    assert res.daf[0] == pytest.approx(own, rel=1e-4)
    assert res.daf[0] == pytest.approx(ref, rel=1e-4)
    # docs/validation.md §3 prints this row's series and vbi_env values (5 decimals)
    (printed,) = [r for r in table(validation(), "| α | reference") if float(r[0]) == alpha]
    assert close(printed[2], own) and close(printed[3], res.daf[0]), printed


def single_mode_daf(alpha: float) -> float:
    """Fryba's first-mode closed form: max over the force's passage (s = v t / L in [0, 1]) of
    y(s) = (sin(pi s) - alpha sin(pi s / alpha)) / (1 - alpha^2), the first mode's deflection over
    its own static value 2 P L^3 / (pi^4 EI) (a 4001-point grid, then polished by Brent)."""

    def y(s):
        return (np.sin(np.pi * s) - alpha * np.sin(np.pi * s / alpha)) / (1 - alpha**2)

    grid = np.linspace(0.0, 1.0, 4001)
    k = int(np.argmax(y(grid)))
    lo, hi = grid[max(k - 1, 0)], grid[min(k + 1, grid.size - 1)]
    best = minimize_scalar(
        lambda s: -y(s), bounds=(lo, hi), method="bounded", options={"xatol": 1e-12}
    )
    return float(max(-best.fun, y(grid).max()))


#: the first mode's static midspan deflection over the exact one: (2 / pi^4) / (1 / 48)
FIRST_MODE_SHARE = 96 / np.pi**4


def test_single_mode_maximum_is_frybas_published_1743_near_alpha_062():
    best = minimize_scalar(
        lambda a: -single_mode_daf(a), bounds=(0.5, 0.75), method="bounded", options={"xatol": 1e-8}
    )
    alpha, value = best.x, -best.fun * FIRST_MODE_SHARE
    # Fryba (1972): 1.743 at alpha ~ 0.62; the closed form gives 1.74290 at alpha = 0.6173
    assert value == pytest.approx(1.743, abs=5e-4)
    assert alpha == pytest.approx(0.617, abs=2e-3)
    assert single_mode_daf(0.5) == pytest.approx(np.sqrt(3.0), rel=1e-12)  # 3 sqrt(3) / 4 x 4 / 3


@pytest.mark.parametrize(
    "alpha, expected",
    [(0.5, np.sqrt(3.0) * FIRST_MODE_SHARE), (0.6173, 1.768457 * FIRST_MODE_SHARE)],
    ids=["alpha=0.5", "alpha=0.6173"],
)
def test_one_mode_fe_model_reproduces_the_single_mode_closed_form(alpha, expected):
    """vbi_env with one FE mode and no static correction is Fryba's single-mode problem (the FE
    mode is the sine to 3e-8 in frequency), its DAF relative to the exact FE static deflection."""
    assert single_mode_daf(alpha) * FIRST_MODE_SHARE == pytest.approx(expected, rel=1e-6)
    v = speed_of(alpha)
    res = vbi_env.simulate(
        FRYBA_BEAM,
        FORCE,
        None,
        v,
        dt=(FRYBA_LENGTH / v) / 4000,
        modes=1,
        static_correction=False,
        interaction=False,
        monitor=[FRYBA_LENGTH / 2],
        record=(),
        backend="numpy",
    )
    # measured: 1.8e-7 (alpha 0.5) and 2.1e-7 (0.6173) from the closed form (Newmark, 4000 steps)
    assert res.daf[0] == pytest.approx(expected, rel=2e-6)
