"""Numerical guards and env hygiene.

- a genuine blow-up (an overflowing road) stops ``simulate`` with a clear
  ``NonFiniteStateError`` naming the crossing, and ends an env episode with
  ``truncated=True`` and the reason in ``info`` (other sub-envs unaffected, never a NaN);
- a coarse dt warns (vehicle frequency, wheel passing rate, first bridge mode) or is refused;
- reset/step return fresh arrays; invalid actions raise ``ValueError`` and change nothing;
  out-of-range actions are clipped; random episodes never produce a NaN.
"""

from __future__ import annotations

import warnings

import gymnasium as gym
import numpy as np
import pytest

import vbi_env
from vbi_env.config import ConfigError, RoadConfig
from vbi_env.core import DtWarning, NonFiniteStateError, RoadModel, RoadProfile
from vbi_env.envs import task as envs_task
from vbi_env.envs.spec import BRAKING_ID, CROSSING_ID, SPEED_CONTROL_ID, V0_IDS

IDS = V0_IDS
FAST = {
    "bridge": "simply-supported",
    "road": {"class": "A", "harmonics": 16},
    "approach_length": 3.0,
    "decision_interval": 0.2,
}
ROAD = {"class": "B", "harmonics": 8}
#: these tests overflow a state on purpose; numpy's warnings on the way are expected
OVERFLOWS = pytest.mark.filterwarnings(
    "ignore:overflow encountered:RuntimeWarning", "ignore:invalid value encountered:RuntimeWarning"
)


def _profiles(scale_row: int | None = None, scale: float = 1e305) -> list[RoadProfile]:
    model = RoadModel(RoadConfig.coerce(ROAD))
    out = [model.sample(np.random.default_rng(s)) for s in range(2)]
    if scale_row is not None:
        p = out[scale_row]
        out[scale_row] = RoadProfile(p.wavenumbers, p.amplitudes * scale, p.phases)
    return out


# ------------------------------------------------------------------------------------------
# core
# ------------------------------------------------------------------------------------------


@OVERFLOWS
@pytest.mark.parametrize("backend", ["numpy", "auto"])
def test_an_overflowing_crossing_stops_simulate_with_a_clear_error(backend):
    with pytest.raises(NonFiniteStateError, match=r"non-finite state in crossing\(s\) \[1\]") as e:
        vbi_env.simulate("simply-supported", road=ROAD, profiles=_profiles(1), backend=backend)
    assert isinstance(e.value, FloatingPointError)
    assert e.value.crossings.tolist() == [1]
    ok = vbi_env.simulate("simply-supported", road=ROAD, profiles=_profiles(), backend=backend)
    assert np.isfinite(ok.daf_all).all()


# ------------------------------------------------------------------------------------------
# envs
# ------------------------------------------------------------------------------------------


def _overflow_road(monkeypatch, env, rows: set[int] | None = None) -> None:
    """Episodes of ``rows`` of a vector env (every episode of a single env) draw an overflowing
    road: a genuine blow-up of the initial state."""
    u = env.unwrapped
    model = u.task.road_model
    original = type(model).sample

    def sample(self, rng):
        p = original(self, rng)
        hit = rows is None or any(rng is u._rngs[i] for i in rows)
        return RoadProfile(p.wavenumbers, p.amplitudes * 1e305, p.phases) if hit else p

    monkeypatch.setattr(model, "sample", sample.__get__(model))


@OVERFLOWS
@pytest.mark.parametrize("env_id", IDS)
def test_a_blow_up_truncates_the_episode_with_the_reason_in_info(env_id, monkeypatch):
    env = gym.make(env_id, **FAST)
    _overflow_road(monkeypatch, env)
    obs, info = env.reset(seed=0)
    # the overflowing road makes the initial state non-finite: flagged at reset (the
    # observation is the rest state), truncated at the first step, never a NaN
    assert np.all(np.isfinite(obs)) and "initial state" in info["numerical_error"]
    obs, reward, terminated, truncated, info = env.step(env.action_space.sample())
    assert truncated and not terminated and reward == 0.0
    assert "NonFiniteStateError" in info["numerical_error"]
    assert np.all(np.isfinite(obs))
    for key, value in info.items():
        if key != "numerical_error":
            assert np.all(np.isfinite(value)), key
    monkeypatch.undo()  # the next episode is healthy again
    obs, _ = env.reset(seed=1)
    obs, *_, info = env.step(env.action_space.sample())
    assert np.all(np.isfinite(obs)) and "numerical_error" not in info


