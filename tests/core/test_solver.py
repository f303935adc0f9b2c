"""The batched modal solver against an independent dense solver, batching and chunking."""

import numpy as np
import pytest

import vbi_env
from vbi_env.core import NonFiniteStateError, build_bridge, build_road, build_vehicle
from vbi_env.core.plan import build_model
from vbi_env.core.reference import reference_crossing
from vbi_env.core.simulator import Simulator

SMALL = {
    "spans": [20.0],
    "youngs_modulus": 3.0e10,
    "density": 2500.0,
    "area": 1.0,
    "second_moment": 0.5,
    "element_length": 1.0,
    "damping": {"ratio": 0.02, "modes": [1, 2]},
}


@pytest.mark.parametrize("interaction", [True, False])
def test_full_model_equals_dense_reference(interaction):
    bridge, vehicle = build_bridge(SMALL), build_vehicle("foton-dumper")
    road = build_road({"class": "C", "harmonics": 200})
    profile = road.sample(np.random.default_rng(5))
    mon = [10.0, 5.0]
    # dt 2 ms (the dense solve's cost halved): the same scheme on both sides, agreeing to
    # 3.6e-10 (deflection), 7.5e-9 (contact force) and 1.8e-10 (DAF) as at 1 ms
    dt = 2e-3
    ref = reference_crossing(
        bridge,
        vehicle,
        profile,
        15.0,
        dt=dt,
        monitor=mon,
        interaction=interaction,
        approach_length=2.0,
    )
    res = vbi_env.simulate(
        SMALL,
        "foton-dumper",
        road.config,
        15.0,
        profiles=[profile],
        monitor=mon,
        modes=None,
        approach_length=2.0,
        interaction=interaction,
        dt=dt,
        record=("deflection", "contact_force", "static_deflection"),
    )
    assert res.deflection.shape[1] == len(ref.time)
    # agreement to rounding and the road table's interpolation (~1e-8)
    scale = np.abs(ref.deflection).max()
    assert np.abs(res.deflection[0] - ref.deflection).max() < 1e-7 * scale
    cf = np.abs(ref.contact_force).max()
    assert np.abs(res.contact_force[0] - ref.contact_force).max() < 1e-6 * cf
    np.testing.assert_allclose(res.static_deflection[0], ref.static_deflection, atol=1e-12)
    assert res.daf[0] == pytest.approx(ref.daf, rel=1e-7)


def test_batch_equals_one_at_a_time():
    seeds = [3, 11, 12, 40]
    batch = vbi_env.simulate(road="C", seeds=seeds, record=("deflection", "contact_force"))
    for i, s in enumerate(seeds):
        one = vbi_env.simulate(road="C", seeds=s, record=("deflection", "contact_force"))
        assert one.daf[0] == pytest.approx(batch.daf[i], rel=1e-10)
        np.testing.assert_allclose(
            one.deflection[0],
            batch.deflection[i],
            rtol=0,
            atol=1e-10 * np.abs(one.deflection).max(),
        )
        cf = np.abs(one.contact_force).max()
        np.testing.assert_allclose(
            one.contact_force[0], batch.contact_force[i], rtol=0, atol=1e-10 * cf
        )


def test_results_do_not_depend_on_chunking():
    # dt 2 ms (2 563 steps, 18 per period of the fastest road excitation): half the one-step
    # chunks' Python calls of the default dt, the same claim; 2 000 = one long chunk and a
    # short remainder
    case = {"road": "C", "seeds": [0, 1], "record": ("deflection",), "dt": 2e-3}
    a = vbi_env.simulate(**case, chunk_steps=256)
    for c in (1, 37, 2000):
        b = vbi_env.simulate(**case, chunk_steps=c)
        assert np.array_equal(a.daf, b.daf)
        assert np.array_equal(a.deflection, b.deflection)


@pytest.mark.parametrize("road", [None, "C"])
def test_default_modal_reduction_matches_full_model(road):
    seeds = [0, 1, 2]
    full = vbi_env.simulate(road=road, seeds=seeds, modes=None, record=())
    red = vbi_env.simulate(road=road, seeds=seeds, record=())
    assert red.model_info["modes"] < full.model_info["modes"]
    # measured (seeds 0-2, docs/validation.md §5): DAF 6.8e-5 (smooth) and 5.2e-5 (class C);
    # moment DAF 2.8e-5 and 3.2e-4; bounds with a margin of about 3
    np.testing.assert_allclose(red.daf, full.daf, rtol=2e-4)
    np.testing.assert_allclose(red.daf_moment[:, 0], full.daf_moment[:, 0], rtol=1e-3)


