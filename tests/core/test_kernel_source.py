"""The kernel's Python source, run as plain Python, against the compiled kernel and numpy.

``kernels._lanes`` and the passes it calls are numba functions; their Python source is what
``NUMBA_DISABLE_JIT=1`` runs and what a coverage tracer can see. Here every compiled
function of :mod:`vbi_env.core.kernel_numerics` is rebuilt from its own code object as a plain
Python function (exactly the function ``NUMBA_DISABLE_JIT=1`` leaves in place of the
dispatcher), and the simulator's calls of ``_lanes`` go to it: the crossings then run
through the source line by line (covered), and their results are compared with the
compiled kernel's and the numpy path's.

The cases are tiny (interpreted, a step of a 32-lane block costs ~20 ms) but together take
every pass of the kernel: one-lane and 32-lane blocks, independent, degenerate and rigid-body
vehicles, smooth and rough roads and axles beyond the road table, interaction and the static
correction on and off, moments on and off, engine forces, constant speed and braking to a
stop, both directions, leaving the deck, and a call shared by two threads. With
tests/core/test_kernel.py (the drivers) they cover 99.4 % of the kernel modules' lines; not
taken: the clamp of a road cell at the table's last node (one exact position), the reverse
direction's guard for a path position past the deck whose mirror rounds onto it (float
subtraction never gives it), the pool's reset in a forked child, ``split`` of an empty
plan and the fallback decorator without numba. The module also runs under
``NUMBA_DISABLE_JIT=1`` (the kernel is then plain Python already; the comparison with the
compiled kernel is skipped).
"""

import threading
import types

import numpy as np
import pytest

from vbi_env import presets
from vbi_env.core import build_road, kernel_numerics, kernels
from vbi_env.core.plan import build_model
from vbi_env.core.simulator import Simulator

pytestmark = pytest.mark.skipif(not kernels.AVAILABLE, reason="numba not installed")

#: whether ``_lanes`` is a compiled dispatcher (False under NUMBA_DISABLE_JIT=1)
COMPILED = hasattr(kernels._lanes, "py_func")


def interpreted_source() -> dict:
    """The names of :mod:`kernel_numerics`, each compiled function as plain Python of its source."""
    names = dict(vars(kernel_numerics))
    for name, obj in vars(kernel_numerics).items():
        fn = getattr(obj, "py_func", None)
        if fn is not None and fn.__module__ == kernel_numerics.__name__:
            names[name] = types.FunctionType(fn.__code__, names, fn.__name__, fn.__defaults__)
    return names


def summary(sim) -> dict[str, np.ndarray]:
    """The states, forces and running maxima of a simulator (the moments: if tracked)."""
    run_ = sim.running
    nm = sim.model.n_monitor
    out = {
        name: getattr(run_, name)
        for name in (
            "dynamic_deflection",
            "static_deflection",
            "max_body_acceleration",
            "min_contact_force",
        )
    }
    if sim.moments:
        out["dynamic_moment"], out["static_moment"] = run_.dynamic_moment, run_.static_moment
    out["monitored"] = sim.monitored if sim.moments else sim.monitored[:, :nm]
    for name in ("s", "T", "w_prev", "x", "speed"):
        out[name] = getattr(sim, name)
    return {name: np.array(a, dtype=float) for name, a in out.items()}


def error(a: dict, b: dict) -> float:
    """The largest difference of a quantity of ``b`` from ``a``, relative to max |a| of it."""
    assert a.keys() == b.keys()
    return max(np.abs(a[k] - b[k]).max() / max(np.abs(a[k]).max(), 1e-300) for k in a)


def crossing(
    backend,
    *,
    batch,
    steps,
    controlled=True,
    road="C",
    vehicle=None,
    solver=None,
    direction=1,
    moments=True,
    x0=-0.4,
    x=(-30.0, 60.0),
):
    """Run ``batch`` crossings for the chunks ``steps``; their states and maxima, flat.

    The front axle starts ``x0`` (m) before the deck (the default bridge's, 2 x 22.35 m
    spans); crossing 0 starts at 0.06 m/s and brakes at 0.8 m/s^2, stopping after 75 steps
    of 1 ms; the others run at 8-14 m/s, accelerating, coasting or braking.
    """
    model = build_model(None, vehicle, {"backend": backend, **(solver or {})})
    rm = build_road(road)
    sim = Simulator(
        model,
        rm,
        batch,
        x_min=x[0],
        x_max=x[1],
        controlled=controlled,
        direction=direction,
        moments=moments,
    )
    assert type(sim.backend).__name__ == ("KernelBackend" if backend == "numba" else "NumpyBackend")
    speed = np.linspace(8.0, 14.0, batch)
    speed[0] = 0.06
    sim.reset([rm.sample(np.random.default_rng(s)) for s in range(batch)], x0, speed)
    acc = np.resize([-0.8, 0.0, 0.3, -0.6], batch)
    for m in steps:
        sim.advance(m, accel=acc if controlled else None)
    return summary(sim)


