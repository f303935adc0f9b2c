"""PPO / SAC training on the v1 tasks for the v1 benchmark: N seeds per (algorithm, task,
observation); ``scripts/train_v1.py`` is its command line.

Each run trains through the batched SB3 adapter (:func:`vbi_env.envs.sb3.make_sb3_vec_env`:
``n_envs`` episodes on one native vector env) under ``VecNormalize`` (observations normalised
and clipped at 10; PPO also normalises rewards), on the env's default config (road classes
A-D drawn per episode) in the run's observation mode.

Seeds: run seed k seeds torch / numpy / SB3 with k and the training envs with
``k * SEED_STRIDE + i`` (i < n_envs), all in the v1 training set (``agents.suite_v1.SEED_SETS``:
env seeds below the validation set's first). Every ``eval_every`` env steps the deterministic
policy (:class:`~agents.learned_v1.V1Policy` with the VecNormalize statistics of that moment)
runs on the validation episodes of the budget (:data:`VALIDATION_BUDGETS`: ``quick``,
``full``) and its normalised score (0 = the best single constant speed, 1 = the oracle of each
validation episode, :mod:`agents.scores`) is logged: the learning curve. The model of the best
mean validation score is the one saved.

The validation references (constant-speed grid and oracle on the validation episodes) are
computed once per (task, budget) and cached as ``validation_<task>_<budget>.json`` in the output
directory.

A run writes the files :func:`agents.learned_v1.run_files` names for its
:func:`~agents.learned_v1.run_stem` (``<algo>_<task>_<observation>_s<k>``): the model, the
VecNormalize statistics and the record (settings, env-step budget, learning curve with the
wall time of each point, total wall time), which :func:`agents.learned_v1.load_runs` reads.

The stated env-step budgets (:data:`BUDGETS`) are the defaults; ``timesteps`` overrides them
(e.g. a tiny run in the tests). stable-baselines3 and torch are imported when a run starts.
"""

from __future__ import annotations

import json
import time
from collections.abc import Callable, Iterable, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from agents.bench_v1 import references
from agents.learned_v1 import V1Policy, run_files, run_stem
from agents.rollout_v1 import policy_controller, run_batch
from agents.scores import normalised_score
from agents.suite_v1 import FULL, OBSERVATIONS, QUICK, SEED_SETS, Budget, provenance, task_id
from vbi_env.core import kernels
from vbi_env.envs.sb3 import make_sb3_vec_env

__all__ = [
    "BUDGETS",
    "DEFAULT_PAIRS",
    "EVALUATIONS",
    "HYPERPARAMETERS",
    "N_ENVS",
    "SEED_STRIDE",
    "VALIDATION_BUDGETS",
    "check_runs",
    "train_run",
    "train_runs",
    "validation_references",
]

#: env steps per run, per algorithm (the v1 table's stated budgets)
BUDGETS: dict[str, int] = {"ppo": 50_000, "sac": 25_000}
#: validation evaluations per run
EVALUATIONS = 5
#: sub-envs of the training vector env, per algorithm (64: the batched env's cost per env step
#: is 0.7 ms at 64 sub-envs against 1.8 ms at 16 on this machine, its Python overhead being per
#: call; SAC keeps one gradient step per 8 env steps through ``gradient_steps``)
N_ENVS: dict[str, int] = {"ppo": 64, "sac": 64}
#: hyperparameters, per algorithm (SB3 keywords)
HYPERPARAMETERS: dict[str, dict[str, Any]] = {
    "ppo": {
        "n_steps": 64,
        "batch_size": 256,
        "n_epochs": 10,
        "learning_rate": 3e-4,
        "gamma": 0.99,
        "gae_lambda": 0.95,
        "clip_range": 0.2,
        "policy_kwargs": {"net_arch": [64, 64], "log_std_init": -0.5},
    },
    "sac": {
        "learning_rate": 3e-4,
        "buffer_size": 100_000,
        "learning_starts": 1_000,
        "batch_size": 256,
        "gamma": 0.99,
        "train_freq": 1,
        "gradient_steps": 8,
        "policy_kwargs": {"net_arch": [64, 64]},
    },
}
#: default (algorithm, observation) pairs: both algorithms on the full observation, PPO onboard
DEFAULT_PAIRS: tuple[tuple[str, str], ...] = (("ppo", "full"), ("sac", "full"), ("ppo", "onboard"))
#: env seeds per run seed (training env i of run k: k * SEED_STRIDE + i)
SEED_STRIDE = 1000
#: the validation budgets by name (``quick``: ``--quick``)
VALIDATION_BUDGETS: dict[str, Budget] = {"full": FULL, "quick": QUICK}

