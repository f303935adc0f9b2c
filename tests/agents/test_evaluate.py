"""vbi-bench: the protocol's seeds and metrics, --quick end to end, bad input."""

from __future__ import annotations

import csv
import math
from pathlib import Path

import numpy as np
import pytest
from scipy import stats

from agents.evaluate import main
from agents.metrics import COLUMNS, compare_to_constant_speeds, summarize
from agents.plots import plot_daf_vs_time, plot_trajectories
from agents.registry import (
    DEFAULT_POLICIES,
    TASKS,
    TEST_SEED_START,
    benchmark_seeds,
    check_test_seeds,
    check_train_seeds,
    make_policy,
)
from agents.rollout import run_episodes
from agents.tables import markdown_table

REQUIRED = ("task", "policy", "episodes", "return_mean", "return_ci95", "daf_mean", "daf_p95")


def _read(path: Path) -> list[dict[str, str]]:
    with path.open() as fh:
        return list(csv.DictReader(fh))


def test_quick_runs_end_to_end(tmp_path, capsys):
    out = tmp_path / "results.csv"
    # no time limit here: speed is measured by scripts, not by unit tests (a cold numba cache
    # compiles the kernel inside this call)
    assert main(["--quick", "--out", str(out)]) == 0
    rows = _read(out)
    assert list(rows[0]) == list(COLUMNS)
    assert {(r["task"], r["policy"]) for r in rows} == {
        (t, p) for t in ("speed-control", "braking") for p in DEFAULT_POLICIES
    }
    for r in rows:
        assert int(r["episodes"]) == 8 and int(r["truncated"]) == 0
        assert all(r[c] != "" for c in (*REQUIRED, "travel_time_mean", "lift_off_rate"))
        # the largest monitor's DAF is at least the primary monitor's in every episode
        assert float(r["daf_max_mean"]) >= float(r["daf_mean"])
    # one row recomputed from its episodes (the CSV holds 6 significant digits: rel 1e-5)
    eps = run_episodes(make_policy("rule-based", "braking"), "braking", benchmark_seeds(8))
    (row,) = [r for r in rows if (r["task"], r["policy"]) == ("braking", "rule-based")]
    assert float(row["daf_p95"]) == pytest.approx(np.percentile(eps["daf"], 95), rel=1e-5)
    assert float(row["daf_mean"]) == pytest.approx(eps["daf"].mean(), rel=1e-5)
    assert float(row["return_mean"]) == pytest.approx(eps["return"].mean(), rel=1e-5)
    printed = capsys.readouterr().out
    assert printed.startswith("| task | policy | return (95 % CI) |")
    assert printed.count("| speed-control |") >= len(DEFAULT_POLICIES)


def test_the_same_seeds_give_the_same_numbers():
    policy = make_policy("rule-based", "braking")
    seeds = benchmark_seeds(3)
    assert seeds == [TEST_SEED_START, TEST_SEED_START + 1, TEST_SEED_START + 2]
    a = run_episodes(policy, "braking", seeds)
    b = run_episodes(policy, "braking", seeds)
    for key in a:
        np.testing.assert_array_equal(a[key], b[key], err_msg=key)
    c = run_episodes(policy, "braking", [seeds[0], seeds[2]], batch_size=1)  # single episodes
    np.testing.assert_allclose(c["return"], a["return"][[0, 2]], rtol=1e-9)


def test_metrics_follow_the_protocol():
    eps = run_episodes(make_policy("constant-speed-10", "speed-control"), "speed-control",
                       benchmark_seeds(5))  # fmt: skip
    row = summarize(eps, "vbi/SpeedControl-v0", "constant-speed-10")
    assert row["task"] == "speed-control" and row["episodes"] == 5
    ret = eps["return"]
    half = stats.t.ppf(0.975, 4) * ret.std(ddof=1) / math.sqrt(5)
    assert row["return_ci95"] == pytest.approx(half)
    assert row["daf_p95"] == pytest.approx(np.percentile(eps["daf"], 95))
    assert row["travel_time_mean"] == pytest.approx(eps["travel_time"].mean())
    # 10 m/s over the 101.25 m from the start to the exit, after the initial speed change
    assert 9.5 < row["travel_time_mean"] < 10.6
    assert math.isnan(row["target_met_rate"]) and row["speed_limit_excess_mean"] >= 0
    assert np.all(eps["daf_max"] >= eps["daf"])
    table = markdown_table([row])
    assert "| speed-control | constant-speed-10 |" in table and "over limit" in table


def test_comparison_with_the_constant_speed_front():
    rows = [
        {"task": "braking", "policy": "ppo", "return_mean": -1.0, "return_ci95": 0.1,
         "travel_time_mean": 6.0, "daf_mean": 1.10},
        {"task": "braking", "policy": "constant-speed-8", "return_mean": -2.0,
         "return_ci95": 0.1, "travel_time_mean": 8.0, "daf_mean": 1.20},
    ]  # fmt: skip
    sweep = [
        {"task": "braking", "policy": "constant-speed-12", "return_mean": -7.0,
         "return_ci95": 0.1, "travel_time_mean": 5.0, "daf_mean": 1.30},
    ]  # fmt: skip
    (c,) = compare_to_constant_speeds(rows, sweep)
    assert c["best_constant_speed"] == "constant-speed-8"
    assert c["return_gap"] == pytest.approx(1.0)
    assert c["daf_constant_at_equal_time"] == pytest.approx(1.30 - 0.10 / 3.0)
    assert c["daf_gap_pareto"] == pytest.approx(1.10 - 1.30)