SPRUNG_MASS = presets.vehicle_preset("yang-yau-sprung-mass")["axles"][0]

#: two chunks: a short one and one long enough for crossing 0 to stop and the others to
#: carry the front axle over a few elements (0.5 m) and road-table cells
STEPS = (3, 80)

CASES = {
    "one-lane, rough road, braking to a stop": {"batch": 2},
    # the crossings' front axles enter the deck at different steps (one lane moves, the
    # others keep their element)
    "32-lane block (9 crossings, padded)": {"batch": 9, "steps": (2, 60)},
    "smooth road, reverse direction": {"batch": 2, "road": None, "direction": -1},
    "no interaction": {"batch": 2, "solver": {"interaction": False}},
    "no static correction": {"batch": 2, "solver": {"static_correction": False}},
    "deflections only (moments off)": {"batch": 2, "moments": False},
    "constant speed, engine forces": {
        "batch": 2,
        "controlled": False,
        "vehicle": {
            "preset": "foton-dumper",
            "engine": {"amplitude": [2e3, 4e3, 4e3], "frequency": 4.4, "phase": [0, 1, 2]},
        },
    },
    "rigid-body vehicle": {"batch": 2, "vehicle": "two-axle-truck"},
    "articulated rigid-body vehicle": {"batch": 2, "vehicle": "hs20-44"},
    # a sprung mass on a rigid contact (no axle mass: Yang & Yau's) beside an ordinary axle
    "degenerate axles": {
        "batch": 2,
        "vehicle": {
            "preset": "foton-dumper",
            "axles": [SPRUNG_MASS, presets.vehicle_preset("foton-dumper")["axles"][1], SPRUNG_MASS],
        },
    },
    # the front axle leaves the deck (46.1 m long) and runs off the road table's end
    "leaving the deck": {"batch": 2, "x0": 45.9, "x": (-30.0, 46.5)},
    "axles beyond the road table": {"batch": 2, "x": (-10.0, -5.0)},
}


@pytest.fixture
def interpreted(monkeypatch):
    """Route the simulator's kernel calls to the interpreted source; count the threads."""
    lanes = interpreted_source()["_lanes"]
    seen: set[int] = set()

    def run(*args):
        seen.add(threading.get_ident())
        return lanes(*args)

    monkeypatch.setattr(kernels, "_lanes", run)
    return seen


@pytest.mark.parametrize("name", list(CASES))
def test_interpreted_source_equals_the_compiled_kernel_and_numpy(name, interpreted, monkeypatch):
    """Measured (the largest difference of a quantity over its largest magnitude, over all
    cases): source vs numpy 1.6e-14, source vs compiled 1.6e-14 (not bitwise: the compiled
    kernel contracts and reassociates, fastmath); asserted 1e-12."""
    kw = {"steps": STEPS, **CASES[name]}
    source = crossing("numba", **kw)
    assert interpreted  # the interpreted source ran
    numpy_path = crossing("numpy", **kw)
    assert error(numpy_path, source) <= 1e-12
    if COMPILED:
        monkeypatch.undo()
        assert error(crossing("numba", **kw), source) <= 1e-12


def test_a_call_shared_by_two_threads_equals_one_thread(interpreted, monkeypatch):
    """Three one-lane crossings, split between two threads (:func:`kernels.split`), give
    bitwise the results of one thread: each crossing's arithmetic is its own."""
    kw = {"batch": 3, "steps": (40,)}
    monkeypatch.setattr(kernels, "THREADS", 1)
    one = crossing("numba", **kw)
    assert len(interpreted) == 1
    monkeypatch.setattr(kernels, "THREADS", 2)
    monkeypatch.setattr(kernels, "THREAD_WORK", 0.0)  # two threads however short the call
    mine, theirs = kernels.split(kernels.plan(3))
    assert mine and theirs
    two = crossing("numba", **kw)
    assert all(np.array_equal(two[k], one[k]) for k in one)
    assert len(interpreted) == 2


def test_deck_coordinate_is_the_models_in_both_directions():
    """``_deck_x`` against ``CoupledModel.deck_position`` (numpy) bit for bit, at the
    rounding edges: in reverse, a path position just off either end stays off the deck."""
    deck_x = interpreted_source()["_deck_x"]
    model = build_model(None, None, {})
    L = model.bridge.length
    paths = np.array([-3.0, -1e-300, -2e-16, 0.0, 7.3, L - 1e-14, L, L + 1e-14, L + 4.0])
    for direction in (1, -1):
        want = model.deck_position(paths, direction)
        got = [deck_x(p, direction, L, np.nextafter(L, np.inf)) for p in paths]
        assert np.array_equal(got, want)
    # the reverse edge cases are there: off the deck though L - p rounds onto it
    assert L - (-2e-16) == L and model.deck_position(np.array([-2e-16]), -1)[0] > L
    assert model.deck_position(np.array([L + 1e-14]), -1)[0] < 0.0