Log = Callable[[str], None]


def check_runs(
    algos: Sequence[str] | None,
    observations: Sequence[str] | None,
    seeds: int,
    first_seed: int = 0,
) -> tuple[list[tuple[str, str]], range]:
    """The (algorithm, observation) pairs and the run seeds asked for.

    ``algos`` / ``observations`` None: the :data:`DEFAULT_PAIRS` of the other (or all of them);
    both given: every combination. Raises ValueError naming what is wrong: an unknown algorithm
    or observation, no pair, or run seeds whose training env seeds would leave the training set.
    """
    bad = [a for a in algos or () if a not in BUDGETS]
    bad += [o for o in observations or () if o not in OBSERVATIONS]
    if bad:
        raise ValueError(
            f"{', '.join(map(repr, bad))} not allowed: algorithms must be in "
            f"{', '.join(BUDGETS)}, observations in {', '.join(OBSERVATIONS)}"
        )
    if algos is not None and observations is not None:
        pairs = [(a, o) for a in algos for o in observations]
    else:
        pairs = [
            (a, o)
            for a, o in DEFAULT_PAIRS
            if (algos is None or a in algos) and (observations is None or o in observations)
        ]
    if not pairs:
        raise ValueError(
            f"algorithms {list(algos or ())} / observations {list(observations or ())}: no "
            f"(algorithm, observation) pair of the defaults {list(DEFAULT_PAIRS)} (name both)"
        )
    runs = range(first_seed, first_seed + seeds)
    stop = SEED_SETS["validation"]
    if seeds < 1 or first_seed < 0 or runs[-1] * SEED_STRIDE >= stop:
        raise ValueError(
            f"run seeds {first_seed} ... {first_seed + seeds - 1} are not allowed: at least one, "
            f"from 0, with training env seeds (run seed x {SEED_STRIDE} + i) below {stop}"
        )
    return pairs, runs


def validation_references(task: str, budget: str, out: Path, log: Log) -> dict[str, Any]:
    """The validation references of ``task`` under the named budget (cached in ``out``)."""
    path = out / f"validation_{task}_{budget}.json"
    if path.exists():
        return json.loads(path.read_text())
    refs = references(task, VALIDATION_BUDGETS[budget], split="validation", log=log)
    plain = {
        "seeds": refs["seeds"],
        "roads": refs["roads"],
        "best_speed": refs["best_speed"],
        "constant": np.asarray(refs["best-constant"]["return"]).tolist(),
        "oracle": np.asarray(refs["oracle"]["return"]).tolist(),
    }
    path.write_text(json.dumps(plain, indent=1) + "\n")
    return plain


