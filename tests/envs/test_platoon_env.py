"""``vbi/Crossing-v0`` with several vehicles (a platoon): the ``headway`` key, docs/model.md §10."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest

import vbi_env
from vbi_env.config import ConfigError
from vbi_env.config.platoon import PlatoonConfig
from vbi_env.envs.config import CrossingConfig

PLATOON = {"vehicle": ["foton-dumper", "foton-dumper"], "headway": [10.0]}
NUMPY = {"backend": "numpy", "road": "C"}  # numpy: no new 6-axle numba kernel variant


def test_defaults_leave_v0_unchanged():
    defaults = CrossingConfig.default_config()
    assert defaults["headway"] is None
    assert CrossingConfig.from_kwargs().vehicle == CrossingConfig.from_kwargs(headway=None).vehicle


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


@pytest.mark.parametrize(
    ("kwargs", "names"),
    [
        ({"vehicle": ["foton-dumper"] * 2}, "vbi/Crossing-v0.headway = None"),
        ({"headway": 5.0}, "vbi/Crossing-v0.headway = 5.0"),
        ({**PLATOON, "headway": [0.0]}, "vbi/Crossing-v0.headway[0] = 0.0"),
        ({**PLATOON, "headway": [5.0, 5.0]}, "vbi/Crossing-v0.headway = [5.0, 5.0]"),
        ({"vehicle": ["foton-dumper", "no-such-truck"], "headway": 5.0}, "no-such-truck"),
        ({"vehicle": [], "headway": None}, "vbi/Crossing-v0.vehicle = []"),
        (
            {"vehicle": ["foton-dumper", "two-axle-truck"], "headway": 5.0},
            "vehicle[1] = 'two-axle-truck'",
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
