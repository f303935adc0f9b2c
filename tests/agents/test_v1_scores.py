"""Normalised scores (0 = best single constant speed, 1 = oracle) and their aggregates."""

from __future__ import annotations

import numpy as np
import pytest

from agents.scores import MIN_GAP, aggregate, normalised_score, score_matrix


def test_score_is_zero_for_the_constant_and_one_for_the_oracle():
    rng = np.random.default_rng(1)
    const = -rng.uniform(2, 20, 12)
    oracle = const + rng.uniform(0.01, 3, 12)
    assert np.array_equal(normalised_score(const, const, oracle), np.zeros(12))
    np.testing.assert_allclose(normalised_score(oracle, const, oracle), 1.0, rtol=0, atol=1e-12)
    mid = 0.25 * const + 0.75 * oracle
    np.testing.assert_allclose(normalised_score(mid, const, oracle), 0.75, atol=1e-12)


def test_a_zero_gap_uses_the_floor():
    assert normalised_score(np.array([1.0]), np.array([1.0]), np.array([1.0]))[0] == 0.0
    assert normalised_score(np.array([2.0]), np.array([1.0]), np.array([1.0]))[0] == 1.0 / MIN_GAP


def test_score_matrix_stratifies_by_road():
    scores = np.arange(8.0).reshape(2, 4)  # 2 runs x 4 episodes
    m = score_matrix(scores, ["A", "D", "A", "D"], ["A", "D"])
    assert m.shape == (4, 2)
    assert sorted(m[:, 0]) == [0.0, 2.0, 4.0, 6.0]
    with pytest.raises(ValueError, match="same number of episodes"):
        score_matrix(scores, ["A", "A", "A", "D"], ["A", "D"])


def test_aggregate_matches_direct_statistics():
    rng = np.random.default_rng(0)
    m = rng.normal(0.5, 0.2, (40, 2))
    agg = aggregate(m, reps=300)
    flat = np.sort(m.ravel())
    assert agg["mean"] == pytest.approx(flat.mean(), abs=1e-12)
    assert agg["iqm"] == pytest.approx(flat[20:60].mean(), abs=1e-12)  # the middle 50 %
    for k in ("iqm", "mean"):
        assert agg[f"{k}_lo"] < agg[k] < agg[f"{k}_hi"]
    # the 95 % CI of the mean is near 1.96 sigma / sqrt(n) wide on each side
    half = 0.5 * (agg["mean_hi"] - agg["mean_lo"])
    assert half == pytest.approx(1.96 * m.std() / np.sqrt(m.size), rel=0.3)
    assert aggregate(m, reps=300) == agg  # seeded: reproducible


def test_aggregate_is_rliables_estimator():
    """The IQM and mean equal rliable's, the stratified-bootstrap intervals agree to the
    bootstrap's own noise (different generators: ~0.01 at 2 000 resamples here)."""
    library = pytest.importorskip("rliable.library")
    metrics = pytest.importorskip("rliable.metrics")
    rng = np.random.default_rng(3)
    m = rng.normal(0.4, 0.3, (30, 4))
    ours = aggregate(m, reps=2000)
    assert ours["iqm"] == pytest.approx(metrics.aggregate_iqm(m), abs=1e-12)
    assert ours["mean"] == pytest.approx(metrics.aggregate_mean(m), abs=1e-12)
    try:
        np.random.seed(0)  # noqa: NPY002  (rliable resamples with the global generator)
        _, ci = library.get_interval_estimates(
            {"p": m}, lambda x: np.array([metrics.aggregate_iqm(x)]), reps=2000
        )
    except TypeError:  # rliable 1.2 against arch >= 7 (random_state renamed): cannot compare
        pytest.skip("the installed rliable cannot run its bootstrap with this arch")
    assert ours["iqm_lo"] == pytest.approx(ci["p"][0, 0], abs=0.02)
    assert ours["iqm_hi"] == pytest.approx(ci["p"][1, 0], abs=0.02)


def test_condition_scores_rank_as_the_mean_returns():
    """Issue 27's score test: within a condition, a higher mean return never gives a lower mean
    score; 0 and 1 are the condition's mean constant and oracle returns."""
    from agents.scores import condition_normalised_score

    rng = np.random.default_rng(4)
    roads = np.repeat(["A", "B", "C"], 10)
    constant = rng.normal(-5.0, 1.0, roads.size)
    oracle = constant + rng.uniform(0.01, 2.0, roads.size)  # gaps as small as the v1 table's
    policies = rng.normal(-5.0, 1.5, (200, roads.size))  # 200 policies' returns
    scores = condition_normalised_score(policies, roads, constant, oracle)
    for road in ("A", "B", "C"):
        m = roads == road
        order = np.argsort(policies[:, m].mean(axis=1))
        assert np.all(np.diff(scores[order][:, m].mean(axis=1)) >= 0), road
        ref = condition_normalised_score(np.stack([constant, oracle]), roads, constant, oracle)
        assert ref[0, m].mean() == pytest.approx(0.0, abs=1e-12)
        assert ref[1, m].mean() == pytest.approx(1.0, rel=1e-12)
    # the per-episode score does not rank so: some pair of policies swaps order
    from agents.scores import normalised_score

    per_episode = normalised_score(policies, constant, oracle)
    m = roads == "A"
    means, ep_means = policies[:, m].mean(axis=1), per_episode[:, m].mean(axis=1)
    swapped = (np.subtract.outer(means, means) > 0) & (np.subtract.outer(ep_means, ep_means) < 0)
    assert swapped.any()


def test_condition_scores_refuse_a_reference_that_bounds_nothing():
    from agents.scores import condition_normalised_score

    roads = np.array(["A", "A", "B", "B"])
    constant = np.array([-1.0, -2.0, -1.0, -1.0])
    oracle = np.array([-0.5, -1.5, -1.0, -1.0])  # road B: no gap
    with pytest.raises(ValueError, match="condition 'B'"):
        condition_normalised_score(np.zeros(4), roads, constant, oracle)
    with pytest.raises(ValueError, match="must have shape"):
        condition_normalised_score(np.zeros(3), roads, constant, oracle)
