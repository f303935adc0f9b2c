"""The v1 experts (agents/experts.py) and their calibration (agents/expert_calibration.py)."""

from __future__ import annotations

import json

import numpy as np
import pytest

from agents import oracle
from agents.expert_calibration import (
    calibrate_braking_expert,
    calibrate_speed_control_expert,
    run_rows,
)
from agents.experts import (
    HOLD_TIME,
    SPEED_CONTROL_DATA,
    BrakingExpert,
    EnvView,
    RoughnessEstimator,
    SpeedControlExpert,
    hold_action,
)
from agents.rollout_v1 import make_env, policy_controller, run_batch
from agents.suite_v1 import ROADS, episode_seeds


@pytest.fixture(scope="module")
def views():
    return {
        (t, o): EnvView.for_task(t, o)
        for t in ("braking", "speed-control")
        for o in ("full", "onboard")
    }


def _validation(n: int) -> tuple[list[int], list[str]]:
    seeds, roads = [], []
    for r in ROADS:
        seeds += episode_seeds("validation", r, n)
        roads += [r] * n
    return seeds, roads


def test_hold_action_is_the_references_controller(views):
    am = views["speed-control", "full"].action_map
    assert HOLD_TIME == oracle.HOLD_TIME
    v = np.array([10.0, 10.0, 10.0, 10.0])
    u = hold_action(np.array([10.0, 11.0, 8.0, 30.0]), v, am)
    assert u.dtype == np.float32
    np.testing.assert_allclose(u, [0.0, 1.0 / am.max_acceleration, -2.0 / am.max_deceleration, 1])


def test_the_view_reads_speed_and_position_as_info(views):
    for obs_mode in ("full", "onboard"):
        view = views["braking", obs_mode]
        venv = make_env("braking", 3, {"observation": obs_mode})
        obs, info = venv.reset(seed=[1, 2, 3])
        for _ in range(5):
            obs, *_, info = venv.step(np.zeros((3, 1), np.float32))
        venv.close()
        np.testing.assert_allclose(view.speed(obs), info["speed"], rtol=1e-6)
        np.testing.assert_allclose(view.position(obs), info["position"], rtol=1e-5, atol=1e-5)
        assert (view.payload(obs) is None) == (obs_mode == "onboard")


def _braking_episodes(policy, obs_mode, seeds, roads):
    venv = make_env("braking", len(seeds), {"observation": obs_mode})
    obs, info = venv.reset(seed=seeds, options={"road": roads})
    policy.reset(len(seeds))
    done = np.zeros(len(seeds), dtype=bool)
    while not done.all():
        obs, _, term, trunc, info = venv.step(policy(obs))
        done |= term | trunc
    venv.close()
    return info


def test_the_braking_expert_meets_the_target_on_validation_seeds(views):
    seeds, roads = _validation(2)
    for obs_mode in ("full", "onboard"):
        expert = BrakingExpert.for_env(views["braking", obs_mode])
        info = _braking_episodes(expert, obs_mode, seeds, roads)
        assert info["target_passed"].all()
        v_t = info["speed_at_target"]
        # met within 0.1 m/s, and not braked far below the target (time lost)
        assert np.all(v_t <= 8.1), v_t
        assert np.all(v_t >= 6.5), v_t


def test_the_braking_expert_beats_holding_and_the_best_constant(views):
    seeds, roads = _validation(3)
    expert = BrakingExpert.for_env(views["braking", "onboard"])
    cfg = {"observation": "onboard"}
    ret = run_batch("braking", seeds, roads, policy_controller(expert), config=cfg)["return"]
    hold = run_batch(
        "braking",
        seeds,
        roads,
        policy_controller(lambda o: np.zeros((len(o), 1))),
    )["return"]
    const = oracle.constant_grid("braking", seeds, roads, [8.0])["return"][:, 0]
    assert ret.mean() > hold.mean() + 5.0
    # better than the best constant speed (8 m/s) on most episodes (70.5 % of the 200 of
    # agents/data/braking_expert.json; 7 of these 12)
    assert np.sum(ret > const) >= 6


def test_the_braking_expert_acts_alike_in_both_modes_and_resets_itself(views):
    seeds, roads = _validation(1)
    out = {}
    for obs_mode in ("full", "onboard"):
        expert = BrakingExpert.for_env(views["braking", obs_mode], lead=2.0)
        ctl = policy_controller(expert)
        out[obs_mode] = run_batch("braking", seeds, roads, ctl, config={"observation": obs_mode})
    np.testing.assert_allclose(out["full"]["return"], out["onboard"]["return"], rtol=1e-9)
    # the same object on a second batch, without reset (no hook): the same episodes again
    expert = BrakingExpert.for_env(views["braking", "onboard"], lead=2.0)
    plain = lambda o: expert(o)  # noqa: E731  (hides the reset hook)
    cfg = {"observation": "onboard"}
    first = run_batch("braking", seeds, roads, policy_controller(plain), config=cfg)["return"]
    again = run_batch("braking", seeds, roads, policy_controller(plain), config=cfg)["return"]
    np.testing.assert_allclose(first, out["onboard"]["return"])
    np.testing.assert_allclose(again, first)


