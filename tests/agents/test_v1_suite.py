"""The v1 suite's protocol: disjoint seed sets, config hash, provenance, plug-in loading."""

from __future__ import annotations

import itertools
import json

import numpy as np
import pytest

from agents.bench_v1 import REFERENCES
from agents.evaluate import main
from agents.plugin import load_callable
from agents.suite_v1 import (
    FULL,
    QUICK,
    ROADS,
    SEED_SETS,
    SEEDS_PER_ROAD,
    canonical_json,
    config_hash,
    episode_seeds,
    provenance,
    task_id,
)


def test_seed_sets_are_disjoint_at_their_largest():
    sets = {
        split: {s for road in ROADS for s in episode_seeds(split, road, SEEDS_PER_ROAD)}
        for split in SEED_SETS
    }
    for a, b in itertools.combinations(sets, 2):
        assert not sets[a] & sets[b], (a, b)
    # the roads of one set do not share seeds either
    test = [set(episode_seeds("test", r, SEEDS_PER_ROAD)) for r in ROADS]
    assert sum(len(s) for s in test) == len(set().union(*test))


def test_the_budgets_fit_the_seed_sets():
    for budget in (FULL, QUICK):
        assert set(budget.roads) <= set(ROADS)
        assert max(budget.test_episodes, budget.validation_episodes) <= SEEDS_PER_ROAD
        assert budget.population >= 2 and budget.generations >= 1 and budget.knots >= 2


@pytest.mark.parametrize(
    "args, match",
    [
        (("test", "Z", 1), "road 'Z'"),
        (("holdout", "A", 1), "split 'holdout'"),
        (("test", "A", 0), "episodes = 0"),
    ],
)
def test_bad_seed_requests_name_the_value(args, match):
    with pytest.raises(ValueError, match=match):
        episode_seeds(*args)


def test_task_names_and_ids():
    assert task_id("braking") == "vbi/Braking-v1"
    assert task_id("vbi/SpeedControl-v1") == "vbi/SpeedControl-v1"
    with pytest.raises(ValueError, match="not a v1 task"):
        task_id("vbi/Braking-v0")


def test_config_hash_is_canonical_and_sensitive():
    a = {"b": 1.0, "a": [1, 2], "c": {"y": float("inf"), "x": None}}
    b = {"c": {"x": None, "y": float("inf")}, "a": [1, 2], "b": 1.0}
    assert canonical_json(a) == canonical_json(b)
    json.loads(canonical_json(a))  # valid JSON (inf as a string)
    assert config_hash(a) == config_hash(b)
    assert config_hash(a) != config_hash({**a, "b": 1.0 + 1e-12})
    assert len(config_hash(a)) == 16


def test_provenance_names_version_and_commit():
    p = provenance()
    assert set(p) == {"package_version", "git_commit"}
    assert p["git_commit"] == "unknown" or len(p["git_commit"]) == 40


@pytest.mark.parametrize(
    "spec, match",
    [
        ("no_colon", "must be 'module:callable'"),
        ("a:b:c", "must be 'module:callable'"),
        (":f", "must be 'module:callable'"),
        ("surely_not_a_module_xyz:f", "cannot be imported"),
        ("numpy:not_there", "has no attribute 'not_there'"),
        ("numpy:pi", "not a callable"),
    ],
)
def test_bad_plugin_policies_give_clear_errors(spec, match):
    with pytest.raises(ValueError, match=match):
        load_callable(spec)


def test_plugin_loads_a_dotted_callable():
    assert load_callable("numpy:linalg.norm") is np.linalg.norm


def test_cli_refuses_a_bad_policy_before_running(capsys):
    assert main(["--suite", "v1", "--quick", "--policy", "nope"]) == 2
    assert "must be 'module:callable'" in capsys.readouterr().err


def test_the_reference_names():
    assert REFERENCES == ("best-constant", "hindsight-constant", "oracle")