def train_run(
    algo: str,
    task: str,
    observation: str,
    seed: int,
    timesteps: int,
    eval_every: int,
    refs: dict[str, Any],
    out: Path,
    log: Log,
    threads: int = 1,
) -> dict[str, Any]:
    """One training run; returns its record (also written as JSON beside the model)."""
    import stable_baselines3 as sb3
    import torch
    from stable_baselines3.common.callbacks import BaseCallback
    from stable_baselines3.common.vec_env import VecNormalize

    torch.manual_seed(seed)
    torch.set_num_threads(threads)
    n_envs = N_ENVS[algo]
    venv = make_sb3_vec_env(
        task_id(task), n_envs=n_envs, seed=seed * SEED_STRIDE, observation=observation
    )
    venv = VecNormalize(venv, norm_obs=True, norm_reward=algo == "ppo", clip_obs=10.0)
    cls = {"ppo": sb3.PPO, "sac": sb3.SAC}[algo]
    model = cls("MlpPolicy", venv, seed=seed, verbose=0, device="cpu", **HYPERPARAMETERS[algo])
    stem = run_stem(algo, task, observation, seed)
    files = run_files(out, stem)
    curve: list[dict[str, float]] = []
    best = {"score": -np.inf}
    start = time.perf_counter()

    def evaluate(steps: int) -> None:
        result = run_batch(
            task,
            refs["seeds"],
            refs["roads"],
            policy_controller(V1Policy(model, venv)),
            config={"observation": observation},
        )
        score = normalised_score(result["return"], refs["constant"], refs["oracle"])
        point = {
            "env_steps": int(steps),
            "score_mean": float(score.mean()),
            "score_median": float(np.median(score)),
            "return_mean": float(result["return"].mean()),
            "wall_s": round(time.perf_counter() - start, 2),
        }
        curve.append(point)
        log(f"{stem}: {steps} steps, validation score {point['score_mean']:+.3f}")
        if point["score_mean"] > best["score"]:
            best["score"] = point["score_mean"]
            model.save(files.model)
            venv.save(str(files.vecnormalize))

    class Validation(BaseCallback):
        def _on_step(self) -> bool:
            if eval_every and self.num_timesteps // eval_every > len(curve) - 1:
                evaluate(self.num_timesteps)
            return True

    evaluate(0)
    model.learn(total_timesteps=timesteps, callback=Validation())
    if not curve or curve[-1]["env_steps"] != model.num_timesteps:
        evaluate(model.num_timesteps)
    record = {
        "algo": algo,
        "task": task,
        "env_id": task_id(task),
        "observation": observation,
        "seed": seed,
        "training_env_seeds": [seed * SEED_STRIDE, seed * SEED_STRIDE + n_envs - 1],
        "timesteps": int(timesteps),
        "env_steps_done": int(model.num_timesteps),
        "n_envs": n_envs,
        "hyperparameters": HYPERPARAMETERS[algo],
        "best_validation_score": best["score"],
        "learning_curve": curve,
        "wall_s": round(time.perf_counter() - start, 2),
        **provenance(),
    }
    files.record.write_text(json.dumps(record, indent=1) + "\n")
    venv.close()
    return record


def train_runs(
    tasks: Iterable[str],
    pairs: Sequence[tuple[str, str]],
    seeds: Iterable[int],
    out: Path,
    *,
    timesteps: int | None = None,
    eval_every: int | None = None,
    budget: str = "full",
    threads: int = 1,
    log: Log = print,
) -> list[dict[str, Any]]:
    """Every (task, algorithm, observation, run seed), one after another; their records.

    ``pairs`` and ``seeds`` as :func:`check_runs` returns them; ``timesteps`` None: the
    :data:`BUDGETS`; ``eval_every`` None: every ``timesteps / EVALUATIONS`` env steps;
    ``budget``: a key of :data:`VALIDATION_BUDGETS`; ``threads``: torch's and the kernel's.
    """
    if budget not in VALIDATION_BUDGETS:
        raise ValueError(
            f"budget = {budget!r} is not allowed: must be one of {', '.join(VALIDATION_BUDGETS)}"
        )
    seeds = list(seeds)
    out.mkdir(parents=True, exist_ok=True)
    kernels.set_threads(threads)
    records = []
    for task in tasks:
        refs = validation_references(task, budget, out, log)
        for algo, obs in pairs:
            steps = BUDGETS[algo] if timesteps is None else timesteps
            every = eval_every or max(1, steps // EVALUATIONS)
            for seed in seeds:
                records.append(
                    train_run(algo, task, obs, seed, steps, every, refs, out, log, threads)
                )
    return records
