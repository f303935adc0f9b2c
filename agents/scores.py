"""v1 scores: the normalised episode score and its aggregates with bootstrap confidence intervals.

Per test episode e the normalised score of a return R is

    s = (R - R_const(e)) / (R_oracle(e) - R_const(e)),

with R_const(e) the return of the best single constant speed (chosen on the validation seeds)
on episode e and R_oracle(e) the oracle's (:mod:`agents.oracle`): 0 = the best single constant
speed, 1 = the oracle. The oracle is never below the hindsight best constant speed, which is
never below the single one, so the gap is >= 0; a gap below :data:`MIN_GAP` (the oracle found
nothing better on that episode) is replaced by :data:`MIN_GAP`.

Aggregates: a score matrix has one row per (training seed, episode index within its road
class) and one column per road class (the strata); the interquartile mean (IQM, the mean of the
middle 50 % of all scores, ``scipy.stats.trim_mean(x, 0.25)``) and the mean, each with its 95 %
stratified-bootstrap percentile confidence interval: rows are resampled with replacement within
each road class, so the interval covers training seeds x episodes. These are the statistics of
Agarwal et al. (2021), "Deep RL at the edge of the statistical precipice", and of their
``rliable`` package (``metrics.aggregate_iqm``, ``library.get_interval_estimates``), computed
here with numpy: rliable 1.2 requires ``arch < 8``, whose 7.x releases fail to import beside
pandas 3, and it draws its resamples from numpy's global generator; this is the same estimator
on a seeded generator of its own (``tests/agents/test_v1_scores.py`` checks it against rliable
where rliable imports).
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np
from scipy.stats import trim_mean

__all__ = [
    "MIN_GAP",
    "aggregate",
    "condition_normalised_score",
    "normalised_score",
    "paired_gains",
    "ranking_agreement",
    "score_matrix",
]

#: smallest oracle-over-constant return gap used as the denominator (return units)
MIN_GAP = 1e-6


def normalised_score(returns: np.ndarray, constant: np.ndarray, oracle: np.ndarray) -> np.ndarray:
    """Normalised scores (0 = best single constant speed, 1 = oracle) of episode returns.

    Parameters
    ----------
    returns : numpy.ndarray
        (..., n) returns of the scored policy (dimensionless), the last axis the episodes.
    constant, oracle : numpy.ndarray
        (n,) returns of the best single constant speed and of the oracle on the same episodes.

    Returns
    -------
    numpy.ndarray
        ``(returns - constant) / max(oracle - constant, MIN_GAP)``, the shape of ``returns``.
    """
    constant = np.asarray(constant, dtype=float)
    gap = np.maximum(np.asarray(oracle, dtype=float) - constant, MIN_GAP)
    return (np.asarray(returns, dtype=float) - constant) / gap


def condition_normalised_score(
    returns: np.ndarray,
    conditions: np.ndarray,
    constant: np.ndarray,
    oracle: np.ndarray,
) -> np.ndarray:
    """Scores normalised per condition (0 = best single constant, 1 = oracle), not per episode.

    Each episode's return is normalised with its condition's mean reference returns (a
    condition: a task x road class), as per-game normalisation is done in Atari / rliable
    practice: s = (R - mean R_const(c)) / (mean R_oracle(c) - mean R_const(c)). Within a
    condition the map is one increasing affine function, so a higher mean return never gives
    a lower mean score, and the denominator is a mean gap, not one episode's (per-episode gaps
    down to 0.06 and 0.009 made the v1 per-episode scores ill-conditioned).

    Parameters
    ----------
    returns : numpy.ndarray
        (..., n) returns of the scored policy (dimensionless), the last axis the episodes.
    conditions : numpy.ndarray
        (n,) the condition of each episode (any hashable labels, e.g. road classes).
    constant, oracle : numpy.ndarray
        (n,) returns of the best single constant speed and of the oracle on the same episodes.

    Returns
    -------
    numpy.ndarray
        The shape of ``returns``.

    Raises
    ------
    ValueError
        If the shapes disagree, or a condition's mean oracle return does not exceed its mean
        constant return by :data:`MIN_GAP` (the reference does not bound anything there).
    """
    returns = np.asarray(returns, dtype=float)
    conditions = np.asarray(conditions)
    constant = np.asarray(constant, dtype=float)
    oracle = np.asarray(oracle, dtype=float)
    n = returns.shape[-1]
    if not (conditions.shape == constant.shape == oracle.shape == (n,)):
        raise ValueError(
            f"conditions, constant and oracle must have shape ({n},), the episodes of returns: "
            f"got {conditions.shape}, {constant.shape}, {oracle.shape}"
        )
    low, gap = np.empty(n), np.empty(n)
    for c in np.unique(conditions):
        mask = conditions == c
        lo, hi = constant[mask].mean(), oracle[mask].mean()
        if not hi - lo >= MIN_GAP:
            raise ValueError(
                f"condition {c.item()!r}: mean oracle return {hi:.6g} does not exceed the mean "
                f"constant return {lo:.6g} (by >= {MIN_GAP:g}): no scale to normalise with"
            )
        low[mask], gap[mask] = lo, hi - lo
    return (returns - low) / gap


def score_matrix(scores: np.ndarray, roads: Sequence[str], order: Sequence[str]) -> np.ndarray:
    """Arrange (runs, n_episodes) scores as (runs x episodes per road, road classes).

    ``roads`` gives the road class of each episode; every class of ``order`` must hold the
    same number of episodes.
    """
    scores = np.atleast_2d(np.asarray(scores, dtype=float))
    roads = np.asarray(roads)
    cols = [scores[:, roads == r].reshape(-1) for r in order]
    if len({len(c) for c in cols}) != 1 or not len(cols[0]):
        raise ValueError(f"every road class of {list(order)} needs the same number of episodes")
    return np.stack(cols, axis=1)


def _iqm(x: np.ndarray) -> np.ndarray:
    """Interquartile mean over the last axis (the middle 50 %: a 25 % trimmed mean)."""
    return trim_mean(x, 0.25, axis=-1)


def aggregate(matrix: np.ndarray, reps: int, seed: int = 0) -> dict[str, float]:
    """IQM and mean of a score matrix with 95 % stratified-bootstrap CIs (module docstring).

    Parameters
    ----------
    matrix : numpy.ndarray
        (rows, strata) scores (:func:`score_matrix`).
    reps : int
        Bootstrap resamples.
    seed : int
        Seed of the bootstrap's own generator: the same inputs, the same CIs.

    Returns
    -------
    dict
        ``iqm``, ``iqm_lo``, ``iqm_hi``, ``mean``, ``mean_lo``, ``mean_hi``.
    """
    x = np.asarray(matrix, dtype=float)
    rows, strata = x.shape
    rng = np.random.default_rng(seed)
    picks = rng.integers(0, rows, size=(int(reps), rows, strata))  # rows drawn per stratum
    resampled = np.take_along_axis(x[None, :, :], picks, axis=1).reshape(int(reps), -1)
    estimates = {"iqm": _iqm(resampled), "mean": resampled.mean(axis=1)}
    out = {"iqm": float(_iqm(x.ravel())), "mean": float(x.mean())}
    for name, values in estimates.items():
        lo, hi = np.percentile(values, [2.5, 97.5])
        out[f"{name}_lo"], out[f"{name}_hi"] = float(lo), float(hi)
    return {k: out[k] for k in ("iqm", "iqm_lo", "iqm_hi", "mean", "mean_lo", "mean_hi")}


def ranking_agreement(rows: Sequence[Mapping[str, Any]]) -> list[dict[str, Any]]:
    """Do two test sets rank the rows alike? Per task, every pair of rows (policy, observation)
    scored on both test seeds whose mean-score CIs are disjoint on *both* sets: ``agree`` is
    True where both sets order the pair the same way (the "all road classes" rows)."""
    shown = [r for r in rows if r["road"] == "all" and r["policy"] != "best-known"]
    seeds = list(dict.fromkeys(r["test_seed"] for r in shown))
    out: list[dict[str, Any]] = []
    if len(seeds) < 2:
        return out
    a_seed, b_seed = seeds[:2]
    for task in dict.fromkeys(r["task"] for r in shown):
        by = {
            s: {
                (r["policy"], r["observation"]): r
                for r in shown
                if r["task"] == task and r["test_seed"] == s
            }
            for s in (a_seed, b_seed)
        }
        keys = sorted(set(by[a_seed]) & set(by[b_seed]))
        for i, k1 in enumerate(keys):
            for k2 in keys[i + 1 :]:
                sides = []
                for s in (a_seed, b_seed):
                    r1, r2 = by[s][k1], by[s][k2]
                    if r1["score_mean_lo"] > r2["score_mean_hi"]:
                        sides.append(1)
                    elif r2["score_mean_lo"] > r1["score_mean_hi"]:
                        sides.append(-1)
                    else:
                        sides.append(0)
                if 0 not in sides:
                    out.append({"task": task, "pair": (k1, k2), "agree": sides[0] == sides[1]})
    return out


def paired_gains(
    episodes: Sequence[Mapping[str, Any]], reference: str = "best-constant", reps: int = 2000
) -> list[dict[str, Any]]:
    """Each row's mean return gain over a reference row on the same episodes, with a 95 % CI.

    ``episodes``: per-episode rows (``task``, ``test_seed``, ``seed``, ``policy``,
    ``observation``, ``return``), e.g. ``vbi-bench --suite v2 --episodes-out``. The gain of an
    episode is its return minus the reference's on that episode (common random numbers: the
    same road, payload and initial speed), so the between-episode spread cancels; the CI is
    the percentile bootstrap over the (run, episode) gains (a seeded generator of its own).
    Returns one dict per (task, test seed, policy, observation): ``gain``, ``gain_lo``,
    ``gain_hi`` (return units), ``n``.
    """
    ref = {
        (e["task"], str(e["test_seed"]), str(e["seed"])): float(e["return"])
        for e in episodes
        if e["policy"] == reference
    }
    groups: dict[tuple[str, str, str, str], list[float]] = {}
    for e in episodes:
        if e["policy"] in (reference, "best-known"):
            continue
        key = (e["task"], str(e["test_seed"]), str(e["seed"]))
        groups.setdefault((e["task"], str(e["test_seed"]), e["policy"], e["observation"]), [])
        groups[(e["task"], str(e["test_seed"]), e["policy"], e["observation"])].append(
            float(e["return"]) - ref[key]
        )
    rng = np.random.default_rng(0)
    out = []
    for (task, s, policy, mode), gains in groups.items():
        g = np.asarray(gains)
        means = g[rng.integers(0, len(g), size=(int(reps), len(g)))].mean(axis=1)
        lo, hi = np.percentile(means, [2.5, 97.5])
        out.append(
            {
                "task": task,
                "test_seed": s,
                "policy": policy,
                "observation": mode,
                "gain": float(g.mean()),
                "gain_lo": float(lo),
                "gain_hi": float(hi),
                "n": len(g),
            }
        )
    return out
