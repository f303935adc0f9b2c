"""Registration: ids on import, idempotence, module-prefixed ids in spawned processes."""

from __future__ import annotations

import functools
import json
import subprocess
import sys
import warnings

import gymnasium as gym
import numpy as np
import pytest
from envs_support import FAST, IDS

import vbi_env
from vbi_env.envs import ENV_DEFINITIONS, V0_IDS, register_envs


def test_import_registers_every_id_with_a_vector_entry_point():
    assert set(V0_IDS) == set(IDS)
    for env_id in IDS:
        spec = gym.spec(env_id)
        assert spec.entry_point == ENV_DEFINITIONS[env_id].entry_point
        assert spec.vector_entry_point == ENV_DEFINITIONS[env_id].vector_entry_point


@pytest.mark.parametrize("env_id", IDS)
def test_the_definition_agrees_with_what_its_entry_points_load(env_id):
    """Each entry point loads the class whose task uses the definition's config and control."""
    s = ENV_DEFINITIONS[env_id]
    single = gym.envs.registration.load_env_creator(s.entry_point)
    vector = gym.envs.registration.load_env_creator(s.vector_entry_point)
    assert single.task_class is vector.task_class
    assert single.task_class.config_class is s.config_class
    assert s.config_class.env_id == env_id and s.config_class.controlled == s.controlled
    env = gym.make(env_id, **FAST)
    assert env.get_wrapper_attr("action_map").control == s.control
    # the package's definition on the task, Gymnasium's EnvSpec on the env: two names
    assert env.unwrapped.task.definition is s
    assert isinstance(env.spec, gym.envs.registration.EnvSpec) and env.spec.id == env_id
    env.close()


def test_registration_is_idempotent():
    before = {env_id: gym.registry[env_id] for env_id in IDS}
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # gymnasium warns when an id is overridden
        register_envs()
        register_envs()
    assert all(gym.registry[env_id] is before[env_id] for env_id in IDS)
    assert vbi_env.__version__


def test_the_former_names_are_deprecated_aliases():
    """``ENV_IDS``, ``env_spec``, ``ENV_SPECS``, ``EnvSpec`` (docs/api.md) still work, warning."""
    from vbi_env.envs import spec

    new = {
        "ENV_IDS": V0_IDS,
        "env_spec": vbi_env.env_definition,
        "ENV_SPECS": ENV_DEFINITIONS,
        "EnvSpec": spec.EnvDefinition,
    }
    for module, names in (
        (vbi_env, ("ENV_IDS", "env_spec")),
        (vbi_env.envs, tuple(new)),
        (spec, tuple(new)),
    ):
        for name in names:
            with pytest.warns(DeprecationWarning, match=f"{module.__name__}.{name} is deprecated"):
                assert getattr(module, name) is new[name]
            assert name not in module.__all__
    assert V0_IDS == ("vbi/Crossing-v0", "vbi/SpeedControl-v0", "vbi/Braking-v0")
    with pytest.raises(AttributeError):
        vbi_env.envs.ENV_ID  # noqa: B018


_CHILD = """
import json, sys
import gymnasium as gym
out = {}
for env_id in sys.argv[1:]:
    env = gym.make("vbi_env:" + env_id, **json.loads(sys.stdin.readline()))
    obs, info = env.reset(seed=3)
    obs, reward, terminated, truncated, info = env.step(env.action_space.sample())
    out[env_id] = obs.tolist()
print(json.dumps(out))
"""


def test_module_prefixed_ids_in_a_fresh_interpreter():
    """'vbi_env:vbi/...' imports the package (registering the ids) in a new process."""
    stdin = "\n".join(json.dumps(FAST) for _ in IDS) + "\n"
    run = subprocess.run(
        [sys.executable, "-c", _CHILD, *IDS],
        input=stdin,
        capture_output=True,
        text=True,
        timeout=120,
        check=True,
    )
    out = json.loads(run.stdout)
    for env_id in IDS:
        assert len(out[env_id]) == gym.make(env_id, **FAST).observation_space.shape[0]
        assert np.all(np.isfinite(out[env_id]))


@pytest.mark.slow
def test_sb3_subproc_vec_env_with_spawn_runs_every_id():
    """One spawned worker per id (the ids share the observation shape; 0 is a valid action)."""
    pytest.importorskip("stable_baselines3")
    from stable_baselines3.common.vec_env import SubprocVecEnv

    factories = [functools.partial(gym.make, "vbi_env:" + env_id, **FAST) for env_id in IDS]
    venv = SubprocVecEnv(factories, start_method="spawn")
    try:
        venv.seed(7)
        obs = venv.reset()
        assert obs.shape == (len(IDS), *venv.observation_space.shape)
        actions = np.zeros((len(IDS), 1), dtype=np.float32)
        for _ in range(2):
            obs, rewards, _, infos = venv.step(actions)
        assert np.all(np.isfinite(obs)) and np.all(np.isfinite(rewards))
        # worker i got seed 7 + i: the same as a local env with that seed
        for i, env_id in enumerate(IDS):
            assert infos[i]["time"] == pytest.approx(2 * FAST["decision_interval"])
            local = gym.make(env_id, **FAST)
            local.reset(seed=7 + i)
            local.step(actions[i])
            np.testing.assert_array_equal(obs[i], local.step(actions[i])[0])
    finally:
        venv.close()


_NO_OPTIONAL = """
import sys
for name in ("torch", "stable_baselines3", "matplotlib"):
    sys.modules[name] = None  # importing them now fails
import gymnasium as gym
import vbi_env
from vbi_env.envs import sb3
from vbi_env.envs.spec import CROSSING_ID, V0_IDS, SPEED_CONTROL_ID
for env_id in V0_IDS:
    env = gym.make(env_id, bridge="simply-supported")
    env.reset(seed=0)
    env.step(env.action_space.sample())
    venv = gym.make_vec(env_id, num_envs=2, vectorization_mode="vector_entry_point")
    venv.reset(seed=0)
try:
    sb3.make_sb3_vec_env(SPEED_CONTROL_ID, 2)
except gym.error.DependencyNotInstalled:
    print("sb3-missing-ok")
try:
    env = gym.make(CROSSING_ID, render_mode="rgb_array")
    env.reset(seed=0)
    env.render()
except gym.error.DependencyNotInstalled:
    print("render-missing-ok")
"""


def test_envs_work_without_torch_sb3_and_matplotlib():
    run = subprocess.run(
        [sys.executable, "-c", _NO_OPTIONAL],
        capture_output=True,
        text=True,
        timeout=120,
        check=True,
    )
    assert "sb3-missing-ok" in run.stdout
    assert "render-missing-ok" in run.stdout
