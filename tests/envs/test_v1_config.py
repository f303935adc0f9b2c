"""The v1 config keys: defaults, and every new key's bad input refused naming the key."""

from __future__ import annotations

import gymnasium as gym
import pytest

import vbi_env  # noqa: F401
from vbi_env.envs.actuator_config import BrakingV1Config, SpeedControlV1Config
from vbi_env.envs.spec import V1_IDS
from vbi_env.errors import ConfigError

SMALL = {"bridge": "simply-supported"}


@pytest.mark.parametrize("cls", [SpeedControlV1Config, BrakingV1Config])
def test_defaults_round_trip(cls):
    config = cls.from_kwargs()
    assert config.vehicle.name == "foton-dumper-rigid"
    assert config.road_classes == ("A", "B", "C", "D")
    assert config.payload_levels == (0.0, 0.5, 1.0)
    assert config.actuator_steps == 20
    again = cls.from_kwargs(**config.to_dict())
    assert again == config


@pytest.mark.parametrize("env_id", V1_IDS)
@pytest.mark.parametrize(
    "key, value, match",
    [
        ("vehicle", "foton-dumper", "v1 ids take rigid-body vehicles"),
        ("vehicle", None, "v1 ids take rigid-body vehicles"),
        ("vehicle", "no-such-truck", "unknown vehicle preset"),
        ("road_classes", [], "road_classes"),
        ("road_classes", ["A", "Z"], "road_classes\\[1\\]"),
        ("road_classes", ["A", "A"], "must not repeat"),
        ("road_classes", "A", "road_classes"),
        ("payload_levels", [], "payload_levels"),
        ("payload_levels", [0.0, 1.5], "payload_levels\\[1\\]"),
        ("payload_levels", [1.0, 0.5], "strictly increasing"),
        ("payload_levels", [float("nan")], "payload_levels\\[0\\]"),
        ("payload_levels", [i / 10 for i in range(9)], "at most 8"),
        ("payload", {"rated_mass": 1.0}, "payload"),
        ("payload", "heavy", "payload"),
        ("max_speed", 1.0, "max_speed"),
        ("max_acceleration", 0.0, "max_acceleration"),
        ("max_deceleration", -1.0, "max_deceleration"),
        ("actuator_interval", 0.0, "actuator_interval"),
        ("actuator_interval", 0.0015, "actuator_interval"),
        ("actuator_interval", 0.03, "divides decision_interval"),
        ("actuator_interval", 0.2, "actuator_interval"),
        ("observation", "partial", "observation"),
        ("sensor_noise", -0.1, "sensor_noise"),
        ("sensor_noise", float("nan"), "sensor_noise"),
        ("time_weight", -1.0, "time_weight"),
        ("daf_weight", float("inf"), "daf_weight"),
        ("comfort_weight", -1.0, "comfort_weight"),
        ("jerk_weight", -1.0, "jerk_weight"),
        ("initial_speed_range", [1.0, 5.0], "initial_speed_range"),
        ("initial_speed_range", [10.0, 30.0], "initial_speed_range"),
        ("speed", 30.0, "speed"),
        ("min_speed", 0.0, "min_speed"),
        ("sped", 10.0, "did you mean 'speed'"),
    ],
)
def test_bad_values_name_the_key(env_id, key, value, match):
    with pytest.raises(ConfigError, match=match) as err:
        gym.make(env_id, **SMALL, **{key: value})
    assert env_id in str(err.value) or key in ("payload", "vehicle")


@pytest.mark.parametrize(
    "key, value, match",
    [
        ("speed_limit", 0.0, "speed_limit"),
        ("speed_limit_weight", -1.0, "speed_limit_weight"),
    ],
)
def test_bad_speed_control_keys(key, value, match):
    with pytest.raises(ConfigError, match=match):
        gym.make("vbi/SpeedControl-v1", **SMALL, **{key: value})


@pytest.mark.parametrize(
    "key, value, match",
    [
        ("target_speed", 1.0, "target_speed"),
        ("target_position", 40.0, "target_position"),
        ("target_position", -1.0, "target_position"),
        ("target_weight", -1.0, "target_weight"),
    ],
)
def test_bad_braking_keys(key, value, match):
    with pytest.raises(ConfigError, match=match):
        gym.make("vbi/Braking-v1", **SMALL, **{key: value})


def test_v0_keeps_refusing_rigid_vehicles():
    with pytest.raises(ConfigError, match="rigid-body vehicle"):
        gym.make("vbi/SpeedControl-v0", vehicle="foton-dumper-rigid")
