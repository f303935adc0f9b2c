"""The env ids work unchanged in the RL clients researchers use (docs/envs.md, "With other RL
libraries"; issue 26 item 8).

What the clients need of an env, checked here without them: an unknown keyword is a
``TypeError`` saying ``unexpected keyword argument '<key>'`` (torchrl's ``GymEnv`` passes
``frameskip`` and drops it on that error) and every ``info`` entry is numeric (torchrl turns
each into a tensor; an object array must hold at least one value that is not None). With the
clients installed (``pip install -e ".[clients]"``; the project venv has none of them, so those
tests skip): torchrl's ``check_env_specs`` on ``GymEnv`` of every id and on ``GymWrapper`` of
the native vector env in its two autoreset modes (``SameStep``, ``Disabled``; torchrl refuses
``NextStep``), skrl's ``wrap_env`` on every id (single and native vector), and the rl-zoo3
hyperparameter files (``benchmarks/rl_zoo3``) equal to the v1 benchmark's settings.
"""

from __future__ import annotations

import pickle
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np
import pytest

import vbi_env  # noqa: F401  (registers the env ids)
from vbi_env.config import ConfigError
from vbi_env.envs.actuator_config import ROAD_CLASSES
from vbi_env.envs.spec import ACTUATOR_IDS, ENV_DEFINITIONS
from vbi_env.errors import UnknownKeyError

ALL_IDS = tuple(ENV_DEFINITIONS)
ROOT = Path(__file__).resolve().parents[2]
#: short episodes (10-25 steps of 0.2 s on one 22.35 m span), as tests/envs/envs_support.py
FAST: dict[str, Any] = {
    "bridge": "simply-supported",
    "approach_length": 5.0,
    "decision_interval": 0.2,
    "road": {"class": "A", "harmonics": 64},
}
#: a platoon on Crossing-v0 (numpy: no new kernel variant to compile)
PLATOON = {
    "vehicle": {"vehicles": ["foton-dumper", "foton-dumper"], "headway": [10.0]},
    "backend": "numpy",
}
pytestmark = pytest.mark.filterwarnings(
    "ignore:.*is out of date.*:DeprecationWarning",  # gymnasium: a -v0 id beside a -v1 one
)


def make_vec(env_id: str, n: int = 2, **kwargs: Any) -> gym.vector.VectorEnv:
    """The native vector env of ``env_id`` on the FAST config."""
    return gym.make_vec(
        env_id, num_envs=n, vectorization_mode="vector_entry_point", **{**FAST, **kwargs}
    )


def actions(env: Any) -> Any:
    """A valid action (a batch of them for a vector env): zeros."""
    space = env.action_space
    return np.zeros(space.shape, dtype=space.dtype)


# ---------------------------------------------------------------- what the clients need
@pytest.mark.parametrize("env_id", ALL_IDS)
def test_an_unknown_keyword_is_a_type_error_as_python_raises_it(env_id):
    for make in (gym.make, lambda i, **kw: gym.make_vec(i, 2, "vector_entry_point", **kw)):
        with pytest.raises(TypeError, match="unexpected keyword argument 'frameskip'") as err:
            make(env_id, frameskip=1)
        # still the package's ConfigError (a ValueError), its message and its hint kept
        assert isinstance(err.value, ConfigError) and isinstance(err.value, ValueError)
        assert f"unknown key 'frameskip' in {env_id}" in str(err.value)
    with pytest.raises(UnknownKeyError, match=r"unknown key 'sped'.*did you mean 'speed'"):
        gym.make(env_id, sped=3.0)


def test_an_unknown_key_error_survives_pickling():
    """Gymnasium's AsyncVectorEnv sends a worker's error to the parent pickled."""
    with pytest.raises(UnknownKeyError) as err:
        ENV_DEFINITIONS["vbi/Crossing-v0"].config_class.from_kwargs(frameskip=1)
    again = pickle.loads(pickle.dumps(err.value))
    assert type(again) is UnknownKeyError and str(again) == str(err.value)


def test_a_nested_unknown_key_is_one_too():
    with pytest.raises(UnknownKeyError, match=r"unknown key 'engine'.*keyword argument 'engine'"):
        gym.make("vbi/Crossing-v0", vehicle={"preset": "two-axle-truck", "engine": {}})


