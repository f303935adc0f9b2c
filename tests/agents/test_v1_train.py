"""agents.train_v1 at a tiny size: a model, a learning curve and a wall time per run; the run
files' names; scripts/train_v1.py's command line (run as a program: tests import no scripts)."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from agents import train_v1
from agents.learned_v1 import RunName, load_runs, parse_run_stem, run_files, run_stem
from agents.suite_v1 import Budget

SCRIPT = Path(__file__).resolve().parents[2] / "scripts" / "train_v1.py"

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


@pytest.fixture()
def tiny(monkeypatch):
    """agents.train_v1 with the TINY validation budget, 2 sub-envs and small updates."""
    monkeypatch.setitem(train_v1.VALIDATION_BUDGETS, "quick", TINY)
    monkeypatch.setitem(train_v1.N_ENVS, "ppo", 2)
    monkeypatch.setitem(train_v1.N_ENVS, "sac", 2)
    ppo = {**train_v1.HYPERPARAMETERS["ppo"], "n_steps": 32, "batch_size": 32, "n_epochs": 1}
    sac = {**train_v1.HYPERPARAMETERS["sac"], "learning_starts": 32, "buffer_size": 1000}
    monkeypatch.setitem(train_v1.HYPERPARAMETERS, "ppo", ppo)
    monkeypatch.setitem(train_v1.HYPERPARAMETERS, "sac", sac)
    return train_v1


@pytest.mark.parametrize("algo", ["ppo", "sac"])
def test_a_tiny_run_writes_model_curve_and_wall_time(tiny, tmp_path, algo):
    pairs, seeds = tiny.check_runs([algo], ["onboard"], 1)
    (record,) = tiny.train_runs(
        ["braking"], pairs, seeds, tmp_path, timesteps=128, eval_every=64, budget="quick"
    )
    files = run_files(tmp_path, f"{algo}_braking_onboard_s0")
    assert json.loads(files.record.read_text()) == json.loads(json.dumps(record))
    assert files.model.exists() and files.vecnormalize.exists()
    steps = [p["env_steps"] for p in record["learning_curve"]]
    assert steps[0] == 0 and steps[-1] == record["env_steps_done"] >= 128
    assert steps == sorted(steps) and len(steps) >= 3
    assert record["wall_s"] > 0 and record["observation"] == "onboard"
    assert record["training_env_seeds"] == [0, 1]
    assert (tmp_path / "validation_braking_quick.json").exists()
    runs = load_runs(tmp_path, "braking", "onboard")  # what vbi-bench --suite v1 --models reads
    assert list(runs) == [algo] and len(runs[algo]) == 1
    n_obs = runs[algo][0].model.observation_space.shape[0]
    action = runs[algo][0](np.zeros((3, n_obs), dtype=np.float32))
    assert action.shape == (3, 1) and np.all(np.abs(action) <= 1)
    assert load_runs(tmp_path, "braking", "full") == {}


def test_the_runs_asked_for():
    assert train_v1.check_runs(None, None, 5) == (list(train_v1.DEFAULT_PAIRS), range(5))
    assert train_v1.check_runs(["sac"], None, 1) == ([("sac", "full")], range(1))
    assert train_v1.check_runs(None, ["onboard"], 2, 3) == ([("ppo", "onboard")], range(3, 5))
    assert train_v1.check_runs(["sac"], ["onboard"], 1)[0] == [("sac", "onboard")]


@pytest.mark.parametrize(
    ("algos", "observations", "seeds", "first", "match"),
    [
        (["dqn"], None, 1, 0, "'dqn' not allowed"),
        (["ppo", "dqn"], None, 1, 0, "'dqn' not allowed"),
        (None, ["pixels"], 1, 0, "'pixels' not allowed"),
        (["sac"], ["onboard", "x"], 1, 0, "'x' not allowed"),
        (["sac"], None, 0, 0, "run seeds"),
        (None, None, 40, 0, "run seeds 0 ... 39"),
        (None, None, 1, -1, "run seeds"),
        (None, None, 1, 20, "below 20000"),
    ],
)
def test_bad_runs_are_refused(algos, observations, seeds, first, match):
    with pytest.raises(ValueError, match=match):
        train_v1.check_runs(algos, observations, seeds, first)


def test_a_run_name_parses_back():
    for parts in [("ppo", "braking", "onboard", 0), ("sac", "speed-control", "full", 17)]:
        stem = run_stem(*parts)
        assert parse_run_stem(stem) == RunName(*parts) and RunName(*parts).stem == stem
    assert run_stem("ppo", "speed-control", "full", 3) == "ppo_speed-control_full_s3"
    for stem in ("ppo_braking_onboard", "ppo_braking_onboard_s0_vecnormalize", "x", ""):
        assert parse_run_stem(stem) is None
    for bad in [
        ("PPO", "braking", "full", 0),
        ("ppo", "brake_2", "full", 0),
        ("ppo", "b", "f", -1),
    ]:
        with pytest.raises(ValueError, match="not allowed"):
            run_stem(*bad)
    files = run_files("m", "ppo_braking_full_s1")
    assert files.model == Path("m/ppo_braking_full_s1.zip")
    assert files.vecnormalize == Path("m/ppo_braking_full_s1_vecnormalize.pkl")
    assert files.record == Path("m/ppo_braking_full_s1.json")


def test_the_command_line_refuses_bad_input(tmp_path):
    for argv in (["--algos", "dqn"], ["--seeds", "40"]):
        proc = subprocess.run(
            [sys.executable, str(SCRIPT), *argv, "--out", str(tmp_path / "m")],
            capture_output=True,
            text=True,
            timeout=120,
        )
        assert proc.returncode == 2 and "train_v1: error:" in proc.stderr, proc.stderr
    assert not (tmp_path / "m").exists()