@OVERFLOWS
@pytest.mark.parametrize("env_id", IDS)
def test_a_blow_up_in_a_vector_env_spares_the_other_sub_envs(env_id, monkeypatch):
    n = 3
    venv = gym.make_vec(env_id, n, vectorization_mode="vector_entry_point", **FAST)
    ref = gym.make_vec(env_id, n, vectorization_mode="vector_entry_point", **FAST)
    _overflow_road(monkeypatch, venv, {1})
    obs, info = venv.reset(seed=5)
    ref.reset(seed=5)
    assert np.all(np.isfinite(obs)) and info["_numerical_error"].tolist() == [False, True, False]
    actions = venv.action_space.sample()
    obs, _, terminated, truncated, info = venv.step(actions)
    r_obs, *_ = ref.step(actions)
    assert truncated.tolist() == [False, True, False] and not terminated.any()
    assert info["_numerical_error"].tolist() == [False, True, False]
    assert np.all(np.isfinite(obs))
    np.testing.assert_allclose(obs[[0, 2]], r_obs[[0, 2]], rtol=1e-6)


# ------------------------------------------------------------------------------------------
# dt checks
# ------------------------------------------------------------------------------------------

STIFF_TRUCK = {
    "axles": [
        {
            "body_mass": 4000.0,
            "axle_mass": 100.0,
            "suspension_stiffness": 1e6,
            "tyre_stiffness": 1.5e7,
            "tyre_damping": 1e3,
        }
    ],
}
#: a short, stiff span: f1 ~ 140 Hz
STIFF_SPAN = {
    "spans": [6.0],
    "youngs_modulus": 2e11,
    "density": 7850.0,
    "area": 1.0,
    "second_moment": 0.4,
    "element_length": 1.0,
}


@pytest.mark.parametrize(
    ("kwargs", "which"),
    [
        ({"vehicle": STIFF_TRUCK, "dt": 2e-3}, "vehicle's highest natural frequency"),
        ({"road": "C", "speed": 40.0, "dt": 2e-3}, "wheel passing rate"),
        (
            {"bridge": STIFF_SPAN, "vehicle": "yang-yau-sprung-mass", "dt": 1e-3},
            "first bridge mode",
        ),
    ],
)
def test_a_coarse_dt_warns_in_simulate_and_in_the_envs(kwargs, which):
    with pytest.warns(DtWarning, match=which):  # the model's check (any backend)
        vbi_env.simulate(**kwargs, record=(), backend="numpy")
    env_kw = {"decision_interval": 0.2, **kwargs}
    with pytest.warns(DtWarning, match=which):
        gym.make(CROSSING_ID, **env_kw)


def test_a_too_coarse_dt_is_refused():
    with pytest.raises(ConfigError, match=r"dt = 0\.005 is not allowed"):
        vbi_env.simulate(vehicle=STIFF_TRUCK, dt=5e-3)


def test_a_coarse_dt_for_the_engine_frequency_warns():
    from vbi_env.presets import vehicle_preset

    truck = {**vehicle_preset("foton-dumper")}
    truck["engine"] = {"amplitude": 1000.0, "frequency": 400.0}
    with pytest.warns(DtWarning, match=r"400 Hz \(the engine excitation frequency"):
        vbi_env.simulate(vehicle=truck, dt=1e-3, record=())
    truck["engine"] = {"amplitude": 1000.0, "frequency": 40.0}  # 25 steps per period
    with warnings.catch_warnings():
        warnings.simplefilter("error", DtWarning)
        vbi_env.simulate(vehicle=truck, dt=1e-3, record=(), road=None)


# ------------------------------------------------------------------------------------------
# fresh arrays, invalid and out-of-range actions, no NaN
# ------------------------------------------------------------------------------------------


def _actions(env_id: str, n: int, batch: int | None = None, seed: int = 0):
    rng = np.random.default_rng(seed)
    if env_id == CROSSING_ID:
        return [0 if batch is None else np.zeros(batch, dtype=int) for _ in range(n)]
    shape = (1,) if batch is None else (batch, 1)
    return [rng.uniform(-1, 1, size=shape).astype(np.float32) for _ in range(n)]