def _non_numeric(info: dict[str, Any], where: str) -> list[str]:
    """The entries of ``info`` (nested dicts too) that are not numbers or numeric arrays."""
    bad = []
    for key, value in info.items():
        if isinstance(value, dict):
            bad += _non_numeric(value, f"{where}.{key}")
        elif key == "final_obs":  # Gymnasium's object array of observations (None: no end)
            assert all(o is None or np.asarray(o).dtype.kind == "f" for o in value), where
        elif np.asarray(value).dtype.kind not in "biuf":
            bad.append(f"{where}[{key!r}] = {value!r}")
    return bad


@pytest.mark.parametrize(
    ("env_id", "config"),
    [(i, FAST) for i in ALL_IDS] + [("vbi/Crossing-v0", {**FAST, **PLATOON})],
    ids=[*ALL_IDS, "vbi/Crossing-v0-platoon"],
)
def test_every_info_entry_is_numeric(env_id, config):
    env = gym.make(env_id, **config)
    _, info = env.reset(seed=0)
    bad = _non_numeric(info, "reset")
    _, _, _, _, info = env.step(actions(env))
    bad += _non_numeric(info, "step")
    for mode in ("SameStep", "NextStep", "Disabled"):
        venv = make_vec(env_id, autoreset_mode=mode, max_episode_steps=2, **config)
        _, info = venv.reset(seed=0)
        bad += _non_numeric(info, f"{mode}.reset")
        for step in range(3):  # past an episode end and, for NextStep, its reset step
            _, _, _, _, info = venv.step(actions(venv))
            bad += _non_numeric(info, f"{mode}.step{step}")
            if mode == "SameStep" and step == 1:
                assert "final_info" in info
    assert not bad, bad


@pytest.mark.parametrize("env_id", ACTUATOR_IDS)
def test_the_road_class_is_a_numeric_index(env_id):
    venv = make_vec(env_id, 3)
    _, info = venv.reset(seed=0, options={"road": ["smooth", "B", "H"]})
    assert "road_class" not in info
    assert info["road_class_index"].dtype == np.int64
    assert [ROAD_CLASSES[i] for i in info["road_class_index"]] == ["smooth", "B", "H"]
    _, info = gym.make(env_id, **FAST).reset(seed=0, options={"road": "C"})
    assert ROAD_CLASSES[info["road_class_index"]] == "C"


def test_a_numerical_failure_leaves_no_all_none_entry_in_same_step_mode(monkeypatch):
    """The returned info is the new episodes': its error entry goes with the failure."""
    from vbi_env.core.simulator import Simulator

    venv = make_vec("vbi/Braking-v0", autoreset_mode="SameStep")
    venv.reset(seed=0)
    venv.step(actions(venv))
    original, calls = Simulator.advance, []

    def advance(self, *args, **kwargs):
        calls.append(1)
        if len(calls) == 1:
            self.w_prev[[0], 0] = np.nan
        return original(self, *args, **kwargs)

    monkeypatch.setattr(Simulator, "advance", advance)
    _, _, _, truncated, info = venv.step(actions(venv))
    assert truncated.tolist() == [True, False]
    assert "numerical_error" not in info and "_numerical_error" not in info
    assert "NonFiniteStateError" in info["final_info"]["numerical_error"][0]


# ---------------------------------------------------------------- torchrl
@pytest.fixture(scope="module")
def torchrl():
    pytest.importorskip("torch")
    return pytest.importorskip("torchrl")


@pytest.mark.parametrize("env_id", ALL_IDS)
def test_torchrl_gym_env_of_every_id(torchrl, env_id):
    from torchrl.envs import GymEnv
    from torchrl.envs.utils import check_env_specs

    env = GymEnv(env_id, **FAST)  # passes frameskip=1: dropped on the TypeError
    check_env_specs(env)
    assert env.rollout(4)["next", "observation"].shape[0] == 4
    env.close()


