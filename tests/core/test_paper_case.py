"""The seed paper's bridge and truck: frequencies, smooth-road DAF, initial-state options."""

import numpy as np
import pytest
from beam_reference import PAPER_CHAIN, paper_crossing_peak

import vbi_env
from vbi_env import ConfigError
from vbi_env.core import DtWarning, NonFiniteStateError, build_road
from vbi_env.core.constants import GRAVITY
from vbi_env.core.plan import build_model
from vbi_env.core.reproducibility import printed_matches
from vbi_env.core.simulate import REPRODUCIBILITY_RTOL
from vbi_env.core.simulator import Simulator

pytestmark = pytest.mark.pinned  # compares with stored results: the reproducibility policy


def test_paper_bridge_frequencies():
    """The FE model's first eight frequencies against the exact Euler-Bernoulli ones of the
    same layout (roots of the dynamic-stiffness determinant, tests/core/beam_reference.py):
    4.41091, 4.48731, 17.52319, 17.60279, 39.37498, 39.45753, 69.96390, 70.05283 Hz."""
    exact = PAPER_CHAIN.frequencies(8, 75.0)
    f = vbi_env.build_bridge("nguyen-tri-phuong").natural_frequencies(8)
    # measured: FE (0.5 m Hermite elements) above exact by 1.2e-8 (mode 1) to 3.3e-6 (mode 8)
    np.testing.assert_allclose(f, exact, rtol=1e-5)
    assert np.all(f >= exact * (1 - 1e-12))  # a consistent-mass FE model is stiffer (Rayleigh)


#: The smooth-road DAF of the paper case (docs/validation.md §8: 1.0162; README), computed
#: with the defaults: the regression pin of the published number
PAPER_SMOOTH_DAF = 1.016151507078702


def test_smooth_road_daf_is_quasi_static():
    res = vbi_env.simulate(record=("deflection", "static_deflection"))
    # docs/model.md §5: about 1.02, not the paper's 1.12 (speed parameter ~0.05); deterministic:
    # pinned to REPRODUCIBILITY_RTOL (other BLAS builds may round differently)
    assert res.daf[0] == pytest.approx(PAPER_SMOOTH_DAF, rel=REPRODUCIBILITY_RTOL)
    assert printed_matches("1.0162", res.daf[0])  # as docs/validation.md prints it
    assert res.max_static_deflection[0, 0] == pytest.approx(
        np.abs(res.static_deflection[0, :, 0]).max()
    )
    # R_S at midspan of span 1 against the three-moment solution of the same chain, the truck's
    # static axle loads (m g) scanned over the deck every 1 cm (= the crossing's 10 m/s x 1 ms):
    # 15.15217 mm; measured agreement 2e-11
    loads = np.array([5200 + 260, 8900 + 870, 8900 + 870]) * GRAVITY
    assert res.max_static_deflection[0, 0] == pytest.approx(
        paper_crossing_peak(11.175, loads, np.array([0.0, 3.8, 5.15])), rel=1e-9
    )
    # R_S is the influence line times the static axle loads along the path
    b = vbi_env.build_bridge("nguyen-tri-phuong")
    v = vbi_env.build_vehicle("foton-dumper")
    k = int(np.argmax(res.static_deflection[0, :, 0]))
    x = res.time[k] * 10.0 - v.axle_offsets
    on = (x >= 0) & (x <= b.length)
    assert res.static_deflection[0, k, 0] == pytest.approx(
        b.static_deflection(x[on], v.static_axle_loads[on], 11.175), rel=1e-9
    )


def test_logic_control_initial_state_inflates_daf():
    eq = vbi_env.simulate(record=())
    lc = vbi_env.simulate(initial_state="logic-control", record=("contact_force",))
    assert lc.daf[0] > eq.daf[0] + 0.1
    # docs/validation.md §8 publishes 1.4438: pinned (deterministic, REPRODUCIBILITY_RTOL)
    assert lc.daf[0] == pytest.approx(1.4438405259064022, rel=REPRODUCIBILITY_RTOL)
    # the front axle enters at t = 0 with unstretched springs: no tyre compression yet
    assert abs(lc.contact_force[0, 0, 0]) < 1e-6 * 5460 * GRAVITY


def test_unilateral_contact_never_tensile_and_equals_linear_without_lift_off():
    rough = vbi_env.simulate(road="E", seeds=[0], record=("contact_force",))
    assert rough.lift_off[0] and rough.contact_force.min() < 0
    uni = vbi_env.simulate(road="E", seeds=[0], contact="unilateral", record=("contact_force",))
    assert uni.contact_force.min() == 0.0  # the wheel leaves the road: zero compression
    assert uni.lift_off[0] and uni.min_contact_force.min() == 0.0
    # the wheel is airborne at least where the linear model pulls on the road
    assert np.sum(uni.contact_force == 0.0) >= 1
    with pytest.raises(ConfigError, match=r"unilateral.*newmark"):
        vbi_env.simulate(contact="unilateral", integrator="rk-merson")
    mild = vbi_env.simulate(road="A", seeds=[0], record=())
    mild_u = vbi_env.simulate(road="A", seeds=[0], contact="unilateral", record=())
    assert not mild.lift_off[0]
    assert mild_u.daf[0] == pytest.approx(mild.daf[0], rel=1e-12)


def test_roughness_raises_mean_daf():
    means = [
        vbi_env.simulate(road=r, seeds=range(8), record=()).daf.mean() for r in ("A", "C", "E")
    ]
    assert means[0] < means[1] < means[2]


def test_time_step_checks():
    with pytest.raises(ConfigError, match="dt"):
        vbi_env.simulate(dt=0.05)
    with pytest.raises(ConfigError, match="dt"):
        vbi_env.simulate(dt=-1e-3)
    with pytest.warns(DtWarning, match="wheel passing"):
        vbi_env.simulate(road="C", speed=40.0, dt=2e-3, record=())


@pytest.mark.parametrize(
    "kwargs, match",
    [
        ({"monitor": [50.0]}, "monitor"),
        ({"speed": 0.0}, "speed"),
        ({"seeds": []}, "seeds"),
        ({"seeds": [-1]}, "seeds"),
        ({"integrator": "rk4"}, "integrator"),
        ({"modes": 10_000}, "modes"),
        ({"dtt": 1e-3}, "did you mean 'dt'"),
        ({"record": ("deflections",)}, "record"),
    ],
)
def test_bad_simulate_arguments(kwargs, match):
    with pytest.raises(ValueError, match=match):
        vbi_env.simulate(**kwargs)


def test_non_finite_state_raises_clearly():
    model = build_model()
    road = build_road(None)
    sim = Simulator(model, road, 2, x_min=-10, x_max=60)
    sim.reset([road.sample(np.random.default_rng(i)) for i in range(2)], 0.0, 10.0)
    sim.w_prev[1, 0] = np.nan  # corrupt the carried predictor of crossing 1
    with pytest.raises(NonFiniteStateError, match=r"crossing\(s\) \[1\]"):
        sim.advance(10)
