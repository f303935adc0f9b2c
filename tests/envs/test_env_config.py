"""Config keys through gymnasium.make / make_vec; errors raised before stepping."""

from __future__ import annotations

import json

import gymnasium as gym
import numpy as np
import pytest
from envs_support import FAST, IDS

from tests.core.beam_reference import paper_crossing_peak
from vbi_env.config import BridgeConfig, ConfigError, RoadConfig, SolverConfig, VehicleConfig
from vbi_env.core.constants import GRAVITY
from vbi_env.envs.braking import BrakingEnv
from vbi_env.envs.config import SOLVER_KEYS
from vbi_env.envs.crossing import CrossingEnv
from vbi_env.envs.speed_control import SpeedControlEnv

INTERFACE_KEYS = {
    "bridge",
    "vehicle",
    "road",
    "speed",
    "approach_length",
    "dt",
    "decision_interval",
    "interaction",
    "integrator",
    "modes",
    "monitor",
    "tail_time",
}
OTHER_SOLVER_KEYS = {"initial_state", "contact", "modal_cutoff", "static_correction"}

NON_DEFAULT = {
    "bridge": {
        "spans": [20.0],
        "youngs_modulus": 36e9,
        "density": 2500.0,
        "area": 0.723,
        "second_moment": 0.097,
        "link_slab": None,
        "element_length": 0.5,
        "damping": {"ratio": 0.02, "modes": [1, 2]},
    },
    "vehicle": "foton-dumper",
    "road": {"class": "B", "harmonics": 32},
    "approach_length": 3.0,
    "dt": 5e-4,
    "decision_interval": 0.1,
    "interaction": False,
    "integrator": "newmark",
    "modes": 6,
    "monitor": [10.0, 5.0],
    "tail_time": 0.1,
    "initial_state": "equilibrium",
    "contact": "unilateral",
    "modal_cutoff": 100.0,
    "static_correction": False,
}


@pytest.mark.parametrize("env_id", IDS)
def test_defaults_are_the_papers_bridge_and_truck(env_id):
    env = gym.make(env_id).unwrapped
    cfg = env.config
    assert cfg.bridge == BridgeConfig.coerce("nguyen-tri-phuong")
    assert cfg.vehicle == VehicleConfig.coerce("foton-dumper")
    assert cfg.solver == SolverConfig()
    keys = set(env.default_config())
    assert keys >= INTERFACE_KEYS | OTHER_SOLVER_KEYS
    json.dumps(env.default_config())  # plain values only


@pytest.mark.parametrize("env_id", IDS)
def test_every_interface_key_is_accepted_by_make_and_make_vec(env_id):
    cfg = dict(NON_DEFAULT, speed=9.0)
    env = gym.make(env_id, **cfg).unwrapped
    c = env.config
    assert c.bridge.spans == (20.0,)
    assert c.road == RoadConfig.coerce({"class": "B", "harmonics": 32})
    assert c.speed == 9.0 and c.approach_length == 3.0 and c.tail_time == 0.1
    assert c.monitor == (10.0, 5.0)
    assert c.decision_interval == 0.1 and c.steps_per_decision == 200
    assert c.solver == SolverConfig.coerce({k: NON_DEFAULT[k] for k in SOLVER_KEYS if k in cfg})
    assert env.task.model.n_modes == 6 and not env.task.model.interaction
    obs, _ = env.reset(seed=0)
    assert obs.shape == (2 * 2 + 2 * 6 + 2,)
    env.step(env.action_space.sample())
    venv = gym.make_vec(env_id, num_envs=2, vectorization_mode="vector_entry_point", **cfg)
    assert venv.unwrapped.config == c
    venv.reset(seed=0)


def test_rk_merson_integrator_is_accepted():
    env = gym.make("vbi/Crossing-v0", **FAST, integrator="rk-merson", rk_rtol=1e-6)
    env.reset(seed=0)
    _, _, _, _, info = env.step(0)
    assert info["time"] == pytest.approx(0.2)


@pytest.mark.parametrize("env_id", IDS)
def test_config_round_trips_through_to_dict(env_id):
    env = gym.make(env_id, **FAST).unwrapped
    again = type(env.config).from_kwargs(**env.config.to_dict())
    assert again == env.config


