"""Pulsing does not pay on the v1 ids (issue 14's acceptance, at test size), and does on v0.

``scripts/check_pulsing.py`` measures the acceptance on 20 test seeds (the v1 suite's, 30 000 ...)
with the default configs (docs/model.md §9.1: +0.0005 and -0.0006 on the v1 tasks, +0.84 /
+0.91 on v0). Here the same measurement on 6 of those seeds and a single 22.35 m span: a 2.5 Hz
full-throttle/full-brake square wave against the constant action of the same mean travel time.
Measured: +0.0006 (SpeedControl-v1), +0.0008 (Braking-v1), +1.03 (SpeedControl-v0), +0.85
(Braking-v0); the bound is the issue's 0.03, the
v0 contrast is asserted above 0.3 (so the test fails if the actuator or the pitch dynamics were
bypassed, as v0's quasi-static load transfer is).
"""

from __future__ import annotations

import pytest

from agents import pulsing as pulsing_check

SMALL = {
    "bridge": "simply-supported",
    "approach_length": 5.0,
    "road": {"class": "A", "harmonics": 64},
}
SEEDS = pulsing_check.seeds_of_check(6)  # the v1 suite's test seeds 30 000 ...


@pytest.fixture(scope="module")
def pulsing():
    yield pulsing_check
    pulsing_check.OVERRIDES.clear()  # the module is shared with the session's other tests


def change(module, env_id):
    module.OVERRIDES[env_id] = dict(SMALL)
    daf_wave, travel = module.run(env_id, SEEDS, module.square_wave(0.1))
    u = module.matching_constant(env_id, SEEDS, float(travel.mean()), iterations=10)
    daf_const, travel_const = module.run(env_id, SEEDS, module.constant(u))
    assert travel_const.mean() == pytest.approx(travel.mean(), rel=2e-3)
    return daf_wave.mean() - daf_const.mean()


@pytest.mark.slow
@pytest.mark.parametrize("env_id", ["vbi/SpeedControl-v1", "vbi/Braking-v1"])
def test_pulsing_does_not_pay_on_v1(pulsing, env_id):
    assert abs(change(pulsing, env_id)) <= 0.03


@pytest.mark.slow
@pytest.mark.filterwarnings("ignore:.*is out of date.*:DeprecationWarning")
@pytest.mark.parametrize("env_id", ["vbi/SpeedControl-v0", "vbi/Braking-v0"])
def test_pulsing_pays_on_v0(pulsing, env_id):
    assert change(pulsing, env_id) > 0.3