@pytest.mark.parametrize("env_id", IDS)
def test_reset_and_step_return_fresh_arrays(env_id):
    env, twin = gym.make(env_id, **FAST), gym.make(env_id, **FAST)
    obs, info = env.reset(seed=3)
    t_obs, _ = twin.reset(seed=3)
    seen = [obs]
    for a in _actions(env_id, 4):
        obs[:] = 1e9  # scribbling on what was returned changes nothing
        for v in info.values():
            if isinstance(v, np.ndarray):
                v[...] = np.nan
        obs, reward, _, _, info = env.step(a)
        t_obs, t_reward, *_ = twin.step(a)
        np.testing.assert_array_equal(obs, t_obs)
        assert reward == t_reward
        assert not any(np.shares_memory(obs, s) for s in seen)
        seen.append(obs)


@pytest.mark.parametrize("env_id", IDS)
def test_vector_reset_and_step_return_fresh_arrays(env_id):
    n = 2
    make = lambda: gym.make_vec(env_id, n, vectorization_mode="vector_entry_point", **FAST)  # noqa: E731
    venv, twin = make(), make()
    obs, info = venv.reset(seed=3)
    twin.reset(seed=3)
    for a in _actions(env_id, 4, n):
        obs[:] = 1e9
        for v in info.values():
            if isinstance(v, np.ndarray) and v.dtype.kind == "f":
                v[...] = np.nan
        obs, reward, terminated, _, info = venv.step(a)
        t_obs, t_reward, *_ = twin.step(a)
        np.testing.assert_array_equal(obs, t_obs)
        np.testing.assert_array_equal(reward, t_reward)
        reward[:] = np.nan
        terminated[:] = True
        assert not np.shares_memory(obs, venv.unwrapped.task.sim.s)


BAD_ACTIONS = {
    CROSSING_ID: [1, np.array([2]), "go", np.nan, np.zeros(3)],
    SPEED_CONTROL_ID: [np.array([np.nan]), [np.inf], np.zeros(2), "up", 1j, None],
    BRAKING_ID: [np.array([-np.inf]), np.zeros((1, 1, 1)), "brake", [None], {}],
}


@pytest.mark.parametrize("env_id", IDS)
def test_invalid_actions_raise_and_change_nothing(env_id):
    env, twin = gym.make(env_id, **FAST).unwrapped, gym.make(env_id, **FAST).unwrapped
    env.reset(seed=4)
    twin.reset(seed=4)
    acts = _actions(env_id, len(BAD_ACTIONS[env_id]))
    for bad, a in zip(BAD_ACTIONS[env_id], acts, strict=True):
        with pytest.raises(ValueError, match="action"):
            env.step(bad)
        obs, reward, *_ = env.step(a)
        t_obs, t_reward, *_ = twin.step(a)
        np.testing.assert_array_equal(obs, t_obs)
        assert reward == t_reward


@pytest.mark.parametrize("env_id", IDS[1:])
def test_out_of_range_actions_are_clipped_in_single_and_vector_envs(env_id):
    n = 2
    big = [np.array([[40.0], [-9.0]], dtype=np.float32)] * 3
    clipped = [np.array([[1.0], [-1.0]], dtype=np.float32)] * 3
    runs = []
    for acts in (big, clipped):
        venv = gym.make_vec(env_id, n, vectorization_mode="vector_entry_point", **FAST)
        venv.reset(seed=1)
        runs.append([venv.step(a) for a in acts])
    for x, y in zip(*runs, strict=True):
        np.testing.assert_array_equal(x[0], y[0])
        np.testing.assert_array_equal(x[1], y[1])
    env = gym.make(env_id, **FAST)
    env.reset(seed=1)
    a = env.step(np.array([1e30], dtype=np.float64))[0]
    env.reset(seed=1)
    b = env.step(np.array([1.0]))[0]
    np.testing.assert_array_equal(a, b)


@pytest.mark.parametrize("env_id", IDS)
@pytest.mark.parametrize(
    "extra",
    [
        {"contact": "unilateral", "road": {"class": "E", "harmonics": 16}},
        {"initial_state": "logic-control", "interaction": True},
        {"integrator": "rk-merson", "rk_rtol": 1e-4, "modes": 2, "max_episode_time": 0.4},
    ],
    ids=["unilateral-rough", "logic-control", "rk-merson"],
)
def test_random_episodes_never_produce_a_nan(env_id, extra):
    kw = {**FAST, "max_episode_time": 1.0, **extra}
    env = gym.make(env_id, **kw)
    rng = np.random.default_rng(0)
    for ep in range(2):
        obs, info = env.reset(seed=ep)
        done = False
        while not done:
            if env_id == CROSSING_ID:
                a = 0
            else:
                a = np.array([rng.choice([-1.0, 1.0, rng.uniform(-1, 1)])], dtype=np.float32)
            obs, reward, terminated, truncated, info = env.step(a)
            assert np.all(np.isfinite(obs)) and np.isfinite(reward)
            for key, value in info.items():
                assert np.all(np.isfinite(value)), key
            assert "numerical_error" not in info
            done = terminated or truncated


