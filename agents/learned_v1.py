"""Trained v1 models (:mod:`agents.train_v1`) as policies for the v1 suite, and their file names.

A run is named ``<algo>_<task>_<observation>_s<seed>`` (:func:`run_stem`, parsed back by
:func:`parse_run_stem`) and writes three files with that stem (:func:`run_files`): ``.zip`` (the
SB3 model), ``_vecnormalize.pkl`` (its observation statistics) and ``.json`` (its record).
:func:`load_runs` gathers the runs of one (task, observation) in a directory, one policy per
training seed, grouped by algorithm: the rows of the v1 table aggregate over those seeds x the
test episodes. :class:`V1Policy` is the normalised deterministic policy of a model, used both
for the saved runs and for the validation evaluations during training.
"""

from __future__ import annotations

import json
import pickle
import re
import warnings
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from agents.learned import algo_class
from agents.suite_v1 import task_id

__all__ = [
    "RunFiles",
    "RunName",
    "V1Policy",
    "load_run_model",
    "load_runs",
    "parse_run_stem",
    "run_files",
    "run_stem",
]

_RUN = re.compile(r"^(?P<algo>[a-z0-9]+)_(?P<task>[a-z-]+)_(?P<obs>[a-z]+)_s(?P<seed>[0-9]+)$")
# schedules are not needed to predict
_CUSTOM_OBJECTS = {"learning_rate": 0.0, "lr_schedule": lambda _: 0.0, "clip_range": 0.2}


@dataclass(frozen=True)
class RunName:
    """The parts of a run's name: algorithm, v1 task name, observation mode, run seed."""

    algo: str
    task: str
    observation: str
    seed: int

    @property
    def stem(self) -> str:
        """The run's file stem, ``<algo>_<task>_<observation>_s<seed>``."""
        return f"{self.algo}_{self.task}_{self.observation}_s{self.seed}"


@dataclass(frozen=True)
class RunFiles:
    """The three files of one run."""

    model: Path  # the SB3 model (``.zip``)
    vecnormalize: Path  # the VecNormalize statistics (``_vecnormalize.pkl``)
    record: Path  # the run's record (``.json``)


def run_stem(algo: str, task: str, observation: str, seed: int) -> str:
    """The file stem of a run; ValueError where the parts would not parse back."""
    stem = RunName(algo, task, observation, seed).stem
    if parse_run_stem(stem) != RunName(algo, task, observation, seed):
        raise ValueError(
            f"run ({algo!r}, {task!r}, {observation!r}, {seed!r}) is not allowed: the algorithm "
            "must be [a-z0-9]+, the task [a-z-]+, the observation [a-z]+, the seed an int >= 0"
        )
    return stem


def parse_run_stem(stem: str) -> RunName | None:
    """The parts of a run's file stem (:func:`run_stem`), None where it is not one."""
    m = _RUN.match(stem)
    if m is None:
        return None
    return RunName(m["algo"], m["task"], m["obs"], int(m["seed"]))


def run_files(model_dir: str | Path, stem: str) -> RunFiles:
    """The model, statistics and record files of the run ``stem`` in ``model_dir``."""
    d = Path(model_dir)
    return RunFiles(d / f"{stem}.zip", d / f"{stem}_vecnormalize.pkl", d / f"{stem}.json")


class V1Policy:
    """A trained model as ``policy(obs (n, obs_dim)) -> actions (n, 1)`` (its mean action),
    observations normalised with VecNormalize statistics, copied (frozen) at construction.

    ``vecnorm`` is a ``VecNormalize`` (the saved one of a run, or the live one of a training
    run: its statistics of that moment); ``record`` the run's record, if any.
    """

    def __init__(self, model: Any, vecnorm: Any, record: dict[str, Any] | None = None):
        self.model = model
        self.record = {} if record is None else record
        self.mean = np.array(vecnorm.obs_rms.mean, dtype=np.float64)
        self.std = np.sqrt(np.array(vecnorm.obs_rms.var, dtype=np.float64) + vecnorm.epsilon)
        self.clip = float(vecnorm.clip_obs)

    def __call__(self, obs: np.ndarray) -> np.ndarray:
        x = np.clip(
            (np.asarray(obs, dtype=np.float64) - self.mean) / self.std, -self.clip, self.clip
        )
        action, _ = self.model.predict(x.astype(np.float32), deterministic=True)
        return np.asarray(action, dtype=np.float32).reshape(-1, 1)


def load_run_model(algo: str, files: RunFiles) -> tuple[Any, Any]:
    """The SB3 model (on the CPU, schedules not restored: they are not needed to predict) and
    the ``VecNormalize`` statistics of a run's files."""
    with warnings.catch_warnings():
        warnings.filterwarnings("ignore", category=UserWarning)
        model = algo_class(algo).load(files.model, device="cpu", custom_objects=_CUSTOM_OBJECTS)
    with files.vecnormalize.open("rb") as fh:
        vecnorm = pickle.load(fh)
    return model, vecnorm


def load_runs(model_dir: str | Path, task: str, observation: str) -> dict[str, list[V1Policy]]:
    """The trained runs of ``task`` (a v1 task name) in ``observation`` mode, by algorithm.

    Returns ``{algo: [policy of seed 0, seed 1, ...]}`` (seeds in order); an empty dict where
    the directory holds none. Raises ValueError where a run's record names another env id or
    observation mode than its file name.
    """
    out: dict[str, list[tuple[int, V1Policy]]] = {}
    for zip_path in sorted(Path(model_dir).glob("*.zip")):
        name = parse_run_stem(zip_path.stem)
        if name is None or name.task != task or name.observation != observation:
            continue
        files = run_files(model_dir, zip_path.stem)
        record = json.loads(files.record.read_text())
        if record.get("env_id") != task_id(task) or record.get("observation") != observation:
            raise ValueError(
                f"model {files.model}: its record says {record.get('env_id')!r} / "
                f"{record.get('observation')!r}, its name {task_id(task)!r} / {observation!r}"
            )
        model, vecnorm = load_run_model(name.algo, files)
        out.setdefault(name.algo, []).append((name.seed, V1Policy(model, vecnorm, record)))
    return {algo: [p for _, p in sorted(runs, key=lambda r: r[0])] for algo, runs in out.items()}
