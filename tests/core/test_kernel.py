"""The optional compiled kernel (numba) against the numpy path."""

import itertools
import os
import threading

import numpy as np
import pytest

from vbi_env import presets
from vbi_env.core import build_road, kernels
from vbi_env.core.integrators import NonFiniteStateError
from vbi_env.core.plan import build_model
from vbi_env.core.simulator import Simulator

pytestmark = pytest.mark.skipif(not kernels.AVAILABLE, reason="numba not installed")


def make(
    backend,
    *,
    controlled,
    road="C",
    vehicle=None,
    solver=None,
    direction=1,
    batch=4,
    x=None,
    moments=True,
):
    model = build_model(None, vehicle, {"backend": backend, **(solver or {})})
    rm = build_road(road)
    x_min, x_max = x if x is not None else (-60, 150)
    sim = Simulator(
        model,
        rm,
        batch,
        x_min=x_min,
        x_max=x_max,
        controlled=controlled,
        direction=direction,
        moments=moments,
    )
    profiles = [rm.sample(np.random.default_rng(s)) for s in range(batch)]
    sim.reset(profiles, -8.0, np.linspace(8, 14, batch))
    return sim


def accelerations(batch):
    return np.resize(np.array([-0.8, 0.0, 0.3, 0.6]), batch) * np.linspace(1.0, 1.3, batch)


def summary(sim):
    run_ = sim.running
    return np.concatenate(
        [
            run_.dynamic_deflection.ravel(),
            run_.static_deflection.ravel(),
            run_.dynamic_moment.ravel(),
            run_.static_moment.ravel(),
            run_.max_body_acceleration.ravel(),
            run_.min_contact_force.ravel(),
            sim.s.ravel(),
            sim.T.ravel(),
            sim.w_prev.ravel(),
            sim.monitored.ravel(),
            sim.x,
            sim.speed,
        ]
    )


#: the tests that run a call on two threads: skipped, not silently single-threaded, where the
#: process may use fewer than two CPUs (or VBI_ENV_KERNEL_THREADS=1)
two_threads = pytest.mark.skipif(
    len(os.sched_getaffinity(0)) < 2 or kernels.THREADS < 2,
    reason=f"needs 2 CPUs and kernel threads: {len(os.sched_getaffinity(0))} CPU(s) for this "
    f"process, kernels.THREADS = {kernels.THREADS}",
)


def record_threads(monkeypatch) -> set[int]:
    """The ids of the threads that run kernel blocks from now on (filled as they run)."""
    seen: set[int] = set()
    real = kernels._lanes

    def lanes(*args):
        seen.add(threading.get_ident())
        return real(*args)

    monkeypatch.setattr(kernels, "_lanes", lanes)
    return seen


def run(backend, *, controlled, steps=(50,) * 12, batch=4, **kw):
    sim = make(backend, controlled=controlled, batch=batch, **kw)
    acc = accelerations(batch)
    for k, m in enumerate(steps):
        sim.advance(m, accel=acc * (-1) ** k if controlled else None)
    return summary(sim)


def assert_close(a, b, rtol=1e-10):
    scale = np.maximum(np.abs(a), 1e-12 * np.abs(a).max())
    assert np.all(np.abs(a - b) <= rtol * scale + 1e-12)


_SPRUNG_MASS = presets.vehicle_preset("yang-yau-sprung-mass")["axles"][0]
DEGENERATE_AXLES = {
    "preset": "foton-dumper",
    "axles": [_SPRUNG_MASS, presets.vehicle_preset("foton-dumper")["axles"][1], _SPRUNG_MASS],
}