def test_the_figures_are_drawn(tmp_path):
    rows = [
        {"task": "braking", "policy": "rule-based", "travel_time_mean": 6.0, "daf_mean": 1.10,
         "daf_ci95": 0.01},
        {"task": "braking", "policy": "constant-speed-8", "travel_time_mean": 8.0,
         "daf_mean": 1.20, "target_met_rate": 1.0},
    ]  # fmt: skip
    sweep = [
        {"task": "braking", "policy": "constant-speed-12", "travel_time_mean": 5.0,
         "daf_mean": 1.30, "target_met_rate": 0.5},
    ]  # fmt: skip
    plot_daf_vs_time(tmp_path / "daf.png", rows, sweep)
    plot_trajectories(tmp_path / "trajectories.png", {"braking": ["rule-based"]})
    for name in ("daf.png", "trajectories.png"):
        assert (tmp_path / name).read_bytes().startswith(b"\x89PNG")


def test_the_benchmark_tasks_are_the_v0_control_ids():
    # the benchmark of benchmarks/results.csv: a new controlled env id changes it, on purpose
    assert TASKS == {"speed-control": "vbi/SpeedControl-v0", "braking": "vbi/Braking-v0"}


def test_test_seeds_must_not_overlap_the_training_seeds():
    with pytest.raises(ValueError, match=r"test seeds \[0, 1\].*overlap the training seeds"):
        check_test_seeds([0, 1, 10_000])
    with pytest.raises(ValueError, match="overlap the training seeds"):
        benchmark_seeds(10, start=9_995)
    with pytest.raises(ValueError, match="repeat"):
        check_test_seeds([10_000, 10_000])
    with pytest.raises(ValueError, match="overlap the test seeds"):
        check_train_seeds(9_990, 16)
    assert check_test_seeds([10_000], [range(0, 10)]) == [10_000]
    with pytest.raises(ValueError, match="overlap"):
        check_test_seeds([20_005], [range(20_000, 20_010)])


@pytest.mark.parametrize(
    ("argv", "message"),
    [
        (["--policies", "ppo2"], "unknown policy 'ppo2'"),
        (["--tasks", "braking-v1"], "unknown task 'braking-v1'"),
        (["--seeds", "5", "10001"], "test seeds [5] (1 seed(s)) overlap the training seeds"),
        (["--seed-start", "9000", "--episodes", "3"], "overlap the training seeds"),
        (["--episodes", "0"], "episodes = 0 is not allowed"),
        (["--env-config", "{bad"], "is not valid JSON"),
        (["--env-config", '{"sped": 3}'], "unknown key 'sped'"),
        (["--policies", "constant-speed-40", "--tasks", "speed-control"], "speed = 40 m/s"),
        (["--seeds", "10001", "--episodes", "3"], "give either --seeds or --episodes"),
        (["--batch-size", "0"], "--batch-size 0 is not allowed: must be >= 1"),
        (["--threads", "0"], "--threads 0 is not allowed: must be >= 1"),
    ],
)
def test_bad_input_is_named(tmp_path, capsys, argv, message):
    assert main([*argv, "--out", str(tmp_path / "r.csv")]) == 2
    err = capsys.readouterr().err
    assert message in err
    assert not (tmp_path / "r.csv").exists()


def test_missing_model_files_are_named(tmp_path, capsys):
    argv = ["--policies", "sac", "--tasks", "braking", "--model-dir", str(tmp_path), "--quick"]
    assert main(argv) == 2
    err = capsys.readouterr().err
    assert f"model file {tmp_path / 'sac_braking.zip'} not found" in err
    assert "train_speed_agent.py --algo sac --task braking" in err


def test_the_sweep_the_figures_and_the_episodes_from_the_command_line(tmp_path, capsys):
    """--sweep-out, --plot, --trajectories and --episodes-out: one sweep row per constant
    speed of the task, each recomputed from its own episodes, and the comparison printed."""
    from agents.evaluate import SWEEP_SPEEDS

    files = {k: tmp_path / f"{k}.{ext}" for k, ext in
             (("out", "csv"), ("sweep", "csv"), ("episodes", "csv"), ("plot", "png"),
              ("trajectories", "png"))}  # fmt: skip
    argv = ["--tasks", "braking", "--policies", "rule-based", "--episodes", "2",
            "--out", str(files["out"]), "--sweep-out", str(files["sweep"]),
            "--episodes-out", str(files["episodes"]), "--plot", str(files["plot"]),
            "--trajectories", str(files["trajectories"])]  # fmt: skip
    assert main(argv) == 0
    sweep = _read(files["sweep"])
    speeds = SWEEP_SPEEDS["braking"]
    assert [r["policy"] for r in sweep] == [f"constant-speed-{v:g}" for v in speeds]
    assert all(int(r["episodes"]) == 2 and r["task"] == "braking" for r in sweep)
    seeds = benchmark_seeds(2)
    row = sweep[3]
    eps = run_episodes(make_policy(row["policy"], "braking"), "braking", seeds)
    assert float(row["daf_mean"]) == pytest.approx(eps["daf"].mean(), rel=1e-5)
    assert float(row["return_mean"]) == pytest.approx(eps["return"].mean(), rel=1e-5)
    episodes = _read(files["episodes"])
    assert len(episodes) == 2 * (1 + len(speeds))  # the rule-based policy's and the sweep's
    assert {e["policy"] for e in episodes} == {"rule-based", *(r["policy"] for r in sweep)}
    for name in ("plot", "trajectories"):
        assert files[name].read_bytes().startswith(b"\x89PNG")
    # the comparison printed names the sweep's best constant speed by return
    best = max(sweep, key=lambda r: float(r["return_mean"]))["policy"]
    printed = capsys.readouterr().out
    assert "| best constant speed (return) |" in printed
    assert "| braking | rule-based | " in printed and f"| {best} (" in printed
