"""``Simulator.advance_piecewise``: a decision interval of several constant-acceleration
segments in one call is, bit for bit, one ``advance`` per segment (kernel and numpy paths)."""

from __future__ import annotations

import numpy as np
import pytest

import vbi_env
from vbi_env.core import NonFiniteStateError, Simulator, build_model, kernels

B = 5
STEPS = [20, 20, 7, 0, 0]  # a sub-interval cut short and two the episode no longer has


def simulator(backend: str, vehicle: str) -> Simulator:
    model = build_model("nguyen-tri-phuong", vehicle, {"backend": backend})
    road = vbi_env.build_road("C")
    sim = Simulator(model, road, B, x_min=-40.0, x_max=120.0, controlled=True, moments=False)
    profiles = [road.sample(np.random.default_rng(i)) for i in range(B)]
    sim.reset(profiles, -30.0, np.linspace(8.0, 16.0, B))
    return sim


def snapshot(sim: Simulator) -> list[np.ndarray]:
    st, run = sim.state, sim.state.running
    arrays = (st.s, st.T, st.w_prev, st.x, st.speed, st.step, st.accel, st.monitored)
    maxima = (run.dynamic_deflection, run.static_deflection, run.min_contact_force)
    return [a.copy() for a in (*arrays, *maxima, run.max_body_acceleration)]


def accelerations(seed: int = 3) -> np.ndarray:
    """Random accelerations; crossing 1 stops inside its first segment and then pulls away
    (the stop rule: the effective acceleration is 0 from the stop on)."""
    acc = np.random.default_rng(seed).uniform(-2.0, 1.0, (B, len(STEPS)))
    acc[1, 0] = -700.0  # 10 m/s stops after 14.3 ms, inside the 20 ms segment
    return acc


@pytest.mark.parametrize("backend", ["numba", "numpy"])
@pytest.mark.parametrize("vehicle", ["foton-dumper-rigid", "foton-dumper"])
@pytest.mark.parametrize("rows", [None, (0, 2, 3)])
def test_piecewise_is_one_advance_per_segment_bit_for_bit(backend, vehicle, rows):
    if backend == "numba" and not kernels.AVAILABLE:
        pytest.skip("numba is not installed")
    rows = None if rows is None else np.array(rows)
    one, many = simulator(backend, vehicle), simulator(backend, vehicle)
    acc = accelerations()
    for _ in range(3):  # three decision intervals, each carrying the last one's state
        resp = one.advance_piecewise(STEPS, acc, rows=rows)
        parts = [many.advance(m, acc[:, k], rows=rows) for k, m in enumerate(STEPS) if m]
        assert np.array_equal(
            resp.max_body_acceleration,
            np.maximum.reduce([p.max_body_acceleration for p in parts]),
        )
        assert np.array_equal(
            resp.min_contact_force, np.minimum.reduce([p.min_contact_force for p in parts])
        )
    for a, b in zip(snapshot(one), snapshot(many), strict=True):
        assert np.array_equal(a, b)


@pytest.mark.skipif(not kernels.AVAILABLE, reason="numba is not installed")
def test_the_kernel_runs_every_segment_in_one_call(monkeypatch):
    sim = simulator("numba", "foton-dumper-rigid")
    calls = []
    real = kernels._lanes
    monkeypatch.setattr(kernels, "_lanes", lambda *a: (calls.append(1), real(*a))[1])
    monkeypatch.setattr(kernels, "THREADS", 1)
    sim.advance_piecewise(STEPS, accelerations())
    assert len(calls) == 1  # five crossings: one run of one-lane blocks, one compiled call
    calls.clear()
    for k, m in enumerate(STEPS[:3]):
        sim.advance(m, accelerations()[:, k])
    assert len(calls) == 3


def test_a_failure_in_a_later_segment_changes_nothing(monkeypatch):
    """The numpy path runs the segments one by one; a blow-up in the second leaves every row
    where the call started, as one advance would."""
    sim = simulator("numpy", "foton-dumper")
    before = snapshot(sim)
    real = sim.backend.advance
    calls = []

    def second_fails(*args, **kwargs):
        calls.append(1)
        if len(calls) == 2:
            raise NonFiniteStateError("non-finite state in crossing(s) [1]", np.array([1]))
        return real(*args, **kwargs)

    monkeypatch.setattr(sim.backend, "advance", second_fails)
    with pytest.raises(NonFiniteStateError):
        sim.advance_piecewise(STEPS, accelerations())
    for a, b in zip(snapshot(sim), before, strict=True):
        assert np.array_equal(a, b)


@pytest.mark.parametrize(
    ("steps", "accel", "match"),
    [
        ([0, 20], np.zeros((B, 2)), "the first must be >= 1"),
        ([20, -1], np.zeros((B, 2)), "none negative"),
        ([20, 20], np.zeros((B, 3)), r"must be \(batch, segments\) = \(5, 2\)"),
        ([20], np.full((B, 1), np.nan), "must be finite"),
    ],
)
def test_bad_segments_are_refused(steps, accel, match):
    sim = simulator("numpy", "foton-dumper")
    with pytest.raises(ValueError, match=match):
        sim.advance_piecewise(steps, accel)


def test_only_a_controlled_simulator_advances_piecewise():
    model = build_model("simply-supported", "foton-dumper", {"backend": "numpy"})
    road = vbi_env.build_road("C")
    sim = Simulator(model, road, 1, x_min=-20.0, x_max=60.0)
    with pytest.raises(ValueError, match="controlled"):
        sim.advance_piecewise([10], np.zeros((1, 1)))