@pytest.mark.parametrize(
    "kw",
    [
        {"controlled": True},
        {"controlled": False},
        {"controlled": True, "road": None, "direction": -1},
        {"controlled": True, "direction": -1},
        {"controlled": True, "solver": {"interaction": False}},
        {"controlled": True, "solver": {"static_correction": False}},
        {"controlled": True, "solver": {"modes": None}},
        {
            "controlled": False,
            "vehicle": {
                "preset": "foton-dumper",
                "engine": {"amplitude": [2e3, 4e3, 4e3], "frequency": 4.4, "phase": [0, 1, 2]},
            },
        },
        # degenerate axles (a sprung mass on a rigid contact, no axle mass: Yang & Yau's) beside
        # an ordinary one, in the three-axle variant the envs and the study use
        {"controlled": True, "vehicle": DEGENERATE_AXLES},
        {"controlled": True, "steps": (1, 7, 50, 3, 120)},
        # axles beyond the road table: the exact harmonic sum
        {"controlled": True, "x": (-10.0, -5.0)},
    ],
)
def test_kernel_matches_numpy(kw):
    assert_close(run("numpy", **kw), run("numba", **kw))


@two_threads
@pytest.mark.parametrize("batch", [9, 37, 70])
def test_lock_step_blocks_match_numpy(batch, monkeypatch):
    """Padded wide blocks, several of them (shared by two threads) and one-lane remainders."""
    monkeypatch.setattr(kernels, "THREAD_WORK", 0.0)  # two threads however short the call
    kw = {"controlled": True, "batch": batch, "steps": (50, 50, 13, 50)}
    ref = run("numpy", **kw)
    seen = record_threads(monkeypatch)
    assert_close(ref, run("numba", **kw))
    # the blocks were shared by two threads where the plan has work for both (9 crossings are
    # one padded block: one thread)
    mine, theirs = kernels.split(kernels.plan(batch))
    assert len(seen) == (2 if mine and theirs else 1)
    assert batch == 9 or len(seen) == 2


@two_threads
def test_blocks_and_threads_do_not_change_results(monkeypatch):
    """A crossing's arithmetic does not depend on its block, its lane or the thread (one-lane
    blocks are compiled separately: the same to rounding)."""
    monkeypatch.setattr(kernels, "THREAD_WORK", 0.0)  # two threads however short the call
    batch = 70
    sims = [make("numba", controlled=True, batch=batch) for _ in range(3)]
    acc = accelerations(batch)
    real = kernels.newmark_kernel
    real_lanes = kernels._lanes
    threaded: set[int] = set()

    def lanes(*args):
        threaded.add(threading.get_ident())
        return real_lanes(*args)

    for k in range(6):
        a = acc * (-1) ** k
        kernels.newmark_kernel = lambda *args: real(*args, threads=1)
        try:
            sims[0].advance(50, accel=a)
        finally:
            kernels.newmark_kernel = real
        kernels._lanes = lanes
        try:
            sims[1].advance(50, accel=a)
        finally:
            kernels._lanes = real_lanes
        for i in range(batch):  # one crossing at a time: one-lane blocks
            sims[2].advance(50, accel=a, rows=[i])
    assert len(threaded) == 2  # sims[1] ran on two threads, sims[0] on one
    ref = summary(sims[0])
    assert np.array_equal(summary(sims[1]), ref)
    assert_close(summary(sims[2]), ref, rtol=1e-12)


def test_set_threads_limits_later_calls_and_keeps_results(monkeypatch):
    """``kernels.set_threads`` (used by vbi-bench and training, ``--threads``) bounds the
    threads of later calls; the results are bitwise those of the default."""
    monkeypatch.setattr(kernels, "THREAD_WORK", 0.0)  # two threads however short the call
    batch = 64
    sims = [make("numba", controlled=True, batch=batch) for _ in range(2)]
    acc = accelerations(batch)
    default = kernels.THREADS
    seen = []
    real = kernels._lanes
    try:
        kernels.set_threads(1)
        assert kernels.THREADS == 1
        kernels._lanes = lambda *args: (seen.append(threading.get_ident()), real(*args))[1]
        sims[0].advance(50, accel=acc)
    finally:
        kernels._lanes = real
        kernels.set_threads(default)
    assert set(seen) == {threading.get_ident()}  # no second thread took part
    sims[1].advance(50, accel=acc)
    assert np.array_equal(summary(sims[0]), summary(sims[1]))
    with pytest.raises(ValueError, match="must be >= 1"):
        kernels.set_threads(0)