@pytest.mark.parametrize(
    ("env_id", "kwargs", "match"),
    [
        ("vbi/Crossing-v0", {"sped": 5.0}, r"unknown key 'sped'.*did you mean 'speed'"),
        ("vbi/SpeedControl-v0", {"max_accel": 1.0}, r"'max_accel'.*'max_acceleration'"),
        ("vbi/Braking-v0", {"target_sped": 5.0}, r"'target_sped'.*'target_speed'"),
        ("vbi/Crossing-v0", {"speed": -1.0}, r"speed = -1.0 is not allowed"),
        ("vbi/Crossing-v0", {"speed": None}, r"speed = None"),
        ("vbi/Crossing-v0", {"decision_interval": 0.0015}, r"whole multiple.*dt"),
        ("vbi/Crossing-v0", {"decision_interval": 0.0}, r"decision_interval"),
        ("vbi/Crossing-v0", {"monitor": [100.0]}, r"monitor\[0\]"),
        ("vbi/Crossing-v0", {"road": "Z"}, r"road.class"),
        ("vbi/Crossing-v0", {"dt": 0.5}, r"dt = 0.5"),
        ("vbi/Crossing-v0", {"integrator": "euler"}, r"integrator"),
        ("vbi/Crossing-v0", {"max_episode_time": -2.0}, r"max_episode_time"),
        ("vbi/SpeedControl-v0", {"initial_speed_range": [20.0, 10.0]}, r"increasing"),
        ("vbi/SpeedControl-v0", {"initial_speed_range": [1.0, 10.0]}, r"within"),
        ("vbi/SpeedControl-v0", {"speed": 30.0}, r"speed = 30.0"),
        ("vbi/SpeedControl-v0", {"min_speed": 30.0}, r"max_speed"),
        ("vbi/SpeedControl-v0", {"daf_weight": -1.0}, r"daf_weight"),
        ("vbi/SpeedControl-v0", {"min_speed": 0.0}, r"min_speed"),
        ("vbi/Braking-v0", {"target_speed": 1.0}, r"target_speed.*min_speed"),
        ("vbi/Braking-v0", {"target_position": 1000.0}, r"target_position = 1000.0"),
        ("vbi/Braking-v0", {"max_deceleration": float("nan")}, r"max_deceleration"),
    ],
)
def test_config_errors_are_raised_by_make(env_id, kwargs, match):
    with pytest.raises(ConfigError, match=match):
        gym.make(env_id, **kwargs)
    with pytest.raises(ConfigError, match=match):
        gym.make_vec(env_id, num_envs=2, vectorization_mode="vector_entry_point", **kwargs)


def test_config_error_is_a_value_error_and_classes_are_importable():
    assert issubclass(ConfigError, ValueError)
    for cls in (CrossingEnv, SpeedControlEnv, BrakingEnv):
        with pytest.raises(ConfigError):
            cls(not_a_key=1)


@pytest.mark.parametrize("bad", ["rgb", "ansi"])
def test_bad_render_mode(bad):
    with pytest.raises(ValueError, match="render_mode"):
        CrossingEnv(render_mode=bad)


def test_bad_vector_arguments():
    with pytest.raises(ValueError, match="autoreset_mode"):
        gym.make_vec(
            "vbi/Crossing-v0", 2, vectorization_mode="vector_entry_point", autoreset_mode="x"
        )
    with pytest.raises(ValueError, match="num_envs"):
        gym.make_vec("vbi/Crossing-v0", 0, vectorization_mode="vector_entry_point")
    with pytest.raises(ValueError, match="max_episode_steps"):
        gym.make_vec(
            "vbi/Crossing-v0", 2, vectorization_mode="vector_entry_point", max_episode_steps=0
        )


def test_reset_rejects_unknown_options_before_stepping():
    env = gym.make("vbi/Crossing-v0", **FAST).unwrapped
    with pytest.raises(ValueError, match="options"):
        env.reset(seed=0, options={"speed": 3.0})
    with pytest.raises(gym.error.ResetNeeded):
        env.step(0)
    venv = gym.make_vec("vbi/Crossing-v0", 2, vectorization_mode="vector_entry_point", **FAST)
    with pytest.raises(ValueError, match="options"):
        venv.reset(options={"bad": 1})
    with pytest.raises(ValueError, match="reset_mask"):
        venv.reset(options={"reset_mask": np.array([1, 0])})


def test_observation_scales_and_names_are_documented_constants():
    env = gym.make("vbi/SpeedControl-v0").unwrapped
    task = env.task
    names, scale = env.observation_names, task.observation_scale
    assert len(names) == len(scale) == env.observation_space.shape[0] == 2 * 6 + 2 * 6 + 2
    assert names[-2:] == ("position", "speed")
    assert scale[-2] == pytest.approx(46.1) and scale[-1] == 10.0
    assert scale[12] == 0.01 and scale[18] == 0.1
    # the deflection scale is the complete crossing's peak static deflection: the largest over
    # the six monitors, at midspan of span 2 (15.15264 mm), from the three-moment solution of
    # the paper's chain under the truck's static axle loads m g (measured agreement 3e-11)
    loads = np.array([5200 + 260, 8900 + 870, 8900 + 870]) * GRAVITY
    expected = max(
        paper_crossing_peak(x, loads, np.array([0.0, 3.8, 5.15])) for x in (11.175, 34.925)
    )
    assert expected == pytest.approx(0.0151526, rel=1e-5)
    assert task.deflection_scale == pytest.approx(expected, rel=1e-9)