@pytest.mark.parametrize("mode", ["SameStep", "Disabled"])
@pytest.mark.parametrize("env_id", ALL_IDS)
def test_torchrl_on_the_native_vector_env(torchrl, env_id, mode):
    from torchrl.envs import GymWrapper
    from torchrl.envs.utils import check_env_specs

    env = GymWrapper(make_vec(env_id, autoreset_mode=mode, max_episode_steps=3))
    if mode == "Disabled":
        env = env.auto_register_info_dict()  # SameStep: registered by torchrl itself
    check_env_specs(env)
    rollout = env.rollout(8, break_when_any_done=False)  # two episode ends per sub-env
    assert rollout.batch_size == (2, 8)
    assert rollout["next", "done"].any()
    keys = set(rollout["next"].keys())
    assert {"daf", "speed", "time"} <= keys
    if env_id in ACTUATOR_IDS:
        assert "road_class_index" in keys
    env.close()


def test_torchrl_gym_env_with_num_envs(torchrl):
    """``GymEnv(id, num_envs=n)``: gymnasium's AsyncVectorEnv of single envs (subprocesses)."""
    from torchrl.envs import GymEnv
    from torchrl.envs.utils import check_env_specs

    # workers may be spawned: the "vbi_env:" prefix imports the package, which registers the ids
    env = GymEnv("vbi_env:vbi/SpeedControl-v1", num_envs=2, **FAST)
    try:
        check_env_specs(env)
    finally:
        env.close()


# ---------------------------------------------------------------- skrl
@pytest.mark.parametrize("vector", [False, True], ids=["single", "vector"])
@pytest.mark.parametrize("env_id", ALL_IDS)
def test_skrl_wraps_every_id(env_id, vector):
    torch = pytest.importorskip("torch")
    wrappers = pytest.importorskip("skrl.envs.wrappers.torch")
    from skrl.envs.wrappers.torch.gymnasium_envs import GymnasiumWrapper

    raw = make_vec(env_id, 3, autoreset_mode="SameStep") if vector else gym.make(env_id, **FAST)
    env = wrappers.wrap_env(raw)  # "auto": from the direct bases of the env's class
    assert isinstance(env, GymnasiumWrapper) and env.num_envs == (3 if vector else 1)
    obs, _ = env.reset()
    assert obs.shape[0] == env.num_envs
    space = env.action_space
    if isinstance(space, gym.spaces.Discrete):
        act = torch.zeros((env.num_envs, 1), dtype=torch.int64)
    else:
        act = torch.zeros((env.num_envs, *space.shape))
    obs, reward, terminated, truncated, _ = env.step(act)
    assert reward.shape == terminated.shape == truncated.shape == (env.num_envs, 1)
    env.close()


def test_skrl_wraps_an_unwrapped_single_env():
    wrappers = pytest.importorskip("skrl.envs.wrappers.torch")
    from skrl.envs.wrappers.torch.gymnasium_envs import GymnasiumWrapper

    env = wrappers.wrap_env(gym.make("vbi/Crossing-v0", **FAST).unwrapped)
    assert isinstance(env, GymnasiumWrapper)


# ---------------------------------------------------------------- rl-zoo3
@pytest.mark.parametrize("algo", ["ppo", "sac"])
def test_rl_zoo3_files_hold_the_v1_benchmark_settings(algo):
    yaml = pytest.importorskip("yaml")
    train_v1 = pytest.importorskip("agents.train_v1")
    table = yaml.safe_load((ROOT / "benchmarks" / "rl_zoo3" / f"{algo}.yml").read_text())
    assert sorted(table) == sorted(ACTUATOR_IDS)  # the v1 ids and their v2 ids
    for env_id in ACTUATOR_IDS:
        hp = dict(table[env_id])
        assert hp.pop("n_envs") == train_v1.N_ENVS[algo]
        assert hp.pop("n_timesteps") == train_v1.BUDGETS[algo]
        assert hp.pop("policy") == "MlpPolicy"
        # rl-zoo3 evaluates these strings (as its own files write them)
        assert eval(hp.pop("normalize")) == {
            "norm_obs": True,
            "norm_reward": algo == "ppo",
            "clip_obs": 10.0,
        }
        hp["policy_kwargs"] = eval(hp["policy_kwargs"])
        assert hp == train_v1.HYPERPARAMETERS[algo]