def test_plan_covers_the_batch():
    for batch in [1, 2, kernels.SCALAR_BELOW, kernels.LANES - 1, kernels.LANES, 70, 100]:
        blocks = kernels.plan(batch)
        assert blocks[0][0] == 0 and blocks[-1][1] == batch
        assert all(a[1] == b[0] for a, b in itertools.pairwise(blocks))
        assert all(width in (1, kernels.LANES) for _, _, width in blocks)
        assert all(0 < hi - lo <= width for lo, hi, width in blocks if width > 1)
        rest = [hi - lo for lo, hi, width in blocks if width == 1]
        assert sum(rest) < kernels.SCALAR_BELOW
        # one call per run of equal entries: the compiled loop cuts the same blocks again
        cut = [
            (a, min(a + width, hi), width)
            for lo, hi, width in kernels._joined(blocks)
            for a in range(lo, hi, width)
        ]
        assert cut == [
            (a, min(a + width, hi), width) for lo, hi, width in blocks for a in range(lo, hi, width)
        ]


def test_split_shares_the_work():
    for batch in [3, 37, 64, 70, 100, 300]:
        blocks = kernels.plan(batch)
        mine, theirs = kernels.split(blocks)
        merged = mine + theirs
        assert merged[0][0] == 0 and merged[-1][1] == batch
        assert all(a[1] == b[0] for a, b in itertools.pairwise(merged))


def test_non_finite_state_raises_and_changes_nothing():
    sim = make("numba", controlled=True, batch=3)
    sim.advance(20, accel=np.zeros(3))
    sim.w_prev[1, 0] = np.inf
    before = summary(sim)
    with pytest.raises(NonFiniteStateError) as err:
        sim.advance(20, accel=np.zeros(3))
    assert err.value.crossings.tolist() == [1]
    assert np.array_equal(summary(sim), before, equal_nan=True)
    # the others go on, and exactly as the same rows of an uncorrupted batch do
    x_before = sim.x.copy()
    sim.advance(20, accel=np.zeros(3), rows=[0, 2])
    clean = make("numba", controlled=True, batch=3)
    clean.advance(20, accel=np.zeros(3))
    clean.advance(20, accel=np.zeros(3), rows=[0, 2])
    assert np.all(sim.x[[0, 2]] > x_before[[0, 2]]) and sim.x[1] == x_before[1]
    for got, want in (
        (sim.x, clean.x),
        (sim.speed, clean.speed),
        (sim.w_prev, clean.w_prev),
        (sim.running.dynamic_deflection, clean.running.dynamic_deflection),
    ):
        assert np.array_equal(got[[0, 2]], want[[0, 2]])


@pytest.mark.parametrize("batch", [1, 37])
def test_deflection_only_kernel_matches_the_full_one(batch):
    """``Simulator(moments=False)`` (the envs) runs a kernel without the bending-moment
    outputs: states, forces, deflections and the other maxima are those of the full kernel
    (to rounding: a different compiled function), the moment maxima stay at their reset
    values; the numpy path is unaffected."""
    full = make("numba", controlled=True, batch=batch)
    lean = make("numba", controlled=True, batch=batch, moments=False)  # chosen at construction
    reset_moments = lean.running.dynamic_moment.copy(), lean.running.static_moment.copy()
    acc = accelerations(batch)
    for k, m in enumerate((500, 7, 500, 1200)):  # onto the deck and along it
        for sim in (full, lean):
            sim.advance(m, accel=acc * (-1) ** k)
    nm = full.model.n_monitor
    for name in ("s", "T", "w_prev", "x", "speed"):
        assert_close(getattr(lean, name), getattr(full, name), rtol=1e-12)
    assert_close(lean.monitored[:, :nm], full.monitored[:, :nm], rtol=1e-12)
    for name in ("dynamic_deflection", "static_deflection", "max_body_acceleration"):
        assert_close(getattr(lean.running, name), getattr(full.running, name), rtol=1e-12)
    assert_close(lean.running.min_contact_force, full.running.min_contact_force, rtol=1e-12)
    assert np.array_equal(lean.running.dynamic_moment, reset_moments[0])
    assert np.array_equal(lean.running.static_moment, reset_moments[1])
    assert full.running.dynamic_moment.max() > 0  # the full kernel did track them
