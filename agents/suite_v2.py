"""The v2 benchmark's protocol, stated once: tasks, seed sets, the drawn test set, budgets.

Tasks ``speed-control`` (``vbi/SpeedControl-v2``) and ``braking`` (``vbi/Braking-v2``), each with
its env's default config but the road class, which every episode of a condition pins through
``reset(options={"road": <class>})`` (payload level and initial speed are the seed's own
draws). A condition is (task, road class); an observation mode is a property of a row.

Seed sets (disjoint): training envs use seeds below :data:`TRAINING_SEEDS_END` (the v1 training
range, so the v1 harness trains for v2 too); validation episodes are the v1 suite's
(:func:`agents.suite_v1.episode_seeds`, 20 000 ...); **test episodes are drawn from a test seed
S** (:func:`draw_test_seeds`): the env seeds of a road class are 64-bit integers from
``numpy.random.SeedSequence([S, road index])``, shifted above 2**32, so they never meet the
training or validation seeds, and a fresh S gives episodes nobody has seen. The published table
uses :data:`PUBLISHED_TEST_SEED` and reports one more S beside it; ``vbi-bench --suite v2
--test-seed S`` scores on any other, with the references computed for it on the fly.

:class:`BudgetV2` holds the sizes of one run (:data:`FULL_V2`, :data:`QUICK_V2`).
"""

from __future__ import annotations

import dataclasses
from collections.abc import Mapping
from typing import Any

import numpy as np

from agents.suite_v1 import ROADS, episode_seeds
from vbi_env.envs import V2_IDS

__all__ = [
    "FULL_V2",
    "OBSERVATIONS_V2",
    "PUBLISHED_TEST_SEED",
    "QUICK_V2",
    "TASKS_V2",
    "TEST_SEED_OFFSET",
    "TRAINING_SEEDS_END",
    "BudgetV2",
    "draw_test_seeds",
    "short_task",
    "task_id_v2",
    "validation_seeds",
]

#: short task name -> v2 env id
TASKS_V2: dict[str, str] = {"speed-control": V2_IDS[0], "braking": V2_IDS[1]}
#: the observation modes of the suite
OBSERVATIONS_V2: tuple[str, ...] = ("full", "onboard", "preview")
#: training envs use env seeds below this (validation starts here)
TRAINING_SEEDS_END = 20_000
#: the test seed of the published table
PUBLISHED_TEST_SEED = 2027
#: every drawn test env seed is >= this (above every training and validation seed)
TEST_SEED_OFFSET = 2**32


def task_id_v2(task: str) -> str:
    """The env id of a v2 task name (or of a v2 env id, returned as is)."""
    if task in TASKS_V2.values():
        return task
    if task not in TASKS_V2:
        raise ValueError(
            f"task {task!r} is not a v2 task: valid tasks are {', '.join(TASKS_V2)} "
            f"(or their ids {', '.join(TASKS_V2.values())})"
        )
    return TASKS_V2[task]


def short_task(task: str) -> str:
    """The short name (``"speed-control"``, ``"braking"``) of a v2 task name or id."""
    tid = task_id_v2(task)
    return next(k for k, v in TASKS_V2.items() if v == tid)


def _check_road(road: str) -> None:
    if road not in ROADS:
        raise ValueError(f"road {road!r} is not allowed: must be one of {', '.join(ROADS)}")


def _check_count(name: str, value: Any) -> None:
    if isinstance(value, bool) or not isinstance(value, int | np.integer) or value < 1:
        raise ValueError(f"{name} = {value!r} is not allowed: must be an integer >= 1")