def test_static_correction_recovers_truncated_modes():
    case = {
        "bridge": "yang-yau-1997",
        "vehicle": "yang-yau-sprung-mass",
        "speed": 27.0,
        "record": (),
        "backend": "numpy",  # the physics (the kernel's agreement: tests/core/test_kernel.py)
    }
    full = vbi_env.simulate(**case, modes=None).max_dynamic_deflection[0, 0]
    one = vbi_env.simulate(**case, modes=1).max_dynamic_deflection[0, 0]
    raw = vbi_env.simulate(**case, modes=1, static_correction=False).max_dynamic_deflection[0, 0]
    assert abs(one / full - 1) < 1e-3
    assert abs(raw / full - 1) > 3 * abs(one / full - 1)


def test_reverse_crossing_equals_forward_crossing_of_mirrored_bridge():
    sec = {"youngs_modulus": 3e10, "density": 2500.0, "area": 1.0, "second_moment": 0.6}
    bridge = {"spans": [20.0, 30.0], **sec, "element_length": 0.5, "damping": {"ratio": 0.02}}
    mirror = {
        "segments": [{"length": 30.0, **sec}, {"length": 20.0, **sec}],
        "supports": [0.0, 30.0, 50.0],
        "element_length": 0.5,
        "damping": {"ratio": 0.02},
    }
    rec = ("deflection", "bending_moment", "contact_force")
    fwd = vbi_env.simulate(mirror, road="C", seeds=[1], monitor=[15.0, 40.0], record=rec)
    rev = vbi_env.simulate(
        bridge, road="C", seeds=[1], monitor=[35.0, 10.0], direction=-1, record=rec
    )
    for name in rec:
        a, b = getattr(fwd, name), getattr(rev, name)
        assert np.abs(a - b).max() < 1e-7 * np.abs(a).max(), name
    assert rev.daf[0] == pytest.approx(fwd.daf[0], rel=1e-7)


@pytest.mark.parametrize("backend", ["numpy", "auto"])
def test_advancing_a_subset_of_rows_equals_advancing_them_alone(backend):
    road = build_road("C")
    model = build_model(solver={"backend": backend})
    acc = np.array([0.3, -0.2, 0.1, 0.0])

    def fresh():
        sim = Simulator(model, road, 4, x_min=-60, x_max=200, controlled=True)
        sim.reset([road.sample(np.random.default_rng(s)) for s in range(4)], -30.0, [8, 9, 10, 11])
        return sim

    a = fresh()
    a.advance(50, accel=acc)
    resp = a.advance(20, accel=acc, rows=[3, 1])
    assert resp.max_deflection.shape[0] == 2
    for r in range(4):
        b = fresh()
        b.advance(50, accel=acc)
        if r in (1, 3):
            b.advance(20, accel=acc)
        assert a.step[r] == b.step[r]
        np.testing.assert_allclose(a.s[r], b.s[r], rtol=1e-12, atol=1e-15)
        np.testing.assert_allclose(a.monitored[r], b.monitored[r], rtol=1e-12, atol=1e-15)
        np.testing.assert_array_equal(
            a.running.dynamic_deflection[r], b.running.dynamic_deflection[r]
        )
    with pytest.raises(ValueError, match="rows"):
        a.advance(5, accel=acc, rows=[4])


def test_non_finite_error_names_the_crossings():
    road = build_road(None)
    for backend in ("numpy", "auto"):
        sim = Simulator(build_model(solver={"backend": backend}), road, 3, x_min=-10, x_max=60)
        sim.reset([road.sample(np.random.default_rng(i)) for i in range(3)], 0.0, 10.0)
        sim.w_prev[2, 0] = np.inf
        with pytest.raises(NonFiniteStateError) as info:
            sim.advance(5)
        assert info.value.crossings.tolist() == [2]
        with pytest.raises(NonFiniteStateError) as info:
            sim.advance(5, rows=[0, 2])
        assert info.value.crossings.tolist() == [2]


def test_reference_crossing_bounds_blas_threads():
    """reference_crossing runs its dense solves under one BLAS thread by default, as simulate."""
    from threadpoolctl import threadpool_info, threadpool_limits

    bridge, vehicle = build_bridge(SMALL), build_vehicle("foton-dumper")
    profile = build_road({"class": "C", "harmonics": 20}).sample(np.random.default_rng(1))
    seen: list[int] = []

    class Spy:
        """A profile that records the BLAS thread counts in force while it is evaluated."""

        def elevation(self, x):
            seen.extend(i["num_threads"] for i in threadpool_info() if i["user_api"] == "blas")
            return profile.elevation(x)

        def slope(self, x):
            return profile.slope(x)

    with threadpool_limits(limits=2, user_api="blas"):
        reference_crossing(bridge, vehicle, Spy(), 15.0, n_steps=3)
        assert seen and set(seen) == {1}
        seen.clear()
        reference_crossing(bridge, vehicle, Spy(), 15.0, n_steps=3, blas_threads=None)
    assert 2 in seen  # None leaves the caller's setting
