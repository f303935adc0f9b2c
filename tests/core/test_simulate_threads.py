"""``simulate`` bounds the BLAS threads (threadpoolctl) during the whole call, model included."""

from __future__ import annotations

import importlib
import json
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from threadpoolctl import threadpool_info, threadpool_limits

import vbi_env
from vbi_env.core.simulator import Simulator

# the module (the package's attribute of that name is the function)
simulate_module = importlib.import_module("vbi_env.core.simulate")

REPO = Path(__file__).resolve().parents[2]
FAST = {"bridge": "simply-supported", "road": {"harmonics": 16}, "dt": 0.002, "seeds": [1, 2]}


def _blas_threads() -> list[int]:
    """Threads each loaded BLAS library would use now."""
    return [lib["num_threads"] for lib in threadpool_info() if lib["user_api"] == "blas"]


@pytest.fixture
def seen(monkeypatch):
    """The BLAS thread counts read inside the model build and inside each chunk's advance."""
    out: dict[str, list[list[int]]] = {"build": [], "advance": []}
    build, advance = simulate_module.build_model, Simulator.advance

    def spy_build(*args, **kwargs):
        out["build"].append(_blas_threads())
        return build(*args, **kwargs)

    def spy_advance(self, *args, **kwargs):
        out["advance"].append(_blas_threads())
        return advance(self, *args, **kwargs)

    monkeypatch.setattr(simulate_module, "build_model", spy_build)
    monkeypatch.setattr(Simulator, "advance", spy_advance)
    return out


def test_one_blas_thread_by_default_and_restored_after(seen):
    with threadpool_limits(limits=2, user_api="blas"):
        before = _blas_threads()
        vbi_env.simulate(**FAST, record=("deflection",))
        assert _blas_threads() == before  # the caller's setting is back
    assert seen["build"] == [[1] * len(before)]
    assert seen["advance"] and all(t == [1] * len(before) for t in seen["advance"])


def test_blas_threads_argument(seen):
    with threadpool_limits(limits=2, user_api="blas"):
        vbi_env.simulate(**FAST, record=(), blas_threads=2)
        inside_two = seen["advance"][-1]
        vbi_env.simulate(**FAST, record=(), blas_threads=None)  # the libraries' own setting
        left_alone = seen["advance"][-1]
        outside = _blas_threads()
    assert inside_two == [2] * len(outside)
    assert left_alone == outside


@pytest.mark.parametrize("bad", [0, -1, 1.5, "1", True])
def test_bad_blas_threads_is_refused_naming_the_key(bad):
    with pytest.raises(vbi_env.ConfigError, match="blas_threads"):
        vbi_env.simulate(**FAST, blas_threads=bad)


_CHILD = """
import json, sys
import vbi_env
res = vbi_env.simulate(road="C", seeds=range(20), record=())
print(json.dumps([float(d).hex() for d in res.daf]))
"""


def _daf_in_child(blas_env: str) -> list[str]:
    env = {
        **os.environ,
        "OPENBLAS_NUM_THREADS": blas_env,
        "OMP_NUM_THREADS": blas_env,
        "MKL_NUM_THREADS": blas_env,
        "PYTHONPATH": str(REPO) + os.pathsep + os.environ.get("PYTHONPATH", ""),
    }
    run = subprocess.run(
        [sys.executable, "-c", _CHILD], env=env, capture_output=True, text=True, check=True
    )
    return json.loads(run.stdout.strip().splitlines()[-1])


def test_results_do_not_depend_on_the_blas_threads_at_start_up():
    """The paper's case (its generalized eigenproblem is thread-sensitive), 20 crossings on
    the GEMM path: bit for bit the same under 1 and 2 BLAS threads at start-up."""
    one, two = _daf_in_child("1"), _daf_in_child("2")
    assert one == two
    assert np.isfinite([float.fromhex(d) for d in one]).all()


def test_a_model_is_the_same_whatever_blas_setting_builds_it():
    """build_model (and the bridge's eigenproblem) run under one BLAS thread, so the cached
    model an env (which leaves the BLAS setting alone) and simulate share is the same bit for
    bit whichever caller builds it first (the v1 golden rollouts failed after a simulate call
    had built their model under another thread count)."""
    from vbi_env.core import plan

    def fresh(threads: int):
        plan._model.cache_clear()
        plan._bridge.cache_clear()
        with threadpool_limits(limits=threads, user_api="blas"):
            model = plan.build_model("nguyen-tri-phuong", "foton-dumper")
            frequencies, shapes = model.bridge.modes()
            return shapes.copy(), frequencies.copy()

    try:
        shapes_1, freqs_1 = fresh(1)
        shapes_2, freqs_2 = fresh(2)
    finally:
        plan._model.cache_clear()
        plan._bridge.cache_clear()
    assert np.array_equal(shapes_1, shapes_2) and np.array_equal(freqs_1, freqs_2)
