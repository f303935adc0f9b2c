"""The v2 suite: drawn test sets, the reference ladder, the optimiser, best known, scores, CLI."""

from __future__ import annotations

import numpy as np
import pytest

from agents.bench_v2 import episodes_v2, references_v2, run_suite_v2
from agents.evaluate import main
from agents.references import OnsetProfiles, best_known, ladder, optimise, replay
from agents.rollout_v1 import policy_controller, run_batch
from agents.scores import paired_gains, ranking_agreement
from agents.suite_v1 import SEED_SETS
from agents.suite_v2 import (
    PUBLISHED_TEST_SEED,
    QUICK_V2,
    TASKS_V2,
    TEST_SEED_OFFSET,
    TRAINING_SEEDS_END,
    BudgetV2,
    draw_test_seeds,
)

TINY = BudgetV2(
    roads=("A", "D"),
    test_episodes=1,
    validation_episodes=1,
    speeds={"speed-control": (6.0, 10.0, 14.0), "braking": (4.0, 8.0, 12.0)},
    knots=3,
    population=4,
    generations=2,
    onset_population=4,
    onset_generations=2,
    bootstrap_reps=50,
)


def test_test_seeds_are_drawn_from_s_and_never_meet_training_or_validation() -> None:
    a = draw_test_seeds(PUBLISHED_TEST_SEED, "A", 50)
    assert a == draw_test_seeds(PUBLISHED_TEST_SEED, "A", 50)  # the same S, the same episodes
    assert a[:10] == draw_test_seeds(PUBLISHED_TEST_SEED, "A", 10)  # a prefix of a longer draw
    assert len(set(a)) == 50
    assert min(a) >= TEST_SEED_OFFSET > SEED_SETS["test"] > TRAINING_SEEDS_END
    others = draw_test_seeds(PUBLISHED_TEST_SEED + 1, "A", 50) + draw_test_seeds(
        PUBLISHED_TEST_SEED, "B", 50
    )
    assert not set(a) & set(others)  # another S or another class: other episodes
    # SeedSequence is specified bit for bit: the published episodes are these on any machine
    assert a[0] == TEST_SEED_OFFSET + (
        int(np.random.SeedSequence([PUBLISHED_TEST_SEED, 0]).generate_state(1, np.uint64)[0]) >> 2
    )


@pytest.mark.parametrize(
    ("args", "match"),
    [
        ((-1, "A", 2), "test_seed"),
        ((1.5, "A", 2), "test_seed"),
        ((1, "E", 2), "road"),
        ((1, "A", 0), "episodes"),
        ((True, "A", 2), "test_seed"),
    ],
)
def test_bad_test_set_arguments_are_refused(args, match) -> None:
    with pytest.raises(ValueError, match=match):
        draw_test_seeds(*args)


def test_onset_profile_set_point_is_hold_then_constant_acceleration() -> None:
    p = OnsetProfiles([20.0, 10.0], [0.0, 5.0], [-2.0, 1.0], [8.0, 12.0])
    x = np.array([-10.0, -10.0])
    assert np.array_equal(p.set_point(x), [20.0, 10.0])  # before the onset: hold v0
    x = np.array([50.0, 16.0])  # v^2 = v0^2 + 2 a (x - x_on)
    assert np.allclose(p.set_point(x), [np.sqrt(400.0 - 200.0), np.sqrt(100.0 + 22.0)])
    x = np.array([500.0, 500.0])  # then the final speed, approached from either side
    assert np.array_equal(p.set_point(x), [8.0, 12.0])


def test_best_known_is_the_maximum_and_counts_the_episodes_where_a_policy_won() -> None:
    opt = np.array([1.0, 2.0, 3.0])
    top, beaten = best_known(opt, {"a": np.array([[0.0, 2.5, 3.0], [1.5, 0.0, 0.0]]), "b": opt - 1})
    assert np.array_equal(top, [1.5, 2.5, 3.0])
    assert beaten == {"a": 2, "b": 0}
    with pytest.raises(ValueError, match="episodes"):
        best_known(opt, {"a": np.zeros(2)})


@pytest.mark.parametrize("task", list(TASKS_V2))
def test_the_ladder_and_the_optimiser_are_ordered_on_every_episode(task: str) -> None:
    tid = TASKS_V2[task]
    val, test = episodes_v2(TINY), episodes_v2(TINY, 7)
    rungs = ladder(tid, TINY, val, test)
    hind = rungs["hindsight-constant"]["return"]
    assert np.all(hind >= rungs["best-constant"]["return"])
    assert np.all(hind >= rungs["class-constant"]["return"])
    opt = optimise(
        tid, *test, {"speed": rungs["hindsight_speed"], **rungs["hindsight-constant"]}, TINY
    )
    assert np.all(opt["return"] >= hind)
    assert np.all(opt["knots"][:, 0] == opt["initial_speed"])  # profiles start where the truck is
    # the reported solution replays: its episode gives the reported return
    won = [i for i, f in enumerate(opt["family"]) if f == "onset"]
    for i in won:
        x, a, vf = opt["onset"][i]
        again = run_batch(
            tid,
            test[0][i : i + 1],
            test[1][i : i + 1],
            OnsetProfiles(opt["initial_speed"][i : i + 1], [x], [a], [vf]),
        )
        assert again["return"][0] == pytest.approx(opt["return"][i], rel=1e-6)


