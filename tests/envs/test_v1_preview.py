"""The ``"preview"`` observation of the actuator control ids (v1 and v2): the road ahead as a
vehicle-mounted sensor measures it (docs/envs.md, vbi_env.envs.observation)."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest

import vbi_env  # noqa: F401
from vbi_env.envs.observation import PREVIEW_SCALE, preview_offsets
from vbi_env.envs.spec import ACTUATOR_IDS, V1_IDS, V2_IDS
from vbi_env.errors import ConfigError

#: a short deck, 0.2 s decisions, a coarse class-A road (classes A-D drawn)
FAST_V1 = {
    "bridge": "simply-supported",
    "approach_length": 5.0,
    "decision_interval": 0.2,
    "road": {"class": "A", "harmonics": 64},
}


def road_ahead(task, row: int, offsets: np.ndarray) -> np.ndarray:
    """r(x + d) - r(x) (m) of row ``row`` from the road table its simulator runs on."""
    sims = task.simulators
    sim = sims.sims[int(sims.level[row])]
    x = float(sims.x[row])
    table = sim.roads.view([row])
    r, _ = table.evaluate(np.concatenate(([x], x + offsets))[None, :], per_profile=True)
    return r[0, 1:] - r[0, 0]


def test_the_preview_layout_is_onboard_plus_the_road_ahead():
    onboard = gym.make("vbi/SpeedControl-v1", observation="onboard").unwrapped.observation_layout
    env = gym.make("vbi/SpeedControl-v1", observation="preview")
    layout = env.unwrapped.observation_layout
    assert env.observation_space.shape == (onboard.size + 16,)
    ahead = layout.block("road_preview")
    assert layout.names[ahead][0] == "road_preview@0.500m"
    assert layout.names[ahead][-1] == "road_preview@8.000m"
    assert np.all(np.asarray(layout.scale)[ahead] == PREVIEW_SCALE)
    # the onboard entries, in their order, then the preview, then position and speed
    assert layout.names[: ahead.start] == onboard.names[:-2]
    assert layout.names[ahead.stop :] == ("position", "speed")
    assert layout.position_index == layout.size - 2
    other = gym.make(
        "vbi/Braking-v1", observation="preview", preview_points=5, preview_distance=2.0
    ).unwrapped.observation_layout
    np.testing.assert_allclose(
        [float(n.split("@")[1][:-1]) for n in other.names[other.block("road_preview")]],
        [0.4, 0.8, 1.2, 1.6, 2.0],
    )
    np.testing.assert_array_equal(preview_offsets(4, 2.0), [0.5, 1.0, 1.5, 2.0])


@pytest.mark.parametrize("env_id", ACTUATOR_IDS)
def test_single_env_preview_is_the_simulators_road_ahead(env_id):
    """Noise-free: each entry is r(x + d_j) - r(x) of the road table, to float32 rounding,
    over whole episodes (the approach, the deck, and the last metres before the exit, where
    the preview looks past the truck's path: the road tables reach that far)."""
    env = gym.make(env_id, observation="preview", preview_noise=0.0, **FAST_V1)
    task = env.unwrapped.task
    layout = env.unwrapped.observation_layout
    block = layout.block("road_preview")
    offsets = task.preview_offsets
    rng = np.random.default_rng(4)
    beyond = 0
    for seed in (0, 1):
        obs, _ = env.reset(seed=seed, options={"road": "D"})
        done = False
        while not done:
            expected = road_ahead(task, 0, offsets) / PREVIEW_SCALE
            got = obs[block].astype(np.float64)
            np.testing.assert_allclose(got, expected, rtol=2e-7, atol=2e-7)
            exact = task.simulators.sims[int(task.simulators.level[0])].roads.profiles[0]
            x = float(task.simulators.x[0])
            truth = (exact.elevation(x + offsets) - exact.elevation(x)) / PREVIEW_SCALE
            np.testing.assert_allclose(got, truth, atol=2e-5)  # the table's 1e-7 of roughness
            beyond += int(x + offsets[-1] > task.exit_position)
            obs, _, term, trunc, _ = env.step(rng.uniform(-1, 1, 1).astype(np.float32))
            done = term or trunc
        assert np.abs(obs[block]).max() > 0.1  # a class-D road: entries of order one
    assert beyond > 0  # some observations looked past the end of the truck's path
    assert task.simulators.sims[0].roads.x_end >= task.plan.x_max + offsets[-1]


def test_vector_env_preview_is_each_rows_road_ahead():
    n = 4
    venv = gym.make_vec(
        "vbi/Braking-v1",
        num_envs=n,
        vectorization_mode="vector_entry_point",
        observation="preview",
        preview_noise=0.0,
        **FAST_V1,
    )
    task = venv.unwrapped.task
    block = venv.unwrapped.observation_layout.block("road_preview")
    obs, info = venv.reset(seed=10)
    assert len(set(info["payload"])) > 1  # rows on several payload levels' simulators
    rng = np.random.default_rng(0)
    for _ in range(12):
        for row in range(n):
            expected = road_ahead(task, row, task.preview_offsets) / PREVIEW_SCALE
            np.testing.assert_allclose(obs[row, block], expected, rtol=2e-7, atol=2e-7)
        obs, *_ = venv.step(rng.uniform(-1, 1, (n, 1)).astype(np.float32))
    # sub-env i equals a single env seeded 10 + i, noise included (to rounding: the body
    # accelerations of a batch, as tests/envs/test_v1_envs.py compares them)
    noisy = {"observation": "preview", "preview_noise": 0.003, **FAST_V1}
    venv = gym.make_vec(
        "vbi/Braking-v1", num_envs=2, vectorization_mode="vector_entry_point", **noisy
    )
    single = gym.make("vbi/Braking-v1", **noisy)
    vo, _ = venv.reset(seed=10)
    so, _ = single.reset(seed=11)
    np.testing.assert_allclose(vo[1], so, rtol=1e-6, atol=1e-6)
    for _ in range(3):
        u = np.array([[0.2], [-0.4]], np.float32)
        vo = venv.step(u)[0]
        so = single.step(u[1])[0]
        np.testing.assert_allclose(vo[1], so, rtol=1e-6, atol=1e-6)


def test_preview_noise_is_gaussian_from_the_episode_generator():
    """The error of each entry is N(0, preview_noise^2) (m), drawn once per reset and step
    from the episode's generator: the physics does not see it, the same seed repeats it."""
    sigma = 0.002
    cfg = {**FAST_V1, "observation": "preview", "preview_points": 32}
    clean = gym.make("vbi/SpeedControl-v1", preview_noise=0.0, **cfg)
    noisy = gym.make("vbi/SpeedControl-v1", preview_noise=sigma, **cfg)
    again = gym.make("vbi/SpeedControl-v1", preview_noise=sigma, **cfg)
    block = clean.unwrapped.observation_layout.block("road_preview")
    off_block = np.ones(clean.observation_space.shape[0], dtype=bool)
    off_block[block] = False
    errors = []
    u = np.array([0.3], np.float32)
    for seed in (8, 9):
        oc, ic = clean.reset(seed=seed)
        on, ino = noisy.reset(seed=seed)
        np.testing.assert_array_equal(on, again.reset(seed=seed)[0])
        assert ic["speed"] == ino["speed"] and ic["road_class_index"] == ino["road_class_index"]
        errors.append((on - oc)[block])
        done = False
        while not done:
            oc, _, term, trunc, ic = clean.step(u)
            on, _, _, _, ino = noisy.step(u)
            np.testing.assert_array_equal(on, again.step(u)[0])
            assert ic["speed"] == ino["speed"]  # the physics does not see the noise
            np.testing.assert_array_equal(on[off_block], oc[off_block])  # the preview's only
            errors.append((on - oc)[block])
            done = term or trunc
    e = np.array(errors, dtype=np.float64) * PREVIEW_SCALE  # m
    assert e.shape[0] >= 20 and e.shape[1] == 32
    # >= 640 draws: the std within 10 % (3.6 standard errors), the mean within 4 of them
    assert e.std() == pytest.approx(sigma, rel=0.1)
    assert abs(e.mean()) < 4 * sigma / np.sqrt(e.size)
    # independent between steps and points: the lag-1 correlations are small
    assert abs(np.corrcoef(e[1:].ravel(), e[:-1].ravel())[0, 1]) < 0.15
    assert abs(np.corrcoef(e[:, 1:].ravel(), e[:, :-1].ravel())[0, 1]) < 0.15


def test_the_default_preview_noise_is_one_millimetre_and_keys_leave_other_modes_alone():
    config = gym.make("vbi/SpeedControl-v1").unwrapped.config
    assert (config.preview_points, config.preview_distance, config.preview_noise) == (
        16,
        8.0,
        0.001,
    )
    # at their defaults the preview keys are not in the canonical form (the config hashes)
    assert not {"preview_points", "preview_distance", "preview_noise"} & set(config.to_dict())
    assert (
        gym.make("vbi/SpeedControl-v1", preview_points=4).unwrapped.config.to_dict()[
            "preview_points"
        ]
        == 4
    )
    # the other modes draw no preview noise: "onboard" is the same with any preview keys
    a = gym.make("vbi/SpeedControl-v1", observation="onboard", **FAST_V1)
    b = gym.make(
        "vbi/SpeedControl-v1",
        observation="onboard",
        preview_noise=0.05,
        preview_points=3,
        **FAST_V1,
    )
    np.testing.assert_array_equal(a.reset(seed=2)[0], b.reset(seed=2)[0])
    u = np.array([-0.5], np.float32)
    np.testing.assert_array_equal(a.step(u)[0], b.step(u)[0])


@pytest.mark.parametrize("env_id", [V1_IDS[0], V2_IDS[1]])
@pytest.mark.parametrize(
    "key, value, allowed",
    [
        ("preview_points", 0, ">= 1"),
        ("preview_points", 65, "<= 64"),
        ("preview_points", 2.5, "an integer"),
        ("preview_points", "16", "an integer"),
        ("preview_distance", 0.0, "> 0"),
        ("preview_distance", -1.0, "> 0"),
        ("preview_distance", 51.0, "<= 50"),
        ("preview_distance", float("nan"), "preview_distance"),
        ("preview_noise", -0.001, ">= 0"),
        ("preview_noise", 0.2, "<= 0.1"),
        ("preview_noise", float("inf"), "preview_noise"),
        ("observation", "lookahead", "'preview'"),
    ],
)
def test_bad_preview_values_are_refused_naming_key_value_and_range(env_id, key, value, allowed):
    with pytest.raises(ConfigError) as err:
        gym.make(env_id, **{"observation": "preview", key: value})
    message = str(err.value)
    assert f"{env_id}.{key} = " in message and repr(value)[:4] in message
    assert allowed in message
