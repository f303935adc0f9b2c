"""The v1 references and the end-to-end suite at a tiny size (a few short episodes)."""

from __future__ import annotations

import csv

import numpy as np
import pytest

from agents import bench_v1
from agents.bench_v1 import COLUMNS_V1, references, run_suite, score_policy
from agents.evaluate import main as vbi_bench
from agents.oracle import SpeedProfiles, constant_grid
from agents.rollout_v1 import run_batch
from agents.suite_v1 import Budget, episode_seeds

#: the smallest budget that exercises every step: one road class, one episode per set
TINY = Budget(
    roads=("B",),
    test_episodes=2,
    validation_episodes=1,
    speeds={"speed-control": (10.0, 13.0), "braking": (6.0, 9.0)},
    population=3,
    generations=2,
    knots=3,
    bootstrap_reps=50,
)


@pytest.fixture(scope="module")
def braking_refs():
    return references("braking", TINY)


def test_references_are_ordered_by_construction(braking_refs):
    r = braking_refs
    const, hind, oracle = (np.asarray(r[k]["return"]) for k in bench_v1.REFERENCES)
    assert np.all(hind >= const)  # the single speed is one of the grid's
    assert np.all(oracle >= hind)  # the oracle starts from the hindsight constant
    assert r["best_speed"] in TINY.speeds["braking"]
    assert r["seeds"] == episode_seeds("test", "B", 2)
    assert np.asarray(r["oracle_knots"]).shape == (2, TINY.knots)


def test_a_constant_profile_reproduces_the_grid(braking_refs):
    """The oracle's profile controller with equal knots is the held-speed reference."""
    r = braking_refs
    seeds, roads = r["seeds"], r["roads"]
    grid = constant_grid("braking", seeds, roads, TINY.speeds["braking"])
    v = np.asarray(r["hindsight_speed"])
    again = run_batch("braking", seeds, roads, SpeedProfiles(np.repeat(v[:, None], 3, axis=1)))
    np.testing.assert_allclose(again["return"], np.asarray(r["hindsight-constant"]["return"]))
    np.testing.assert_allclose(grid["return"].max(axis=1), again["return"])


def test_scores_of_the_references_are_zero_and_one(braking_refs):
    _, episodes = bench_v1._rows(
        "braking",
        "oracle",
        "any",
        {k: np.asarray(v)[None] for k, v in braking_refs["oracle"].items()},
        braking_refs,
        TINY,
        braking_refs["config_hash"],
    )
    assert all(e["score"] == pytest.approx(1.0, abs=1e-12) for e in episodes)
    _, episodes = bench_v1._rows(
        "braking",
        "best-constant",
        "any",
        {k: np.asarray(v)[None] for k, v in braking_refs["best-constant"].items()},
        braking_refs,
        TINY,
        braking_refs["config_hash"],
    )
    assert all(e["score"] == 0.0 for e in episodes)


def test_score_policy_scores_a_callable(braking_refs):
    rows, episodes = score_policy(
        [bench_v1.hold, bench_v1.hold], "braking", observation="onboard", refs=braking_refs
    )
    assert [r["road"] for r in rows] == ["B", "all"]
    assert rows[-1]["runs"] == 2 and rows[-1]["episodes"] == 2 and len(episodes) == 4
    for r in rows:
        assert set(COLUMNS_V1) <= set(r)
        assert r["env_id"] == "vbi/Braking-v1" and len(r["config_hash"]) == 16
        assert r["git_commit"] and r["package_version"]
    with pytest.raises(ValueError, match="observation 'camera'"):
        score_policy(bench_v1.hold, "braking", observation="camera", refs=braking_refs)
    with pytest.raises(ValueError, match="shape"):
        score_policy(lambda obs: np.zeros((1, 1)), "braking", refs=braking_refs)


def test_suite_v1_quick_end_to_end(tmp_path, monkeypatch, capsys):
    """``vbi-bench --suite v1 --quick`` through the v0 entry point, at the tiny budget."""
    monkeypatch.setattr(bench_v1, "QUICK", TINY)
    out = tmp_path / "r.csv"
    code = vbi_bench(
        [
            "--suite",
            "v1",
            "--quick",
            "--tasks",
            "speed-control",
            "--observations",
            "full",
            "--policy",
            "hold",
            "--policy",
            "agents.bench_v1:hold",
            "--out",
            str(out),
            "--plot",
            str(tmp_path / "p.png"),
        ]
    )
    assert code == 0
    rows = list(csv.DictReader(out.open()))
    assert {r["policy"] for r in rows} == {*bench_v1.REFERENCES, "hold", "agents.bench_v1:hold"}
    hold = {r["policy"]: r["score_mean"] for r in rows if r["road"] == "all"}
    assert hold["hold"] == hold["agents.bench_v1:hold"]  # the same callable twice
    assert (tmp_path / "p.png").stat().st_size > 0
    assert "Per road class" in capsys.readouterr().out


def test_run_suite_rows_per_condition(braking_refs, monkeypatch):
    # the references of this task and budget are the module fixture's (computed once:
    # ``references`` is deterministic, and its results are the tests above's)
    real = bench_v1.references

    def known(task, budget, **kw):
        return braking_refs if (task, budget) == ("braking", TINY) else real(task, budget, **kw)

    monkeypatch.setattr(bench_v1, "references", known)
    rows, _, record = run_suite(["braking"], {"hold": bench_v1.hold}, budget=TINY)
    keys = {(r["observation"], r["policy"], r["road"]) for r in rows}
    for obs in ("full", "onboard"):
        assert (obs, "hold", "B") in keys and (obs, "hold", "all") in keys
    for ref in bench_v1.REFERENCES:
        assert ("any", ref, "B") in keys
    assert record["budget"]["population"] == TINY.population
