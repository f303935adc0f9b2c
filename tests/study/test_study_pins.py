"""Regression pins of the quick study's summary (``vbi-study --preset paper-table3 --quick``).

The values below are that study's ``summary.csv`` (iso convention, 10 m/s, 10 profiles per
level: seeds 0-9) as computed at commit 4e50afc by
``vbi-study --preset paper-table3 --quick --out results/quick`` (equally
``run_study(preset("paper-table3").quick(), figures=False)``). The test recomputes a level's
ten crossings in one batched ``vbi_env.simulate`` call, drawing the profiles as the study
draws them (tests/test_docs_numbers.py does the same for the full 600-crossing preset), and
compares at REPRODUCIBILITY_RTOL: another batch than the study's env rollouts, the same
crossings to rounding (tests/study/test_study_runner.py checks the study's rows against
``simulate``).
"""

from __future__ import annotations

import numpy as np
import pytest

import vbi_env
from vbi_env.core.simulate import REPRODUCIBILITY_RTOL
from vbi_env.study import preset

pytestmark = pytest.mark.pinned  # compares with stored results: the reproducibility policy

#: level G_d (m^3) -> (mean, std (ddof 1), max, min) of 1 + IM in summary.csv
QUICK_SUMMARY = {
    0.0: (1.016151507045965, 0.0, 1.016151507045965, 1.016151507045965),
    512e-6: (1.4070962636983084, 0.1472363756984541, 1.6652225443167776, 1.1407909363249142),
    8192e-6: (2.759845199834435, 0.5697264674010204, 3.7760883564595345, 1.7107758812480987),
}


def test_quick_preset_is_the_pinned_study():
    cfg = preset("paper-table3").quick()
    assert cfg.name == "paper-table3-quick" and cfg.n_crossings == 60
    assert list(cfg.seeds) == list(range(10)) and cfg.speeds == (10.0,)
    assert cfg.conventions == ("iso",)
    assert set(QUICK_SUMMARY) <= set(cfg.levels)


def test_quick_study_summary_is_pinned():
    cfg = preset("paper-table3").quick()
    kwargs = cfg.core_kwargs("iso", cfg.levels[-1], cfg.speeds[0])
    road = kwargs.pop("road")
    levels = [gd for gd in QUICK_SUMMARY if gd > 0]
    profiles = [
        vbi_env.build_road({**road, "gd": gd}).sample(np.random.default_rng(seed))
        for gd in levels
        for seed in cfg.seeds
    ]
    res = vbi_env.simulate(**kwargs, road=road, profiles=profiles, record=())
    n = cfg.profiles
    for i, gd in enumerate(levels):
        daf = res.daf[i * n : (i + 1) * n]
        got = (daf.mean(), daf.std(ddof=1), daf.max(), daf.min())
        np.testing.assert_allclose(got, QUICK_SUMMARY[gd], rtol=REPRODUCIBILITY_RTOL, err_msg=gd)
    # the smooth level: every profile is the same crossing, the paper case's default
    smooth = vbi_env.simulate(**kwargs, road=None, record=())
    assert smooth.daf[0] == pytest.approx(QUICK_SUMMARY[0.0][0], rel=REPRODUCIBILITY_RTOL)
