"""What the benchmark scripts print about the machine they ran on (imported by bench_*.py)."""

from __future__ import annotations

import os
import platform
import time

import numpy as np
import scipy


def machine() -> str:
    """CPU model, core count and the Python/numpy/scipy versions, one line."""
    cpu = platform.processor() or "unknown CPU"
    try:
        with open("/proc/cpuinfo") as fh:
            for line in fh:
                if line.startswith("model name"):
                    cpu = line.split(":", 1)[1].strip()
                    break
    except OSError:
        pass
    return (
        f"{cpu}, {os.cpu_count()} cores, Python {platform.python_version()}, "
        f"numpy {np.__version__}, scipy {scipy.__version__}"
    )


def load() -> str:
    """The load average (the machine may be shared), one line."""
    try:
        return "load average " + " ".join(f"{x:.2f}" for x in os.getloadavg())
    except OSError:
        return "load average unknown"


def make_simulator(
    batch: int,
    *,
    backend: str = "numba",
    moments: bool = True,
    vehicle=None,
    modes: int | None = None,
    x0: float = 10.0,
):
    """The benchmarks' controlled simulator: ``batch`` crossings of the default bridge.

    The default truck (or ``vehicle``), class C road profiles of seeds 0 … batch - 1, front
    axles at ``x0`` (m) with speeds 10 … 14 m/s; ``backend`` "numba" (the compiled kernel) or
    "numpy"; ``moments=False`` tracks the deflections only (the envs' outputs). Also imports
    the vbi_env of older commits (scripts/bench_against.sh), whose ``build_model`` lived in
    ``vbi_env.core.simulate`` and whose ``Simulator`` tracked the moments always.
    """
    from vbi_env.core import build_road
    from vbi_env.core.simulator import Simulator

    try:
        from vbi_env.core.plan import build_model
    except ImportError:  # releases before the layout work
        from vbi_env.core.simulate import build_model

    solver = {"backend": backend}
    if modes is not None:
        solver["modes"] = modes
    model = build_model(None, vehicle, solver)
    road = build_road("C")
    lean = {} if moments else {"moments": False}
    sim = Simulator(model, road, batch, x_min=-70.0, x_max=400.0, controlled=True, **lean)
    profiles = [road.sample(np.random.default_rng(s)) for s in range(batch)]
    sim.reset(profiles, x0, np.linspace(10.0, 14.0, batch))
    return sim


def best(fn, calls: int, repeat: int) -> tuple[float, float]:
    """Best wall and thread-CPU seconds per call over ``repeat`` runs of ``calls`` calls.

    ``fn`` is called once before (a first call may compile or fill caches).
    """
    fn()
    wall = cpu = np.inf
    for _ in range(repeat):
        t0, c0 = time.perf_counter(), time.thread_time()
        for _ in range(calls):
            fn()
        wall = min(wall, (time.perf_counter() - t0) / calls)
        cpu = min(cpu, (time.thread_time() - c0) / calls)
    return wall, cpu
