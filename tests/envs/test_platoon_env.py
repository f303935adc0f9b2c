"""``vbi/Crossing-v0`` with several vehicles: a platoon table as ``vehicle``, docs/model.md §10."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest

import vbi_env
from vbi_env.config import ConfigError
from vbi_env.config.platoon import PlatoonConfig
from vbi_env.envs.config import CrossingConfig

PLATOON = {"vehicle": {"vehicles": ["foton-dumper", "foton-dumper"], "headway": [10.0]}}
NUMPY = {"backend": "numpy", "road": "C"}  # numpy: no new 6-axle numba kernel variant


def test_defaults_leave_v0_unchanged():
    assert CrossingConfig.default_config()["vehicle"] == "foton-dumper"
    # a platoon of one truck is that truck
    one = CrossingConfig.from_kwargs(vehicle={"vehicles": ["foton-dumper"]})
    assert one == CrossingConfig.from_kwargs()


def test_platoon_episode_equals_simulate():
    env = gym.make("vbi/Crossing-v0", **PLATOON, **NUMPY)
    env.reset(seed=3)
    done = False
    while not done:
        obs, _, term, trunc, info = env.step(0)
        done = term or trunc
    ref = vbi_env.simulate(**PLATOON, road="C", seeds=[3], backend="numpy")
    # the env runs the same crossing one decision interval at a time (docs/model.md §9)
    np.testing.assert_allclose(info["daf"], ref.daf[0], rtol=1e-12)
    np.testing.assert_allclose(info["min_contact_force"], ref.min_contact_force[0], rtol=1e-12)
    assert obs.shape == (2 * 6 + 2 * 12 + 2,)  # 6 monitors, 12 vehicle DOFs
    cfg = env.unwrapped.config
    assert isinstance(cfg.vehicle, PlatoonConfig)
    assert CrossingConfig.from_kwargs(**cfg.to_dict()) == cfg  # to_dict round-trips
    env.close()


def _platoon(vehicles, headway=None):
    table = {"vehicles": vehicles}
    if headway is not None:
        table["headway"] = headway
    return {"vehicle": table}


@pytest.mark.parametrize(
    ("kwargs", "names"),
    [
        (_platoon(["foton-dumper"] * 2), "vehicle.headway = None"),
        (_platoon(["foton-dumper"], 5.0), "vehicle.headway = 5.0"),
        (_platoon(["foton-dumper"] * 2, [0.0]), "vehicle.headway[0] = 0.0"),
        (_platoon(["foton-dumper"] * 2, [5.0, 5.0]), "vehicle.headway = [5.0, 5.0]"),
        (_platoon(["foton-dumper", "no-such-truck"], 5.0), "vehicle.vehicles[1]"),
        (_platoon([]), "vehicle.vehicles = []"),
        (
            _platoon(["foton-dumper", "two-axle-truck"], 5.0),
            "vehicle.vehicles[1] = 'two-axle-truck'",
        ),
    ],
)
def test_bad_platoon_keys_are_refused(kwargs, names):
    with pytest.raises(ConfigError, match="is not allowed") as err:
        gym.make("vbi/Crossing-v0", **kwargs)
    assert names in str(err.value)


def test_control_tasks_refuse_a_platoon():
    with pytest.raises(ConfigError, match=r"vbi/SpeedControl-v0\.vehicle = "):
        gym.make("vbi/SpeedControl-v0", **PLATOON)
