"""The discount factor of the v2 training recipe, checked against the objective (issue 27 item 2).

The v1 benchmark scores the *undiscounted* episode return. Every decision (0.1 s) of the v1 tasks
costs time, so a discounted return (discount gamma per decision) counts a slow crossing's late
costs less: at gamma = 0.99 (an effective horizon of 100 decisions = 10 s, about one crossing)
holding 3 m/s looks best on ``speed-control`` and the whole ranking of held speeds is the
slowest first, the opposite of the undiscounted one; on ``braking`` it prefers 5 m/s to the
undiscounted best 7 m/s.

:func:`held_speed_rewards` runs every held speed of a grid (through the speed-hold controller
of :mod:`agents.oracle`) on training seeds and keeps the reward of every decision;
:func:`held_speed_ranking` compares the ranking of the mean discounted return of each held
speed with the undiscounted one (Spearman's rank correlation, and the best speed);
:func:`choose_gamma` picks the smallest of :data:`CANDIDATE_GAMMAS` whose ranking of the
suite's grid (``agents.suite_v1.FULL.speeds``) equals the undiscounted one (Spearman = 1) and
whose best speed on the wider :data:`ANALYSIS_SPEEDS` (the set-point range) is the undiscounted
best. On the training seeds 0 ... 31 (:data:`ANALYSIS_SEEDS`) it gives :data:`GAMMAS`
(tests/agents/test_training.py recomputes them and checks that 0.99 fails): 0.9998 on
``speed-control`` (an effective horizon of 5000 decisions against the slowest episode's 313;
the last decision of a 3 m/s crossing still weighs 0.94), 0.9995 on ``braking`` (its slowest
episode 206 decisions). On the wider grid, 0.9998 still swaps 4 of the 153 pairs on
speed-control, all between the extremes (3 or 4 m/s against 17-20 m/s, the worst speeds of the
grid, undiscounted means apart by at most 0.10); 0.999 swaps 9 (up to 0.39 apart), 0.99 swaps
40 (up to 1.75: 3 m/s against 7 m/s). On braking 0.9995 swaps none, 0.99 swaps 6.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np

from agents.experts import hold_action
from agents.rollout_v1 import make_env
from agents.set_point import _task_name
from agents.suite_v1 import FULL

__all__ = [
    "ANALYSIS_SEEDS",
    "ANALYSIS_SPEEDS",
    "CANDIDATE_GAMMAS",
    "GAMMAS",
    "choose_gamma",
    "discounted_returns",
    "held_speed_ranking",
    "held_speed_rewards",
    "spearman",
]

#: the discount per decision of the v2 recipe, per v1 task (:func:`choose_gamma`)
GAMMAS: dict[str, float] = {"speed-control": 0.9998, "braking": 0.9995}
#: the discounts :func:`choose_gamma` tries, in increasing order
CANDIDATE_GAMMAS: tuple[float, ...] = (
    0.99,
    0.995,
    0.998,
    0.999,
    0.9993,
    0.9995,
    0.9998,
    0.9999,
    1.0,
)
#: the training env seeds of the analysis (road class, payload, initial speed their own draws)
ANALYSIS_SEEDS: tuple[int, ...] = tuple(range(32))


def held_speed_rewards(
    task: str,
    seeds: Sequence[int],
    speeds: Sequence[float],
    *,
    config: Mapping[str, Any] | None = None,
    max_steps: int = 20_000,
) -> tuple[np.ndarray, float]:
    """The per-decision rewards of every held speed on every episode, as one batch.

    Parameters
    ----------
    task : str
        A v1 task name or id.
    seeds : sequence of int
        Env seeds (the road class, payload and initial speed are the seed's own draws).
    speeds : sequence of float
        The held speeds (m/s), through the speed-hold controller of :mod:`agents.oracle`.
    config : mapping, optional
        Env config keys.

    Returns
    -------
    rewards : numpy.ndarray
        (n_seeds, n_speeds, T) rewards per decision, zero after an episode's end.
    dt : float
        The decision interval (s).
    """
    seeds = [int(s) for s in seeds]
    speeds = np.asarray(speeds, dtype=float)
    if not seeds or speeds.size == 0:
        raise ValueError(
            f"seeds = {seeds!r}, speeds = {speeds.tolist()!r} are not allowed: need at least one "
            "of each"
        )
    n, m = len(seeds), speeds.size
    v_set = np.tile(speeds, n)
    venv = make_env(task, n * m, config)
    try:
        dt = float(venv.config.decision_interval)
        _, info = venv.reset(seed=[s for s in seeds for _ in range(m)])
        done = np.zeros(n * m, dtype=bool)
        rows: list[np.ndarray] = []
        for _ in range(max_steps):
            action = hold_action(v_set, info["speed"], venv.action_map).reshape(-1, 1)
            _, reward, term, trunc, info = venv.step(action)
            rows.append(np.where(done, 0.0, reward))
            done |= term | trunc
            if done.all():
                break
        else:
            raise RuntimeError(f"{task}: episodes did not end within {max_steps} steps")
    finally:
        venv.close()
    return np.stack(rows, axis=-1).reshape(n, m, -1), dt


def discounted_returns(rewards: np.ndarray, gamma: float) -> np.ndarray:
    """sum_t gamma^t r_t over the last axis of ``rewards`` (gamma in (0, 1])."""
    if not 0.0 < gamma <= 1.0:
        raise ValueError(f"gamma = {gamma!r} is not allowed: must be in (0, 1]")
    r = np.asarray(rewards, dtype=float)
    return r @ gamma ** np.arange(r.shape[-1], dtype=float)


def spearman(a: Sequence[float], b: Sequence[float]) -> float:
    """Spearman's rank correlation of two sequences (ties: average ranks)."""

    def ranks(x: Sequence[float]) -> np.ndarray:
        x = np.asarray(x, dtype=float)
        order = np.argsort(x, kind="stable")
        r = np.empty(x.size)
        r[order] = np.arange(x.size, dtype=float)
        _, inverse = np.unique(x, return_inverse=True)
        return (np.bincount(inverse, r) / np.bincount(inverse))[inverse]

    ra, rb = ranks(a), ranks(b)
    return float(np.corrcoef(ra, rb)[0, 1])


def held_speed_ranking(rewards: np.ndarray, gammas: Sequence[float]) -> dict[str, Any]:
    """Mean (over episodes) discounted return of each held speed per gamma, and its ranking.

    ``rewards`` as :func:`held_speed_rewards` returns them. Returns ``undiscounted`` (n_speeds,)
    and, per gamma, ``mean`` (n_speeds,), ``spearman`` against the undiscounted means and
    ``same_best`` (the same best held speed).
    """
    plain = discounted_returns(rewards, 1.0).mean(axis=0)
    out: dict[str, Any] = {"undiscounted": plain, "gammas": {}}
    for g in gammas:
        mean = discounted_returns(rewards, g).mean(axis=0)
        out["gammas"][float(g)] = {
            "mean": mean,
            "spearman": spearman(mean, plain),
            "same_best": bool(np.argmax(mean) == np.argmax(plain)),
        }
    return out


#: the grid of the analysis: the suite's grid widened to the set-point range's slow end
ANALYSIS_SPEEDS: dict[str, tuple[float, ...]] = {
    "speed-control": (3.0, 4.0, 5.0, *FULL.speeds["speed-control"], 19.0, 20.0),
    "braking": (2.0, *FULL.speeds["braking"], 16.0),
}


def choose_gamma(
    task: str,
    seeds: Sequence[int] = ANALYSIS_SEEDS,
    candidates: Sequence[float] = CANDIDATE_GAMMAS,
    *,
    config: Mapping[str, Any] | None = None,
) -> tuple[float, dict[str, Any]]:
    """The smallest candidate gamma that ranks held speeds as the undiscounted return does.

    Ranks on ``seeds`` (training env seeds): Spearman = 1 on the suite's grid
    (``FULL.speeds[task]``) and the same best speed on :data:`ANALYSIS_SPEEDS` of the task.
    Returns the gamma (None where no candidate qualifies) and the analysis: ``speeds``,
    ``dt``, ``t_max`` (s, the longest episode) and per grid (``suite``, ``wide``) the
    :func:`held_speed_ranking`.
    """
    name = _task_name(task)
    wide = np.asarray(ANALYSIS_SPEEDS[name])
    suite = np.isin(wide, FULL.speeds[name])
    rewards, dt = held_speed_rewards(name, seeds, wide, config=config)
    live = np.any(rewards != 0.0, axis=(0, 1))
    ranks = {
        "suite": held_speed_ranking(rewards[:, suite], candidates),
        "wide": held_speed_ranking(rewards, candidates),
    }
    chosen = next(
        (
            float(g)
            for g in sorted(candidates)
            if ranks["suite"]["gammas"][float(g)]["spearman"] > 1.0 - 1e-12
            and ranks["wide"]["gammas"][float(g)]["same_best"]
        ),
        None,
    )
    analysis = {
        "speeds": wide.tolist(),
        "dt": dt,
        "t_max": dt * (int(np.flatnonzero(live)[-1]) + 1),
        **ranks,
    }
    return chosen, analysis
