"""vbi/Crossing-v0's drive-by readings in ``info`` equal simulate's drive-by records."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest
from envs_support import FAST, UNBOUNDED_BOX

import vbi_env
from vbi_env.envs.spec import CROSSING_ID

pytestmark = pytest.mark.filterwarnings(UNBOUNDED_BOX)

#: a class-B road at 12 m/s, the paper's truck (independent axles) and a rigid-body one
CASES = {
    "foton-dumper": {**FAST, "road": {"class": "B", "harmonics": 64}, "speed": 12.0},
    "two-axle-truck": {
        **FAST,
        "road": {"class": "B", "harmonics": 64},
        "speed": 15.0,
        "vehicle": "two-axle-truck",
        "backend": "numpy",
    },
}


@pytest.mark.parametrize("name", list(CASES))
def test_info_drive_by_readings_are_simulates_records(name: str) -> None:
    cfg = CASES[name]
    env = gym.make(CROSSING_ID, **cfg)
    _, info = env.reset(seed=3)
    steps, acc, defl = [], [], []
    sim = env.unwrapped.task.sim
    while True:
        _, _, terminated, truncated, info = env.step(0)
        steps.append(int(sim.step[0]))
        acc.append(info["vehicle_acceleration"].copy())
        defl.append(info["contact_deflection"].copy())
        if terminated or truncated:
            break
    kwargs = {k: v for k, v in cfg.items() if k != "decision_interval"}
    ref = vbi_env.simulate(seeds=[3], record=("vehicle_acceleration", "contact_response"), **kwargs)
    acc, defl = np.array(acc), np.array(defl)
    for got, want, what in (
        (acc, ref.vehicle_acceleration[0, steps], "vehicle_acceleration"),
        (defl, ref.contact_deflection[0, steps], "contact_deflection"),
    ):
        scale = np.abs(want).max()
        assert scale > 0, what
        assert np.abs(got - want).max() <= 1e-9 * scale, what
    assert acc.shape[1] == env.unwrapped.task.sim.model.nv
    assert np.abs(defl).max() > 1e-3  # the deck deflects mm under the wheels
