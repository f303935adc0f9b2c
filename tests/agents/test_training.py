"""agents.training (the v2 recipe) at a tiny size, and agents.discounting's choice of gamma:
a run writes its files and curve, resumes and extends, refuses what is not its own, and
load_policy gives the benchmark's action policy; scripts/train_v2.py refuses bad input."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from agents import discounting, train_v1, training
from agents.learned_v1 import load_runs, run_files
from agents.set_point import SetPointPolicy
from agents.suite_v1 import Budget

SCRIPT = Path(__file__).resolve().parents[2] / "scripts" / "train_v2.py"

TINY = Budget(
    roads=("A",),
    test_episodes=1,
    validation_episodes=1,
    speeds={"speed-control": (10.0, 13.0), "braking": (6.0, 9.0)},
    population=2,
    generations=1,
    knots=2,
    bootstrap_reps=20,
)


@pytest.fixture(scope="module", params=["speed-control", "braking"])
def gamma_analysis(request):
    return request.param, *discounting.choose_gamma(request.param)


def test_the_chosen_gamma_ranks_held_speeds_as_the_objective(gamma_analysis):
    task, chosen, analysis = gamma_analysis
    assert chosen == discounting.GAMMAS[task] == training.hyperparameters("ppo", task)["gamma"]
    suite, wide = analysis["suite"], analysis["wide"]
    assert suite["gammas"][chosen]["spearman"] == pytest.approx(1.0, abs=1e-12)
    assert wide["gammas"][chosen]["same_best"] and wide["gammas"][chosen]["spearman"] > 0.98
    order = np.argsort(-suite["gammas"][chosen]["mean"])
    np.testing.assert_array_equal(order, np.argsort(-suite["undiscounted"]))
    # the v1 recipe's 0.99 does not: another best speed on both tasks
    assert not suite["gammas"][0.99]["same_best"] and not wide["gammas"][0.99]["same_best"]
    assert suite["gammas"][0.99]["spearman"] < 0.98
    if task == "speed-control":  # 0.99 ranks the slowest held speed best, the fastest worst
        speeds = analysis["speeds"]
        mean = wide["gammas"][0.99]["mean"]
        assert speeds[int(np.argmax(mean))] == min(speeds)
        assert speeds[int(np.argmin(mean))] == max(speeds)
        assert wide["gammas"][0.99]["spearman"] < 0.5


def test_discounting_refuses_bad_input():
    with pytest.raises(ValueError, match=r"gamma = 1.5 is not allowed: must be in \(0, 1\]"):
        discounting.discounted_returns(np.zeros((1, 1, 3)), 1.5)
    with pytest.raises(ValueError, match="need at least one"):
        discounting.held_speed_rewards("braking", [], [8.0])
    np.testing.assert_allclose(discounting.discounted_returns(np.ones((2, 3)), 0.5), [1.75, 1.75])


@pytest.fixture()
def tiny(monkeypatch):
    """agents.training with the TINY validation budget, 2 sub-envs and small updates."""
    monkeypatch.setitem(train_v1.VALIDATION_BUDGETS, "quick", TINY)
    monkeypatch.setitem(training.N_ENVS, "ppo", 2)
    monkeypatch.setitem(training.N_ENVS, "sac", 2)
    ppo = {**training.HYPERPARAMETERS["ppo"], "n_steps": 32, "batch_size": 32, "n_epochs": 1}
    sac = {**training.HYPERPARAMETERS["sac"], "learning_starts": 32, "buffer_size": 1000}
    monkeypatch.setitem(training.HYPERPARAMETERS, "ppo", ppo)
    monkeypatch.setitem(training.HYPERPARAMETERS, "sac", sac)
    return training


@pytest.mark.parametrize(("algo", "task"), [("ppo", "speed-control"), ("sac", "braking")])
def test_a_tiny_run_writes_resumes_and_loads(tiny, tmp_path, algo, task):
    pairs, seeds = tiny.check_runs([algo], ["full"], 1)
    run = dict(timesteps=128, eval_every=64, budget="quick", log=lambda _: None)
    (record,) = tiny.train_runs([task], pairs, seeds, tmp_path, **run)
    stem = f"{algo}_{task}_full_s0"
    files, ckpt = run_files(tmp_path, stem), tiny.checkpoint_files(tmp_path, stem)
    assert json.loads(files.record.read_text()) == json.loads(json.dumps(record))
    for f in (files.model, files.vecnormalize, ckpt.model, ckpt.vecnormalize, ckpt.state):
        assert f.exists(), f
    assert ckpt.replay.exists() == (algo == "sac")
    assert record["action"] == "set-point" and record["complete"]
    assert record["gamma"] == discounting.GAMMAS[task]
    assert record["training_env_seeds"] == [0, 1] and record["resumed_at"] == []
    steps = [p["env_steps"] for p in record["learning_curve"]]
    assert steps[0] == 0 and steps[-1] == record["env_steps_done"] >= 128 and len(steps) >= 3
    assert all(p["wall_s"] > 0 for p in record["learning_curve"][1:])
    assert record["best_validation_score"] == max(p["score_mean"] for p in record["learning_curve"])
    # rerun: done, not retrained; a larger budget continues from the checkpoint
    (again,) = tiny.train_runs([task], pairs, seeds, tmp_path, **run)
    assert again == json.loads(json.dumps(record))
    (longer,) = tiny.train_runs([task], pairs, seeds, tmp_path, **{**run, "timesteps": 256})
    assert longer["resumed_at"] == [record["env_steps_done"]]
    assert longer["learning_curve"][: len(steps)] == record["learning_curve"]
    assert longer["env_steps_done"] >= 256 and longer["wall_s"] > record["wall_s"]
    # the benchmark's policy: set point -> action, statistics frozen
    policy = tiny.load_policy(files.model)
    assert isinstance(policy, SetPointPolicy) and policy.record["seed"] == 0
    n_obs = policy.set_point_policy.model.observation_space.shape[0]
    obs = np.zeros((3, n_obs), dtype=np.float32)
    obs[:, -1] = np.array([0.5, 1.0, 2.0])  # 5, 10, 20 m/s
    action = policy(obs)
    assert action.shape == (3, 1) and np.all(np.abs(action) <= 1)
    before = policy.set_point_policy.mean.copy()
    policy(obs + 1.0)
    np.testing.assert_array_equal(policy.set_point_policy.mean, before)
    assert tiny.load_policy(files.record)(obs).shape == (3, 1)


def test_load_policy_refuses_what_is_not_a_v2_run(tmp_path):
    with pytest.raises(ValueError, match="must name a run"):
        training.load_policy(tmp_path / "model.zip")
    with pytest.raises(ValueError, match="do not exist"):
        training.load_policy(tmp_path / "ppo_braking_full_s0.zip")
    v1 = Path(__file__).resolve().parents[2] / "benchmarks" / "v1" / "models"
    if (v1 / "ppo_braking_full_s0.zip").exists():
        with pytest.raises(ValueError, match="must be 'set-point'"):
            training.load_policy(v1 / "ppo_braking_full_s0.zip")
    with pytest.raises(ValueError, match="algo = 'dqn' is not allowed"):
        training.hyperparameters("dqn", "braking")


def test_a_v2_run_is_not_a_v1_run_and_the_reverse(tiny, tmp_path):
    (tmp_path / "ppo_braking_full_s0.json").write_text(json.dumps({"action": None}))
    with pytest.raises(ValueError, match="is not a v2"):
        tiny.train_run("ppo", "braking", "full", 0, 64, 64, {}, tmp_path, lambda _: None)
    assert load_runs(tmp_path / "none", "braking", "full") == {}


@pytest.mark.parametrize(
    ("argv", "match"),
    [
        (["--algos", "dqn"], "'dqn' not allowed"),
        (["--seeds", "40"], "run seeds"),
        (["--tasks", "walk"], "tasks ['walk'] are not allowed"),
        (["--timesteps", "0"], "--timesteps = 0 is not allowed"),
    ],
)
def test_the_command_line_refuses_bad_input(tmp_path, argv, match):
    proc = subprocess.run(
        [sys.executable, str(SCRIPT), *argv, "--out", str(tmp_path / "m")],
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert proc.returncode == 2 and match in proc.stderr
    assert not (tmp_path / "m").exists()