def test_dt_warning_is_raised_once_per_construction_not_per_step():
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        env = gym.make(CROSSING_ID, road="C", speed=40.0, dt=2e-3, decision_interval=0.2)
        env.reset(seed=0)
        for _ in range(3):
            env.step(0)
    assert sum(issubclass(w.category, DtWarning) for w in caught) == 1


@OVERFLOWS
def test_same_step_autoreset_into_a_doomed_episode_reports_it(monkeypatch):
    n = 2
    venv = gym.make_vec(
        BRAKING_ID,
        n,
        vectorization_mode="vector_entry_point",
        autoreset_mode="SameStep",
        **FAST,
    )
    _overflow_road(monkeypatch, venv, {1})
    venv.reset(seed=0)
    obs, _, _, truncated, info = venv.step(np.zeros((n, 1)))
    assert truncated.tolist() == [False, True] and np.all(np.isfinite(obs))
    assert info["final_info"]["_numerical_error"].tolist() == [False, True]
    # the new episode of row 1 cannot run either: its reset info says so
    assert info["_numerical_error"].tolist() == [False, True]
    assert "initial state" in info["numerical_error"][1]


def test_numba_rows_advance_past_a_non_finite_row():
    """The compiled kernel must advance rows [0, 2] even though row 1 is non-finite."""
    from vbi_env.core import Simulator, build_model, build_road, kernels

    if not kernels.AVAILABLE:
        pytest.skip("numba not installed")
    road = build_road(None)
    sim = Simulator(build_model(solver={"backend": "numba"}), road, 3, x_min=-10, x_max=60)
    sim.reset([road.sample(np.random.default_rng(i)) for i in range(3)], 0.0, 10.0)
    sim.T[1] = np.nan
    sim.advance(5, rows=[0, 2])
    assert sim.step.tolist() == [5, 0, 5]
    assert np.all(np.isfinite(sim.s[[0, 2]]))
    with pytest.raises(NonFiniteStateError) as err:
        sim.advance(5, rows=[1, 2])
    assert err.value.crossings == [1]


def test_an_observation_that_overflows_float32_truncates(monkeypatch):
    """A finite float64 state whose scaled observation overflows float32 ends the episode;
    the observation stays finite."""
    env = gym.make(SPEED_CONTROL_ID, **FAST)
    model = env.unwrapped.task.road_model
    original = type(model).sample

    def sample(self, rng):
        p = original(self, rng)
        return RoadProfile(p.wavenumbers, p.amplitudes * 1e40, p.phases)

    monkeypatch.setattr(model, "sample", sample.__get__(model))
    obs, info = env.reset(seed=0)
    assert np.all(np.isfinite(obs)) and "numerical_error" not in info
    obs, reward, _, truncated, info = env.step(np.array([0.0]))
    assert truncated and np.all(np.isfinite(obs)) and np.isfinite(reward)
    assert "float32" in info["numerical_error"]


def test_long_decision_intervals_are_advanced_in_pieces(monkeypatch):
    """Decisions longer than MAX_ADVANCE_STEPS go to the core in pieces (bounded work
    arrays) with the same result."""
    kw = {**FAST, "decision_interval": 0.5, "dt": 1e-4, "road": "smooth"}
    assert envs_task.MAX_ADVANCE_STEPS < 0.5 / 1e-4  # 5000 steps: three pieces
    runs = []
    for limit in (envs_task.MAX_ADVANCE_STEPS, 10**9):
        monkeypatch.setattr(envs_task, "MAX_ADVANCE_STEPS", limit)
        env = gym.make(BRAKING_ID, **kw)
        env.reset(seed=0)
        runs.append([env.step(np.array([0.3])) for _ in range(2)])
    for a, b in zip(*runs, strict=True):
        np.testing.assert_allclose(a[0], b[0], rtol=1e-9, atol=1e-9)
        assert a[1] == pytest.approx(b[1], rel=1e-9, abs=1e-12)