def draw_test_seeds(test_seed: int, road: str, episodes: int) -> list[int]:
    """The env seeds of the test episodes of road class ``road`` drawn from test seed S.

    Parameters
    ----------
    test_seed : int
        S >= 0 (:data:`PUBLISHED_TEST_SEED` for the published table).
    road : str
        A road class of :data:`agents.suite_v1.ROADS`.
    episodes : int
        Number of episodes, >= 1.

    Returns
    -------
    list of int
        ``TEST_SEED_OFFSET + k`` with k the first ``episodes`` distinct 62-bit integers of
        ``SeedSequence([S, road index]).generate_state``: the same S, the same episodes on any
        machine (``SeedSequence`` is specified bit for bit); distinct S are independent draws.
    """
    if isinstance(test_seed, bool) or not isinstance(test_seed, int | np.integer) or test_seed < 0:
        raise ValueError(f"test_seed = {test_seed!r} is not allowed: must be an integer >= 0")
    _check_road(road)
    _check_count("episodes", episodes)
    words = np.random.SeedSequence([int(test_seed), ROADS.index(road)]).generate_state(
        2 * int(episodes) + 8, dtype=np.uint64
    )
    out: list[int] = []
    for w in words:
        seed = TEST_SEED_OFFSET + int(w >> np.uint64(2))
        if seed not in out:
            out.append(seed)
        if len(out) == episodes:
            return out
    raise RuntimeError(f"fewer than {episodes} distinct seeds drawn for S = {test_seed}")


def validation_seeds(road: str, episodes: int) -> list[int]:
    """The validation episodes' env seeds of a road class (the v1 suite's validation set)."""
    return episode_seeds("validation", road, episodes)


@dataclasses.dataclass(frozen=True)
class BudgetV2:
    """The sizes of one run of the v2 suite.

    Parameters
    ----------
    roads : tuple of str
        Road classes evaluated (a subset of :data:`agents.suite_v1.ROADS`).
    test_episodes, validation_episodes : int
        Episodes per (task, road class) of each test set and of the validation set.
    speeds : dict
        Task -> the grid of held speeds (m/s) of the constant-speed references.
    knots : int
        Set-point knots of the oracle's profile family (the first is the initial speed).
    population, generations : int
        CMA-ES population and generations of the knot family.
    onset_population, onset_generations : int
        CMA-ES population and generations of the hold-then-change family.
    bootstrap_reps : int
        Bootstrap resamples of the confidence intervals.
    """

    roads: tuple[str, ...]
    test_episodes: int
    validation_episodes: int
    speeds: Mapping[str, tuple[float, ...]]
    knots: int
    population: int
    generations: int
    onset_population: int
    onset_generations: int
    bootstrap_reps: int

    def optimiser_evaluations(self) -> int:
        """Episodes the optimiser runs per test episode on ``speed-control`` (both set-point
        families and the hold); ``braking`` adds the ``rule`` family's, as many as ``onset``'s."""
        return (
            self.population * self.generations + self.onset_population * self.onset_generations + 1
        )

    def to_dict(self) -> dict[str, Any]:
        """The budget as plain values (recorded with the results)."""
        out = dataclasses.asdict(self)
        out["speeds"] = {k: list(v) for k, v in self.speeds.items()}
        out["roads"] = list(self.roads)
        out["optimiser_evaluations"] = self.optimiser_evaluations()
        return out


#: the reachable held speeds (m/s): every speed between the floor and beyond any useful one
_SPEEDS = {
    "speed-control": tuple(float(v) for v in range(3, 21)),
    "braking": tuple(float(v) for v in range(2, 17)),
}

#: the full suite
FULL_V2 = BudgetV2(
    roads=ROADS,
    test_episodes=10,
    validation_episodes=10,
    speeds=_SPEEDS,
    knots=8,
    population=12,
    generations=25,
    onset_population=8,
    onset_generations=15,
    bootstrap_reps=2000,
)
#: ``--quick``: two road classes, two episodes each, a coarse grid, a small optimiser
QUICK_V2 = BudgetV2(
    roads=("A", "D"),
    test_episodes=2,
    validation_episodes=2,
    speeds={
        "speed-control": (4.0, 7.0, 10.0, 13.0, 16.0),
        "braking": (2.0, 5.0, 8.0, 11.0, 14.0),
    },
    knots=4,
    population=6,
    generations=4,
    onset_population=6,
    onset_generations=3,
    bootstrap_reps=200,
)