def test_scores_rank_as_mean_returns_within_a_condition() -> None:
    def slow(obs):  # a strong brake: another return on every episode
        return -np.ones((len(obs), 1), dtype=np.float32)

    policies = {
        "hold": lambda task, mode: lambda obs: np.zeros((len(obs), 1), np.float32),
        "brake": lambda task, mode: slow,
    }
    rows, episodes, record = run_suite_v2(
        ["speed-control"], policies, observations=["onboard"], budget=TINY, test_seed_list=[3]
    )
    by_road: dict[str, list[dict]] = {}
    for r in rows:
        by_road.setdefault(r["road"], []).append(r)
    for road, group in by_road.items():
        if road == "all":
            continue
        order_r = sorted(group, key=lambda r: r["return_mean"])
        scores = [r["score_mean"] for r in order_r]
        assert scores == sorted(scores), road
    named = {(r["policy"], r["road"]): r for r in rows}
    assert named[("best-constant", "all")]["score_mean"] == pytest.approx(0.0, abs=1e-12)
    assert named[("best-known", "all")]["score_mean"] == pytest.approx(1.0)
    assert all(r["score_mean"] <= 1.0 + 1e-12 for r in rows)  # best known bounds every row
    assert record["tasks"]["speed-control"]["3"]["episodes"] == 2
    assert {e["test_seed"] for e in episodes} == {3}


def test_policies_with_state_are_reset_once_per_batch() -> None:
    calls = []

    class Counting:
        def reset(self, n: int) -> None:
            calls.append(n)

        def __call__(self, obs):
            return np.zeros((len(obs), 1), np.float32)

    run_batch(TASKS_V2["braking"], [1, 2], ["A", "B"], policy_controller(Counting()))
    assert calls == [2]


def test_cli_refuses_bad_test_seeds_before_running(capsys) -> None:
    assert main(["--suite", "v2", "--test-seed", "-3"]) == 2
    assert "test_seed" in capsys.readouterr().err
    assert main(["--suite", "v2", "--test-seed", "5", "--fresh-test-seed", "5"]) == 2
    assert "equals" in capsys.readouterr().err
    assert main(["--suite", "v2", "--observations", "radar"]) == 2
    assert main(["--suite", "v2", "--help"]) == 0
    assert "--test-seed" in capsys.readouterr().out


def test_quick_budget_is_the_documented_one() -> None:
    assert QUICK_V2.roads == ("A", "D")
    assert QUICK_V2.test_episodes == QUICK_V2.validation_episodes == 2


def test_the_optimisers_solutions_replay_and_a_replay_elsewhere_is_bounded() -> None:
    tid = TASKS_V2["braking"]
    refs = references_v2(tid, TINY, [11, 12])
    same = replay(tid, refs[11], refs[11])  # its own episodes: the optimiser's returns again
    np.testing.assert_allclose(same["return"][0], refs[11]["oracle"]["return"], rtol=1e-6)
    other = replay(tid, refs[11], refs[12])  # memorised solutions on unseen episodes
    assert np.all(np.isfinite(other["return"]))
    assert set(refs[11]["optimiser"]["family"]) <= {"hindsight", "hold", "knots", "onset", "rule"}


def test_ranking_agreement_compares_only_pairs_separated_on_both_sets() -> None:
    def row(s, policy, lo, hi):
        return {
            "task": "t",
            "road": "all",
            "test_seed": s,
            "policy": policy,
            "observation": "full",
            "score_mean_lo": lo,
            "score_mean_hi": hi,
        }

    rows = [
        row(1, "a", 0.5, 0.6),
        row(1, "b", 0.0, 0.1),
        row(1, "c", 0.05, 0.55),
        row(2, "a", 0.0, 0.1),
        row(2, "b", 0.5, 0.6),
        row(2, "c", 0.2, 0.3),
    ]
    pairs = ranking_agreement(rows)
    assert [(p["pair"][0][0], p["pair"][1][0], p["agree"]) for p in pairs] == [("a", "b", False)]
    assert ranking_agreement([r for r in rows if r["test_seed"] == 1]) == []


def test_paired_gains_subtract_the_reference_on_each_episode() -> None:
    eps = [
        {"task": "t", "test_seed": 1, "seed": s, "policy": p, "observation": "any", "return": r}
        for s, base in ((1, -5.0), (2, -9.0), (3, -2.0))
        for p, r in (("best-constant", base), ("better", base + 0.25))
    ]
    (g,) = paired_gains(eps, reps=200)
    assert g["policy"] == "better" and g["n"] == 3
    assert g["gain"] == pytest.approx(0.25) and g["gain_lo"] == pytest.approx(0.25)
