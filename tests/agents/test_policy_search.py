"""Structured policy search (agents/policy_search.py) at a tiny budget."""

from __future__ import annotations

import json

import numpy as np
import pytest

from agents.policy_search import (
    FAMILIES,
    SearchSettings,
    centre_parameters,
    load_policy,
    make_policy,
    run_path,
    train,
)
from agents.rollout_v1 import policy_controller, run_batch

TINY = SearchSettings(generations=3, popsize=4, episodes=6, validation_episodes=1)


def _training_return(task, params, seeds, roads):
    pol = make_policy(task, "onboard", params)
    return run_batch(task, seeds, roads, policy_controller(pol), config={"observation": "onboard"})[
        "return"
    ].mean()


def test_the_search_improves_its_training_objective_over_a_bad_start(tmp_path):
    # a bad start: hold 19 m/s whatever the road (well above the 13.9 m/s limit)
    start = {f"v_{c}": 19.0 for c in "ABCD"} | {"payload_slope": 0.0, "estimation_distance": 20.0}
    rec = train("speed-control", "onboard", 0, TINY, out_dir=tmp_path, start=start)
    curve = rec["curve"]
    assert [c["generation"] for c in curve] == [0, 1, 2, 3]
    assert all(c["wall_s"] >= 0 for c in curve)
    seeds, roads = list(range(100, 116)), list("ABCD") * 4  # training seeds
    assert _training_return("speed-control", rec["best"], seeds, roads) > _training_return(
        "speed-control", start, seeds, roads
    )
    assert rec["best_validation_return"] > curve[0]["validation_return"]


def test_a_run_resumes_and_matches_an_uninterrupted_one(tmp_path):
    short = SearchSettings(generations=2, popsize=3, episodes=4, validation_episodes=1)
    longer = SearchSettings(generations=3, popsize=3, episodes=4, validation_episodes=1)
    train("braking", "onboard", 1, short, out_dir=tmp_path / "a")
    resumed = train("braking", "onboard", 1, longer, out_dir=tmp_path / "a")
    straight = train("braking", "onboard", 1, longer, out_dir=tmp_path / "b")
    drop = ("wall_s",)
    for x, y in zip(resumed["curve"], straight["curve"], strict=True):
        assert {k: v for k, v in x.items() if k not in drop} == {
            k: v for k, v in y.items() if k not in drop
        }
    assert resumed["best"] == straight["best"]


def test_load_policy_round_trips_the_json(tmp_path):
    rec = train("braking", "full", 2, SearchSettings(1, 2, 2, 1), out_dir=tmp_path)
    path = run_path(tmp_path, "braking", "full", 2)
    saved = json.loads(path.read_text(encoding="utf-8"))
    assert saved["best"] == rec["best"] and set(saved["best"]) == set(FAMILIES["braking"])
    pol = load_policy(path)
    again = make_policy("braking", "full", rec["best"])
    seeds, roads = [20_000, 22_500], ["A", "B"]
    a = run_batch("braking", seeds, roads, policy_controller(pol))["return"]
    b = run_batch("braking", seeds, roads, policy_controller(again))["return"]
    np.testing.assert_array_equal(a, b)
    obs = np.zeros((3, 35), np.float32)
    u = pol(obs)
    assert u.shape == (3, 1) and np.all(np.abs(u) <= 1)


def test_bad_search_input_is_refused(tmp_path):
    with pytest.raises(ValueError, match="popsize = 1"):
        SearchSettings(popsize=1)
    with pytest.raises(ValueError, match="validation_episodes = 0"):
        SearchSettings(validation_episodes=0)
    with pytest.raises(ValueError, match="task = 'x'"):
        train("x", "full", 0, TINY)
    with pytest.raises(ValueError, match="seed = -1"):
        train("braking", "full", -1, TINY)
    with pytest.raises(ValueError, match="missing lead"):
        make_policy("braking", "full", {"deceleration": 2, "margin": 0, "release_time": 0.5})
    with pytest.raises(ValueError, match="must be a run's JSON"):
        load_policy(tmp_path / "none.json")


def test_the_uninformed_start_is_the_middle_of_the_bounds() -> None:
    for task, bounds in FAMILIES.items():
        centre = centre_parameters(task)
        assert centre == {k: (lo + hi) / 2 for k, (lo, hi) in bounds.items()}
    with pytest.raises(ValueError, match="task = 'parking'"):
        centre_parameters("parking")
