"""The optional compiled kernel (numba) against the numpy path."""

import numpy as np
import pytest

from vbi_env.core import build_road, kernels
from vbi_env.core.simulate import build_model
from vbi_env.core.simulator import Simulator

pytestmark = pytest.mark.skipif(not kernels.AVAILABLE, reason="numba not installed")


def run(backend, *, controlled, road="C", vehicle=None, solver=None, direction=1, steps=(50,) * 12):
    model = build_model(None, vehicle, {"backend": backend, **(solver or {})})
    rm = build_road(road)
    B = 4
    sim = Simulator(model, rm, B, x_min=-60, x_max=150, controlled=controlled, direction=direction)
    sim.reset([rm.sample(np.random.default_rng(s)) for s in range(B)], -8.0, np.linspace(8, 14, B))
    acc = np.array([-0.8, 0.0, 0.3, 0.6])
    for k, m in enumerate(steps):
        sim.advance(m, accel=acc * (-1) ** k if controlled else None)
    run_ = sim.running
    return np.concatenate(
        [
            run_.dynamic_deflection.ravel(),
            run_.static_deflection.ravel(),
            run_.dynamic_moment.ravel(),
            run_.max_body_acceleration.ravel(),
            run_.min_contact_force.ravel(),
            sim.s.ravel(),
            sim.T.ravel(),
            sim.x,
            sim.speed,
        ]
    )


@pytest.mark.parametrize(
    "kw",
    [
        {"controlled": True},
        {"controlled": False},
        {"controlled": True, "road": None, "direction": -1},
        {"controlled": True, "solver": {"interaction": False}},
        {"controlled": True, "solver": {"modes": None}},
        {
            "controlled": False,
            "vehicle": {
                "preset": "foton-dumper",
                "engine": {"amplitude": [2e3, 4e3, 4e3], "frequency": 4.4, "phase": [0, 1, 2]},
            },
        },
        {"controlled": True, "steps": (1, 7, 50, 3, 120)},
    ],
)
def test_kernel_matches_numpy(kw):
    a = run("numpy", **kw)
    b = run("numba", **kw)
    scale = np.maximum(np.abs(a), 1e-12 * np.abs(a).max())
    assert np.all(np.abs(a - b) <= 1e-9 * scale + 1e-12)
