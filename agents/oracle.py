"""The v1 references: held speeds, the constant-speed grid, and the per-episode oracle.

"Constant speed" on v1 (the trucks are driven through their actuator, docs/model.md §9.1):
a speed-hold controller requests a = (v_set - v) / :data:`HOLD_TIME` (m/s^2) and turns it into
the action with the env's own ``action_map.to_action`` (clipped to [-1, 1]; the actuator's lags
and jerk limit act on the request). So the truck goes from its initial speed to v_set and holds
it (u = 0 holds the speed exactly, docs/model.md §9.1); the "constant speed" is the held set
point. *Why 1 s:* with the drive lag T = 0.6 s the loop v' = a, T a' = a_req - a has damping
ratio 0.5 sqrt(HOLD_TIME / T) = 0.65: no overshoot worth the name, settled in about 3 s.

The **oracle** of a test episode is an open-loop *speed profile*: the set point v_set(x) is
linear between :attr:`Budget.knots` knots evenly spaced in front-axle position from the start to
the exit (m), held by the same controller; it knows the episode (its seed: road profile, payload
and initial speed), not the deck's response. CMA-ES (``cma``, imported when an oracle runs)
optimises the knot speeds (m/s, bounded to the grid's range) to maximise the episode return,
starting from the hindsight best constant speed (all knots at it, step size :data:`SIGMA0`).
Each generation's candidates of all optimised episodes run as one native vector-env batch,
every candidate of an episode with the episode's seed and road class, so all see the same road.
The oracle's return is the best candidate's, or the hindsight constant's where no candidate
beat it (the search starts there): the oracle is never below the hindsight best constant speed.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np

from agents.experts import HOLD_TIME, hold_action
from agents.rollout_v1 import Batch, run_batch
from agents.suite_v1 import Budget

__all__ = [
    "HOLD_TIME",
    "SIGMA0",
    "SpeedProfiles",
    "constant_grid",
    "optimise_profiles",
]

#: CMA-ES initial step size (m/s)
SIGMA0 = 2.0


class SpeedProfiles:
    """A batch of speed-hold controllers, row i following its own set-point profile.

    Parameters
    ----------
    knots : numpy.ndarray
        (n, K) set-point speeds (m/s); K = 1 holds one speed, K >= 2 are the speeds at K
        positions evenly spaced from the geometry's start to its exit position (linear between).

    Used as ``run_batch(..., control=SpeedProfiles(knots))``: it reads the env's geometry and
    action map from the vector env, then acts on ``info["position"]`` and ``info["speed"]``.
    """

    needs_env = True

    def __init__(self, knots: np.ndarray):
        self.knots = np.atleast_2d(np.asarray(knots, dtype=float))

    def __call__(self, venv: Any):
        g, action_map = venv.geometry, venv.action_map
        k = self.knots
        xs = np.linspace(g.start_position, g.exit_position, k.shape[1])

        def control(obs: np.ndarray, info: Mapping[str, np.ndarray]) -> np.ndarray:
            v = np.asarray(info["speed"], dtype=float)
            if k.shape[1] == 1:
                v_set = k[:, 0]
            else:
                x = np.clip(np.asarray(info["position"], dtype=float), xs[0], xs[-1])
                j = np.clip(np.searchsorted(xs, x, side="right") - 1, 0, len(xs) - 2)
                w = (x - xs[j]) / (xs[j + 1] - xs[j])
                rows = np.arange(len(v))
                v_set = (1.0 - w) * k[rows, j] + w * k[rows, j + 1]
            return hold_action(v_set, v, action_map).reshape(-1, 1)

        return control


def constant_grid(
    task: str,
    seeds: Sequence[int],
    roads: Sequence[str],
    speeds: Sequence[float],
    *,
    config: Mapping[str, Any] | None = None,
) -> dict[str, np.ndarray]:
    """Every held speed of ``speeds`` (m/s) on every episode, as one batch.

    Returns arrays of shape (n_episodes, n_speeds): ``return``, ``daf``, ``travel_time``.
    """
    n, m = len(seeds), len(speeds)
    knots = np.tile(np.asarray(speeds, dtype=float), n).reshape(-1, 1)
    batch = run_batch(
        task, np.repeat(seeds, m), np.repeat(roads, m), SpeedProfiles(knots), config=config
    )
    return {k: batch[k].reshape(n, m) for k in ("return", "daf", "travel_time")}


def optimise_profiles(
    task: str,
    seeds: Sequence[int],
    roads: Sequence[str],
    start_speeds: Sequence[float],
    start: Mapping[str, Sequence[float]],
    budget: Budget,
    bounds: tuple[float, float],
    *,
    config: Mapping[str, Any] | None = None,
    rng_seed: int = 0,
    log: Any = None,
) -> dict[str, np.ndarray]:
    """The oracle of each episode: CMA-ES over its speed profile (see the module docstring).

    Parameters
    ----------
    task : str
        A v1 task name or id.
    seeds, roads : sequence
        The episodes' env seeds and road classes.
    start_speeds : sequence of float
        The hindsight best constant speed of each episode (m/s): the search's start.
    start : mapping
        ``return``, ``daf``, ``travel_time`` of the start (the hindsight constant) per episode.
    budget : Budget
        ``population``, ``generations``, ``knots``.
    bounds : (float, float)
        Lowest and highest knot speed (m/s).
    rng_seed : int
        CMA-ES seed of episode i: ``rng_seed + seed_i`` (reproducible).

    Returns
    -------
    dict
        Per episode: ``return``, ``daf``, ``travel_time`` of the oracle, its ``knots`` (n, K),
        ``improved`` (True where a candidate beat the start) and ``evaluations``.
    """
    import cma  # imports scipy.stats and matplotlib: only when an oracle runs

    n, p, k = len(seeds), budget.population, budget.knots
    lo, hi = bounds
    best = {key: np.asarray(start[key], dtype=float).copy() for key in start}
    best_knots = np.repeat(np.asarray(start_speeds, dtype=float)[:, None], k, axis=1)
    improved = np.zeros(n, dtype=bool)
    strategies = [
        cma.CMAEvolutionStrategy(
            best_knots[i].tolist(),
            SIGMA0,
            {
                "popsize": p,
                "bounds": [lo, hi],
                "seed": int(rng_seed + seeds[i]) % (2**31 - 1) + 1,
                "verbose": -9,
            },
        )
        for i in range(n)
    ]
    for g in range(budget.generations):
        asked = [np.asarray(es.ask()) for es in strategies]
        knots = np.clip(np.concatenate(asked), lo, hi)
        out: Batch = run_batch(
            task, np.repeat(seeds, p), np.repeat(roads, p), SpeedProfiles(knots), config=config
        )
        ret = out["return"].reshape(n, p)
        for i, es in enumerate(strategies):
            es.tell(list(asked[i]), (-ret[i]).tolist())
            j = int(np.argmax(ret[i]))
            if ret[i, j] > best["return"][i]:
                improved[i] = True
                row = i * p + j
                best_knots[i] = knots[row]
                for key in ("return", "daf", "travel_time"):
                    best[key][i] = out[key][row]
        if log is not None:
            log(f"  oracle {task}: generation {g + 1}/{budget.generations}")
    return {
        **best,
        "knots": best_knots,
        "improved": improved,
        "evaluations": np.full(n, p * budget.generations),
    }