def test_bad_expert_input_is_refused(views):
    view = views["braking", "full"]
    with pytest.raises(ValueError, match=r"margin = -1.*>= 0"):
        BrakingExpert(view, margin=-1)
    with pytest.raises(ValueError, match=r"deceleration = 0.*> 0"):
        BrakingExpert(view, deceleration=0)
    with pytest.raises(ValueError, match=r"margin = 9.*< target_speed"):
        BrakingExpert(view, margin=9)
    with pytest.raises(ValueError, match=r"observations of shape \(2, 7\)"):
        BrakingExpert(view)(np.zeros((2, 7), np.float32))
    with pytest.raises(ValueError, match="must be a 'speed-control' env"):
        SpeedControlExpert.for_env(view)
    with pytest.raises(ValueError, match=r"speeds = .* is not allowed"):
        SpeedControlExpert.for_env(views["speed-control", "full"], speeds=[[10.0]])
    with pytest.raises(ValueError, match="estimation_distance = 500"):
        SpeedControlExpert.for_env(views["speed-control", "full"], estimation_distance=500)
    with pytest.raises(ValueError, match="observation = 'x'"):
        EnvView.for_task("braking", "x")


def test_the_estimator_fits_synthetic_cells_and_round_trips():
    rng = np.random.default_rng(0)
    n = 600
    c = rng.integers(0, 4, n)
    p = rng.choice([0.0, 0.5, 1.0], n)
    v = rng.uniform(8, 16, n)
    f = np.column_stack([0.7 * c - 0.5 * p, 0.7 * c]) + 0.3 * np.log(v)[:, None]
    f = f + 0.1 * rng.standard_normal((n, 2))
    est = RoughnessEstimator.fit(f, v, np.array(ROADS)[c], p, (("a",), ("b",)), (0.0, 0.5, 1.0))
    np.testing.assert_allclose(est.speed_slope, 0.3, atol=0.05)
    e = est.estimate(f, v)
    assert np.mean(e["road_index"] == c) > 0.95
    again = RoughnessEstimator.from_dict(json.loads(json.dumps(est.to_dict())))
    for k, x in again.estimate(f, v, p).items():
        np.testing.assert_array_equal(x, est.estimate(f, v, p)[k])
    with pytest.raises(ValueError, match="have no episode"):
        RoughnessEstimator.fit(f[:5], v[:5], np.array(ROADS)[c[:5]], p[:5], (("a",),), (0, 0.5, 1))


def test_the_committed_estimator_beats_chance_on_held_out_training_seeds(views):
    data = json.loads(SPEED_CONTROL_DATA.read_text(encoding="utf-8"))
    assert data["command"].startswith("python -m agents.expert_calibration speed-control")
    seeds, roads = [], []
    for r in ROADS:  # training seeds after the calibration's fit and held-out ones
        s = episode_seeds("training", r, 2500)[2400:2406]
        seeds += s
        roads += [r] * 6
    for obs_mode in ("full", "onboard"):
        expert = SpeedControlExpert.for_env(views["speed-control", obs_mode])
        out = run_rows(
            "speed-control",
            seeds,
            roads,
            expert,
            config={"observation": obs_mode},
            keep=("road_index", "set_speed"),
        )
        truth = np.array([ROADS.index(r) for r in roads])
        assert np.mean(out["road_index"] == truth) > 0.5  # chance: 0.25
        assert np.isin(out["set_speed"], np.asarray(expert.speeds)).all()


def test_the_speed_control_calibration_runs_small():
    rec = calibrate_speed_control_expert(
        training_episodes=12,
        holdout_episodes=2,
        validation_episodes=2,
        speeds=(8.0, 12.0),
        observations=("onboard",),
    )
    mode = rec["modes"]["onboard"]
    assert np.asarray(mode["speeds"]).shape == (4, 3)
    assert set(np.ravel(mode["speeds"])) <= {8.0, 12.0}
    assert rec["best_constant"]["speed"] in (8.0, 12.0)
    assert 0.0 <= mode["accuracy"]["road_class"] <= 1.0
    expert = SpeedControlExpert.for_env(observation="onboard", data=json.loads(json.dumps(rec)))
    assert expert.speeds.shape == (4, 3)


def test_the_braking_calibration_picks_the_grid_best():
    rec = calibrate_braking_expert(
        validation_episodes=1,
        decelerations=(2.0,),
        margins=(0.0, 3.0),
        leads=(3.0,),
        release_times=(0.6,),
    )
    assert set(rec["returns"]) == {"2,0,3,0.6", "2,3,3,0.6"}
    best = max(rec["returns"], key=rec["returns"].get)
    assert ",".join(f"{rec['best'][k]:g}" for k in rec["grid"]) == best
    assert rec["best_return"] == rec["returns"][best]
