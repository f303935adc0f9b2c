"""Does pulsing pay? A full-throttle/full-brake square wave against a constant action.

Issue 14's acceptance: over 20 test seeds, the square wave (actions +1 / -1 alternating every
:data:`HALF_PERIOD` = 0.2 s, 2.5 Hz) changes the mean DAF by at most :data:`BOUND` = 0.03 against
the constant action that gives the same mean travel time, on both v1 tasks (and on their v2
ids, the speed-floor governor's). The v0 tasks are measured for contrast (their quasi-static
load transfer follows the command at once).

The seeds are the v1 suite's test seeds (:func:`seeds_of_check`: ``agents.suite_v1.episode_seeds(
"test", "A", n)``, 30 000 ...), disjoint from the v1 training seeds 0 ... 19 999 (the check
had used 10 000 ... 10 019, the v0 benchmark's test seeds, which lie inside the v1 training
range); every id, v0 included, runs on them, each episode drawing its road class, payload and
initial speed from its seed as the id's defaults do (no pins).

:func:`measure` runs the square wave on the seeds, finds the constant action u* whose mean
travel time (the time of the terminating step) equals the square wave's by bisection
(:func:`matching_constant`), and returns the mean DAF (the primary point's R_D / R_S at the end
of the episode) of both, their difference, and the coasting action's for reference. All
episodes of one policy run as one native vector env (:func:`run`: one sub-env per seed, the
id's default config updated with :data:`OVERRIDES`). :func:`actuator_overrides` replaces the
v1 truck's actuator for an ablation. ``scripts/check_pulsing.py`` is the command line.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping, Sequence
from typing import Any

import gymnasium as gym
import numpy as np
from gymnasium.vector import AutoresetMode

from agents.suite_v1 import ROADS, episode_seeds
from vbi_env.envs import ACTUATOR_IDS, V0_CONTROL_IDS, V1_IDS, V2_IDS

__all__ = [
    "BOUND",
    "HALF_PERIOD",
    "IDS",
    "OVERRIDES",
    "SEEDS",
    "actuator_overrides",
    "constant",
    "exceeds",
    "matching_constant",
    "measure",
    "run",
    "seeds_of_check",
    "square_wave",
]

#: the square wave's half period (s): 2.5 Hz
HALF_PERIOD = 0.2
#: the acceptance bound on the mean-DAF change
BOUND = 0.03
#: test episodes of the acceptance (the benchmark's first test seeds)
SEEDS = 20
#: the ids measured: the v1 tasks, their v2 ids and, for contrast, the v0 control tasks
IDS: tuple[str, ...] = (*V1_IDS, *V2_IDS, *V0_CONTROL_IDS)
#: config overrides of every run, by env id (an ablation; a smaller bridge in the tests)
OVERRIDES: dict[str, dict[str, Any]] = {}

#: a policy of the check: ``policy(step, n)`` -> the (n, 1) actions of decision step ``step``
StepPolicy = Callable[[int, int], np.ndarray]


def seeds_of_check(episodes: int = SEEDS) -> list[int]:
    """The seeds of the check: the first ``episodes`` seeds of the v1 suite's test set.

    ``agents.suite_v1.episode_seeds("test", "A", episodes)``: 30 000, 30 001, ... (the test
    set's first block; the episodes draw their road class themselves), never a training seed
    (0 ... 19 999) nor a validation seed (20 000 ...).
    """
    return episode_seeds("test", ROADS[0], episodes)


def run(env_id: str, seeds: Sequence[int], policy: StepPolicy) -> tuple[np.ndarray, np.ndarray]:
    """Run one episode per seed; ``policy(step, n)`` gives the (n, 1) actions of a step.

    Returns the final DAF and the travel time (s) of each episode; RuntimeError where an
    episode is truncated.
    """
    n = len(seeds)
    venv = gym.make_vec(
        env_id,
        num_envs=n,
        vectorization_mode="vector_entry_point",
        autoreset_mode=AutoresetMode.DISABLED,
        **OVERRIDES.get(env_id, {}),
    )
    try:
        venv.reset(seed=list(seeds))
        done = np.zeros(n, dtype=bool)
        daf = np.zeros(n)
        travel = np.zeros(n)
        k = 0
        while not done.all():
            _, _, term, trunc, info = venv.step(policy(k, n))
            new = (term | trunc) & ~done
            if trunc[new].any():
                raise RuntimeError(
                    f"{env_id}: an episode was truncated: {info.get('numerical_error')}"
                )
            daf[new] = info["daf"][new]
            travel[new] = info["time"][new]
            done |= new
            k += 1
    finally:
        venv.close()
    return daf, travel


def square_wave(interval: float, half_period: float = HALF_PERIOD) -> StepPolicy:
    """Actions +1 for ``half_period`` (s), then -1, ... (decision steps of ``interval``, s)."""
    per_half = round(half_period / interval)

    def policy(k: int, n: int) -> np.ndarray:
        u = 1.0 if (k // per_half) % 2 == 0 else -1.0
        return np.full((n, 1), u, dtype=np.float32)

    return policy


def constant(u: float) -> StepPolicy:
    """The constant action u."""
    return lambda k, n: np.full((n, 1), u, dtype=np.float32)


def matching_constant(
    env_id: str, seeds: Sequence[int], target: float, iterations: int = 14
) -> float:
    """Bisect for the constant action whose mean travel time equals ``target`` (s)."""
    lo, hi = -1.0, 1.0
    t_lo = run(env_id, seeds, constant(lo))[1].mean()
    t_hi = run(env_id, seeds, constant(hi))[1].mean()
    if not min(t_lo, t_hi) <= target <= max(t_lo, t_hi):
        raise RuntimeError(
            f"{env_id}: no constant action gives the mean travel time {target:.3f} s "
            f"(u = -1: {t_lo:.3f} s, u = +1: {t_hi:.3f} s)"
        )
    increasing = t_hi > t_lo
    for _ in range(iterations):
        mid = 0.5 * (lo + hi)
        t_mid = run(env_id, seeds, constant(mid))[1].mean()
        if (t_mid < target) == increasing:
            lo = mid
        else:
            hi = mid
    return 0.5 * (lo + hi)


def measure(
    env_id: str, episodes: int = SEEDS, half_period: float = HALF_PERIOD
) -> dict[str, float]:
    """The square wave against the constant action of the same mean travel time on ``env_id``.

    Returns the mean DAF of the square wave (``daf_wave``), the matching constant action
    (``u``), its mean DAF (``daf_constant``), their difference (``change``), the coasting
    action's mean DAF (``daf_coast``) and the mean travel times (``travel_wave``,
    ``travel_constant``, s) over the first ``episodes`` test seeds (:func:`seeds_of_check`).
    """
    seeds = seeds_of_check(episodes)
    interval = gym.make(env_id, **OVERRIDES.get(env_id, {})).unwrapped.config.decision_interval
    daf_wave, t_wave = run(env_id, seeds, square_wave(interval, half_period))
    u = matching_constant(env_id, seeds, float(t_wave.mean()))
    daf_const, t_const = run(env_id, seeds, constant(u))
    daf_coast, _ = run(env_id, seeds, constant(0.0))
    return {
        "daf_wave": float(daf_wave.mean()),
        "u": u,
        "daf_constant": float(daf_const.mean()),
        "change": float(daf_wave.mean() - daf_const.mean()),
        "daf_coast": float(daf_coast.mean()),
        "travel_wave": float(t_wave.mean()),
        "travel_constant": float(t_const.mean()),
    }


def exceeds(env_id: str, change: float, half_period: float = HALF_PERIOD) -> bool:
    """Whether ``change`` fails the acceptance: a v1 or v2 id, the official run (the trucks'
    own actuators, no overrides, :data:`HALF_PERIOD`) and a change beyond :data:`BOUND`."""
    official = not OVERRIDES and half_period == HALF_PERIOD
    return env_id in ACTUATOR_IDS and abs(change) > BOUND and official


def actuator_overrides(ids: Sequence[str], table: Mapping[str, float]) -> dict[str, dict[str, Any]]:
    """The :data:`OVERRIDES` that give the v1 and v2 ids' truck the actuator keys ``table``."""
    out: dict[str, dict[str, Any]] = {}
    for env_id in ids:
        if env_id in ACTUATOR_IDS:
            vehicle = gym.make(env_id).unwrapped.config.vehicle.name
            out[env_id] = {"vehicle": {"preset": vehicle, "actuator": dict(table)}}
    return out
