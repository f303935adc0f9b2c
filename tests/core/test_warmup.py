"""The kernel warm-up and the compile notice (vbi_env.core.warmup, kernels._first_use)."""

from __future__ import annotations

import logging
import threading

import pytest

from vbi_env import presets
from vbi_env.core import kernels
from vbi_env.core.simulate import simulate
from vbi_env.core.warmup import KernelVariant, kernel_variants, warm_up
from vbi_env.warmup import main


def _axles(name: str) -> int:
    """The axle count of a library vehicle, read from its preset table (all its axles,
    tractor and trailer, are in ``axles``)."""
    return len(presets.vehicle_preset(name)["axles"])


def test_variants_are_lanes_times_distinct_axle_counts():
    names = ["foton-dumper", "foton-dumper-rigid", "two-axle-truck"]
    got = kernel_variants(names)
    counts = sorted({_axles(n) for n in names})
    assert [(v.lanes, v.n_axles) for v in got] == [
        (lanes, n) for n in counts for lanes in (1, kernels.LANES)
    ]
    # the first vehicle of each axle count stands for it
    assert {v.n_axles: v.vehicle for v in got} == {2: "two-axle-truck", 3: "foton-dumper"}


def test_the_default_trucks_by_default_every_library_vehicle_on_request():
    got = kernel_variants()
    assert {v.n_axles for v in got} == {_axles(presets.DEFAULT_VEHICLE)} == {3}
    assert {v.lanes for v in got} == {1, kernels.LANES}
    every = kernel_variants(presets.VEHICLE_PRESETS)
    assert {v.n_axles for v in every} == {_axles(n) for n in presets.VEHICLE_PRESETS}
    assert all(isinstance(v, KernelVariant) for v in every)


def test_lanes_restrict_the_block_widths_and_another_width_is_refused():
    names = ["foton-dumper", "five-axle-semitrailer"]
    got = kernel_variants(names, lanes=[1])
    assert [(v.lanes, v.n_axles) for v in got] == [(1, _axles(n)) for n in names]
    wide = kernel_variants(["two-axle-truck"], lanes=[kernels.LANES, kernels.LANES])
    assert [(v.lanes, v.n_axles) for v in wide] == [(kernels.LANES, 2)]
    with pytest.raises(ValueError, match=rf"lanes = 3 is not allowed: .*\[1, {kernels.LANES}\]"):
        kernel_variants(lanes=[3])
    with pytest.raises(ValueError, match=r"lanes = 0 is not allowed"):
        warm_up(lanes=[0])  # refused before anything runs, with or without numba


@pytest.mark.skipif(not kernels.AVAILABLE, reason="numba is not installed")
def test_cli_lanes_warms_only_that_width(capsys, caplog):
    caplog.set_level(logging.INFO, logger="vbi_env.core.warmup")
    assert main(["--vehicle", "foton-dumper", "--lanes", "1"]) == 0
    logged = " ".join(r.getMessage() for r in caplog.records)
    assert "1 lane(s) x 3 axle(s)" in logged
    assert f"{kernels.LANES} lane(s)" not in logged
    assert "1 kernel variant(s) ready" in capsys.readouterr().out


@pytest.mark.skipif(not kernels.AVAILABLE, reason="numba is not installed")
def test_warm_up_runs_each_variant_once_and_marks_it_used():
    done = warm_up(["foton-dumper-rigid"])
    assert [(v.lanes, v.n_axles) for v, _ in done] == [(1, 3), (kernels.LANES, 3)]
    assert all(seconds > 0.0 for _, seconds in done)
    assert {(1, 3), (kernels.LANES, 3)} <= kernels._USED


@pytest.mark.skipif(not kernels.AVAILABLE, reason="numba is not installed")
def test_cli_logs_each_variant_and_prints_the_total(capsys, caplog):
    caplog.set_level(logging.INFO, logger="vbi_env.core.warmup")
    assert main(["--vehicle", "foton-dumper"]) == 0
    logged = " ".join(r.getMessage() for r in caplog.records)
    assert "1 lane(s) x 3 axle(s)" in logged
    assert f"{kernels.LANES} lane(s) x 3 axle(s)" in logged
    assert "2 kernel variant(s) ready" in capsys.readouterr().out


def test_a_slow_first_call_logs_one_line_a_fast_one_none(monkeypatch, caplog):
    """No wall-clock race: the "compiling" call waits until the notice has been logged (a
    first call still running when the notice fires), the fast one returns long before its
    notice is due (COMPILE_NOTICE_AFTER = 1 h)."""
    monkeypatch.setattr(kernels, "_USED", set())
    caplog.set_level(logging.INFO, logger="vbi_env.core.kernels")
    logged = threading.Event()

    class Signal(logging.Handler):
        def emit(self, record):
            if "compiling" in record.getMessage():
                logged.set()

    handler = Signal()
    kernels.log.addHandler(handler)
    try:
        monkeypatch.setattr(kernels, "COMPILE_NOTICE_AFTER", 0.0)

        def compiling():  # still running when the notice fires (30 s: a guard, not a limit)
            assert logged.wait(timeout=30.0), "the compile notice never came"

        kernels._first_use(7, 11, compiling)  # a "compiling" first call
        logged.clear()
        kernels._first_use(7, 11, lambda: None)  # the same variant again: no timer at all
        monkeypatch.setattr(kernels, "COMPILE_NOTICE_AFTER", 3600.0)
        kernels._first_use(5, 11, lambda: None)  # a first call that returns at once: silent
    finally:
        kernels.log.removeHandler(handler)
    notices = [r for r in caplog.records if "compiling" in r.getMessage()]
    assert len(notices) == 1
    assert "7 lane(s) x 11 axle(s)" in notices[0].getMessage()
    assert "once per variant" in notices[0].getMessage()
    assert {(7, 11), (5, 11)} == kernels._USED


@pytest.mark.skipif(not kernels.AVAILABLE, reason="numba is not installed")
def test_the_warm_up_compiles_the_variants_the_envs_and_the_study_use():
    """An env's and a study's kernel calls reuse the warm-up's variants (no new
    specialisation from another array flag, monitor count or vehicle kind)."""
    gym = pytest.importorskip("gymnasium")  # importing vbi_env registered the ids
    warm_up(["foton-dumper"])
    before = set(kernels._lanes.signatures)
    for env_id, kwargs in [("vbi/Crossing-v0", {}), ("vbi/SpeedControl-v1", {})]:
        env = gym.make(env_id, **kwargs)
        env.reset(seed=0)
        env.step(env.action_space.sample())
        env.close()
        venv = gym.make_vec(env_id, 8, vectorization_mode="vector_entry_point", **kwargs)
        venv.reset(seed=0)
        venv.step(venv.action_space.sample())
        venv.close()
    simulate(road="C", speed=15.0, seeds=range(3), record=(), monitor=[5.0, 11.0, 30.0])
    assert set(kernels._lanes.signatures) == before
