"""The v1 benchmark's protocol, stated once: tasks, seed sets, conditions, budgets, provenance.

Tasks ``speed-control`` (``vbi/SpeedControl-v1``) and ``braking`` (``vbi/Braking-v1``), each with
its env's default config but the road class, which every episode of a condition pins through
``reset(options={"road": <class>})`` (the payload level and the initial speed are the seed's
own draws, docs/model.md §9.1). A condition is (task, road class, observation mode).

Seed sets (disjoint, per task; :data:`SEED_SETS`): episode i of road class number r uses the env
seed ``start + r * SEEDS_PER_ROAD + i``, with ``start`` = 0 (training), 20 000 (validation) and
30 000 (test), so the sets never meet (:func:`episode_seeds`). Training envs draw their road
class themselves (the default A-D mix); the seeds 0 ... 19 999 are theirs.

:class:`Budget` holds the sizes of one run of the suite (:data:`FULL`, :data:`QUICK`).
:func:`config_hash` is the SHA-256 of the canonical JSON of an env's resolved config
(``env.config.to_dict()``); :func:`provenance` gives the package version and the git commit.
"""

from __future__ import annotations

import dataclasses
import functools
import hashlib
import importlib.metadata
import subprocess
from collections.abc import Mapping
from pathlib import Path
from typing import Any

from vbi_env.config.canonical import canonical_json
from vbi_env.envs import V1_IDS

__all__ = [
    "FULL",
    "OBSERVATIONS",
    "QUICK",
    "ROADS",
    "SEEDS_PER_ROAD",
    "SEED_SETS",
    "TASKS_V1",
    "Budget",
    "canonical_json",
    "config_hash",
    "episode_seeds",
    "provenance",
    "task_id",
]

#: short task name -> v1 env id
TASKS_V1: dict[str, str] = {"speed-control": V1_IDS[0], "braking": V1_IDS[1]}
#: the road classes of the suite (the v1 ids' default ``road_classes``)
ROADS: tuple[str, ...] = ("A", "B", "C", "D")
#: the observation modes of the suite
OBSERVATIONS: tuple[str, ...] = ("full", "onboard")
#: seeds reserved per (set, road class): the most episodes a set can have per road class
SEEDS_PER_ROAD = 2_500
#: first env seed of each set; training: 0 ... 19 999, validation: 20 000 ..., test: 30 000 ...
SEED_SETS: dict[str, int] = {"training": 0, "validation": 20_000, "test": 30_000}

_REPO = Path(__file__).resolve().parent.parent


@dataclasses.dataclass(frozen=True)
class Budget:
    """The sizes of one run of the v1 suite.

    Parameters
    ----------
    roads : tuple of str
        Road classes evaluated (a subset of :data:`ROADS`).
    test_episodes, validation_episodes : int
        Episodes per (task, road class) of the test and the validation set.
    speeds : dict
        Task -> the grid of held speeds (m/s) of the constant-speed references.
    population, generations, knots : int
        The oracle's CMA-ES population size, number of generations and speed-profile knots:
        ``population * generations`` episodes per optimised episode.
    bootstrap_reps : int
        Bootstrap resamples of the confidence intervals.
    """

    roads: tuple[str, ...]
    test_episodes: int
    validation_episodes: int
    speeds: Mapping[str, tuple[float, ...]]
    population: int
    generations: int
    knots: int
    bootstrap_reps: int

    def to_dict(self) -> dict[str, Any]:
        """The budget as plain values (recorded with the results)."""
        out = dataclasses.asdict(self)
        out["speeds"] = {k: list(v) for k, v in self.speeds.items()}
        out["roads"] = list(self.roads)
        return out


#: speed grids (m/s) of the constant-speed references
_SPEEDS = {
    "speed-control": tuple(float(v) for v in range(6, 19)),
    "braking": tuple(float(v) for v in range(3, 16)),
}

#: the full suite
FULL = Budget(
    roads=ROADS,
    test_episodes=10,
    validation_episodes=5,
    speeds=_SPEEDS,
    population=10,
    generations=20,
    knots=6,
    bootstrap_reps=2000,
)
#: ``--quick``: two road classes, two episodes each, a coarse grid, a small oracle
QUICK = Budget(
    roads=("A", "D"),
    test_episodes=2,
    validation_episodes=2,
    speeds={
        "speed-control": (8.0, 10.0, 12.0, 14.0, 16.0),
        "braking": (4.0, 6.0, 8.0, 10.0, 12.0),
    },
    population=6,
    generations=3,
    knots=4,
    bootstrap_reps=200,
)


def task_id(task: str) -> str:
    """The env id of a v1 task name (or of a v1 env id, returned as is)."""
    if task in TASKS_V1.values():
        return task
    if task not in TASKS_V1:
        raise ValueError(
            f"task {task!r} is not a v1 task: valid tasks are {', '.join(TASKS_V1)} "
            f"(or their ids {', '.join(TASKS_V1.values())})"
        )
    return TASKS_V1[task]


def episode_seeds(split: str, road: str, episodes: int) -> list[int]:
    """The env seeds of ``episodes`` episodes of road class ``road`` in set ``split``.

    Parameters
    ----------
    split : str
        ``"training"``, ``"validation"`` or ``"test"``.
    road : str
        A road class of :data:`ROADS`.
    episodes : int
        Number of episodes, 1 ... :data:`SEEDS_PER_ROAD`.

    Returns
    -------
    list of int
        ``SEED_SETS[split] + ROADS.index(road) * SEEDS_PER_ROAD + i``, i < ``episodes``.
    """
    if split not in SEED_SETS:
        raise ValueError(f"split {split!r} is not allowed: must be one of {', '.join(SEED_SETS)}")
    if road not in ROADS:
        raise ValueError(f"road {road!r} is not allowed: must be one of {', '.join(ROADS)}")
    if isinstance(episodes, bool) or not isinstance(episodes, int):
        raise ValueError(f"episodes = {episodes!r} is not allowed: must be an integer")
    if not 1 <= episodes <= SEEDS_PER_ROAD:
        raise ValueError(f"episodes = {episodes} is not allowed: must be in [1, {SEEDS_PER_ROAD}]")
    start = SEED_SETS[split] + ROADS.index(road) * SEEDS_PER_ROAD
    return list(range(start, start + episodes))


def config_hash(config: Any) -> str:
    """SHA-256 (hex, 16 characters) of the canonical JSON of an env config.

    ``config``: the env's config object (its ``to_dict()`` is hashed) or a plain mapping.
    """
    data = config.to_dict() if hasattr(config, "to_dict") else dict(config)
    return hashlib.sha256(canonical_json(data).encode()).hexdigest()[:16]


@functools.cache
def _provenance() -> tuple[tuple[str, str], ...]:
    try:
        version = importlib.metadata.version("vbi-env")
    except importlib.metadata.PackageNotFoundError:
        version = "unknown"
    try:
        out = subprocess.run(
            ["git", "rev-parse", "HEAD"], cwd=_REPO, capture_output=True, text=True, timeout=10
        )
        commit = out.stdout.strip() if out.returncode == 0 and out.stdout.strip() else "unknown"
    except (OSError, subprocess.SubprocessError):
        commit = "unknown"
    return (("package_version", version), ("git_commit", commit))


def provenance() -> dict[str, str]:
    """The package version (``vbi-env``) and the git commit of the working tree ("unknown"
    where git or the repository is missing), read once per process: every row of a run
    records the same commit even if the repository moves on meanwhile."""
    return dict(_provenance())
