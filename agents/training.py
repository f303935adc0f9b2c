"""The v2 training recipe (issue 27 item 3): PPO / SAC with the set-point action, a discount
consistent with the objective, resumable runs; ``scripts/train_v2.py`` is its command line.

What changes against :mod:`agents.train_v1` (whose pieces are imported: the run names and
files, the seeds' rule and checks, the validation references and the normalised score):

* **the action is a speed set point** (:mod:`agents.set_point`): the policy outputs s in
  [-1, 1], read as a set point in the task's range (speed-control 3-20 m/s, braking 2-16 m/s),
  and the speed-hold controller of the references turns it into the env's action with the
  observed speed. Holding a speed is then the constant action, the benchmark's references are
  constant or slowly varying policies, and the map from (road class, payload) to a speed is
  what is left to learn.
* **gamma** per task from :data:`agents.discounting.GAMMAS` (0.9998 speed-control, 0.9995
  braking: the discounted return ranks the held speeds as the undiscounted score does; 0.99 of
  v1 ranked 3 m/s best on speed-control). ``VecNormalize`` scales rewards with the same gamma.
* **budgets** (:data:`BUDGETS`): PPO 1 000 000, SAC 300 000 env steps, 64 sub-envs each;
  PPO with 128 steps per sub-env per rollout (8192, longer than the longest held-speed episode
  of 313 decisions), 10 epochs of minibatches of 512; SAC with 8 gradient steps per vector step.
* **resumable**: every evaluation (every ``eval_every`` env steps, default a twentieth of the
  budget) writes a checkpoint (model, VecNormalize statistics, the sub-envs' generators, SAC's
  replay buffer) and the record; calling :func:`train_run` again with the same run continues
  from the last checkpoint up to ``timesteps`` (a larger ``timesteps`` extends a finished
  run); a finished run is returned as it is. A resumed run is not bit-identical to an
  uninterrupted one (the episodes in progress at the checkpoint restart from their
  generators' state, torch's generator is not restored).

Seeds: run seed k (< 20) seeds torch / numpy / SB3 with k and sub-env i with env seed
``1000 k + i`` (:data:`agents.train_v1.SEED_STRIDE`; all in the training set, below 20 000);
later episodes draw from the sub-envs' generators. The validation episodes are
``agents.suite_v1.episode_seeds("validation", road, 5)`` of roads A-D (20 per task), with the
v1 references (:func:`agents.train_v1.validation_references`, cached in the output directory);
the model of the best mean validation score is the run's model (model selection on validation,
never on test).

Files per run, in ``benchmarks/v2/models`` by default: :func:`agents.learned_v1.run_files` of
``<algo>_<task>_<observation>_s<seed>`` (the selected model ``.zip``, its
``_vecnormalize.pkl`` and the record ``.json``: settings, learning curve with the wall time of
each point, total wall time) and the checkpoint files of :func:`checkpoint_files`.
:func:`load_policy` turns a run into the v1 suite's ``policy(obs) -> actions``.
"""

from __future__ import annotations

import json
import os
import pickle
import time
from collections.abc import Callable, Iterable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from agents.discounting import GAMMAS
from agents.learned_v1 import V1Policy, load_run_model, parse_run_stem, run_files, run_stem
from agents.rollout_v1 import policy_controller, run_batch
from agents.scores import normalised_score
from agents.set_point import (
    SetPointController,
    SetPointPolicy,
    controller_of_task,
    set_point_range,
    set_point_vec_env,
)
from agents.suite_v1 import provenance, task_id
from agents.train_v1 import SEED_STRIDE, VALIDATION_BUDGETS, check_runs, validation_references
from vbi_env.core import kernels
from vbi_env.envs.sb3 import make_sb3_vec_env

__all__ = [
    "ACTION",
    "BUDGETS",
    "EVALUATIONS",
    "HYPERPARAMETERS",
    "N_ENVS",
    "CheckpointFiles",
    "check_runs",
    "checkpoint_files",
    "hyperparameters",
    "load_policy",
    "train_run",
    "train_runs",
]

#: the action interface of every v2 run (its record's ``action``)
ACTION = "set-point"
#: decisions (0.1 s each) per set point: the policy picks a set point every HOLD decisions
HOLD = 1
#: env steps per run, per algorithm
BUDGETS: dict[str, int] = {"ppo": 1_000_000, "sac": 300_000}
#: validation evaluations (and checkpoints) per run, by default
EVALUATIONS = 20
#: sub-envs of the training vector env, per algorithm
N_ENVS: dict[str, int] = {"ppo": 64, "sac": 64}
#: hyperparameters per algorithm (SB3 keywords) but ``gamma``, which is per task
HYPERPARAMETERS: dict[str, dict[str, Any]] = {
    "ppo": {
        "n_steps": 128,
        "batch_size": 512,
        "n_epochs": 10,
        "learning_rate": 3e-4,
        "gae_lambda": 0.95,
        "clip_range": 0.2,
        "policy_kwargs": {"net_arch": [64, 64], "log_std_init": -0.5},
    },
    "sac": {
        "learning_rate": 3e-4,
        "buffer_size": 300_000,
        "learning_starts": 5_000,
        "batch_size": 256,
        "train_freq": 1,
        "gradient_steps": 8,
        "policy_kwargs": {"net_arch": [64, 64]},
    },
}

Log = Callable[[str], None]


def hyperparameters(algo: str, task: str, hold: int = HOLD) -> dict[str, Any]:
    """The SB3 keywords of a run: :data:`HYPERPARAMETERS` of ``algo`` with the task's gamma per
    policy step of ``hold`` decisions, ``GAMMAS[task] ** hold`` (the rewards of a block summed
    undiscounted)."""
    if algo not in HYPERPARAMETERS:
        raise ValueError(
            f"algo = {algo!r} is not allowed: must be one of {', '.join(HYPERPARAMETERS)}"
        )
    name = next(k for k in GAMMAS if task_id(k) == task_id(task))
    return {**HYPERPARAMETERS[algo], "gamma": GAMMAS[name] ** hold}


@dataclass(frozen=True)
class CheckpointFiles:
    """The files of a run's last checkpoint (beside its :class:`~agents.learned_v1.RunFiles`)."""

    model: Path  # ``<stem>_checkpoint.zip``: the model at the last evaluation
    vecnormalize: Path  # ``<stem>_checkpoint_vecnormalize.pkl``
    state: Path  # ``<stem>_checkpoint_state.pkl``: the sub-envs' generators
    replay: Path  # ``<stem>_checkpoint_replay.pkl``: SAC's replay buffer


def checkpoint_files(model_dir: str | Path, stem: str) -> CheckpointFiles:
    """The checkpoint files of the run ``stem`` in ``model_dir``."""
    d = Path(model_dir)
    c = f"{stem}_checkpoint"
    return CheckpointFiles(
        d / f"{c}.zip", d / f"{c}_vecnormalize.pkl", d / f"{c}_state.pkl", d / f"{c}_replay.pkl"
    )


def _replace(path: Path, write: Callable[[Path], None]) -> None:
    """Write ``path`` through a temporary file and an atomic rename (a kill leaves the old)."""
    tmp = path.with_name(f"{path.stem}.tmp{path.suffix}")
    write(tmp)
    os.replace(tmp, path)


def _write_json(path: Path, data: dict[str, Any]) -> None:
    _replace(path, lambda p: p.write_text(json.dumps(data, indent=1) + "\n"))


def _sub_env_generators(venv: Any) -> list[Any]:
    return list(venv.get_attr("np_random"))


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
    """One training run, started or continued (see the module docstring); its record.

    Parameters
    ----------
    algo : str
        ``ppo`` or ``sac``.
    task, observation : str
        A v1 task name and an observation mode (``full``, ``onboard``).
    seed : int
        The run seed (see the module docstring).
    timesteps : int
        Env steps of the run in all (a resumed run trains the rest).
    eval_every : int
        Env steps between validation evaluations (and checkpoints).
    refs : dict
        The validation references (:func:`agents.train_v1.validation_references`).
    out : Path
        The model directory.
    log : callable
        Progress messages.
    threads : int
        torch's threads.
    """
    import stable_baselines3 as sb3
    import torch
    from stable_baselines3.common.callbacks import BaseCallback
    from stable_baselines3.common.vec_env import VecNormalize

    if timesteps < 1 or eval_every < 1:
        raise ValueError(
            f"timesteps = {timesteps!r}, eval_every = {eval_every!r} are not allowed: both "
            "must be >= 1"
        )
    stem = run_stem(algo, task, observation, seed)
    files, ckpt = run_files(out, stem), checkpoint_files(out, stem)
    previous = json.loads(files.record.read_text()) if files.record.exists() else None
    if previous is not None and previous.get("action") != ACTION:
        raise ValueError(
            f"{files.record} is not a v2 ({ACTION}) run: its action is "
            f"{previous.get('action')!r}; use another output directory"
        )
    if previous is not None and previous["complete"] and previous["env_steps_done"] >= timesteps:
        log(f"{stem}: done ({previous['env_steps_done']} steps), not retrained")
        return previous
    resume = previous is not None and ckpt.model.exists()

    torch.manual_seed(seed)
    torch.set_num_threads(threads)
    n_envs = N_ENVS[algo]
    hold = HOLD
    hp = hyperparameters(algo, task, hold)
    gamma = hp["gamma"]
    bounds = set_point_range(task)
    base = make_sb3_vec_env(
        task_id(task),
        n_envs=n_envs,
        seed=None if resume else seed * SEED_STRIDE,
        observation=observation,
    )
    if resume:
        with ckpt.state.open("rb") as fh:
            state = pickle.load(fh)
        for i, generator in enumerate(state["generators"]):
            base.set_attr("np_random", generator, indices=i)
    wrapped = set_point_vec_env(base, task, bounds=bounds, hold=hold)

    def env_steps() -> int:
        return int(model.num_timesteps) * hold

    controller: SetPointController = wrapped.controller
    cls = {"ppo": sb3.PPO, "sac": sb3.SAC}[algo]
    if resume:
        venv = VecNormalize.load(str(ckpt.vecnormalize), wrapped)
        venv.training = True
        model = cls.load(ckpt.model, env=venv, device="cpu")
        if algo == "sac" and ckpt.replay.exists():
            model.load_replay_buffer(ckpt.replay)
        curve: list[dict[str, float]] = list(previous["learning_curve"])
        best = {"score": previous["best_validation_score"], "steps": previous["best_env_steps"]}
        wall0 = float(previous["wall_s"])
        resumes = [*previous.get("resumed_at", []), env_steps()]
        log(f"{stem}: resumed at {env_steps()} env steps")
    else:
        venv = VecNormalize(
            wrapped, norm_obs=True, norm_reward=algo == "ppo", clip_obs=10.0, gamma=gamma
        )
        model = cls("MlpPolicy", venv, seed=seed, verbose=0, device="cpu", **hp)
        curve, best, wall0, resumes = [], {"score": -np.inf, "steps": -1}, 0.0, []
    start = time.perf_counter()

    def record(complete: bool) -> dict[str, Any]:
        return {
            "algo": algo,
            "task": task,
            "env_id": task_id(task),
            "observation": observation,
            "seed": seed,
            "action": ACTION,
            "set_point_range": list(bounds),
            "gamma": gamma,
            "training_env_seeds": [seed * SEED_STRIDE, seed * SEED_STRIDE + n_envs - 1],
            "timesteps": int(timesteps),
            "env_steps_done": env_steps(),
            "hold_decisions": hold,
            "eval_every": int(eval_every),
            "n_envs": n_envs,
            "hyperparameters": hp,
            "validation": {"seeds": refs["seeds"], "roads": refs["roads"]},
            "best_validation_score": best["score"],
            "best_env_steps": best["steps"],
            "learning_curve": curve,
            "resumed_at": resumes,
            "complete": complete,
            "wall_s": round(wall0 + time.perf_counter() - start, 2),
            **provenance(),
        }

    def evaluate(steps: int) -> None:
        policy = SetPointPolicy(V1Policy(model, venv), controller, hold)
        result = run_batch(
            task,
            refs["seeds"],
            refs["roads"],
            policy_controller(policy),
            config={"observation": observation},
        )
        score = normalised_score(result["return"], refs["constant"], refs["oracle"])
        point = {
            "env_steps": int(steps),
            "score_mean": float(score.mean()),
            "score_median": float(np.median(score)),
            "return_mean": float(result["return"].mean()),
            "wall_s": round(wall0 + time.perf_counter() - start, 2),
        }
        episodes = [e["r"] for e in model.ep_info_buffer or ()]  # the last 100 training ones
        point["training_return_mean"] = float(np.mean(episodes)) if episodes else None
        curve.append(point)
        train = point["training_return_mean"]
        log(
            f"{stem}: {steps} steps, validation score {point['score_mean']:+.3f} "
            f"(return {point['return_mean']:.3f}; training episodes {train}), "
            f"{point['wall_s']:.0f} s"
        )
        if point["score_mean"] > best["score"]:
            best["score"], best["steps"] = point["score_mean"], int(steps)
            _replace(files.model, lambda p: model.save(p))
            _replace(files.vecnormalize, lambda p: venv.save(str(p)))
        _replace(ckpt.model, lambda p: model.save(p))
        _replace(ckpt.vecnormalize, lambda p: venv.save(str(p)))
        state = {"generators": _sub_env_generators(base), "env_steps": int(steps)}
        _replace(ckpt.state, lambda p: p.write_bytes(pickle.dumps(state)))
        if algo == "sac":
            _replace(ckpt.replay, lambda p: model.save_replay_buffer(p))
        _write_json(files.record, record(complete=False))

    class Validation(BaseCallback):
        def _on_step(self) -> bool:
            if env_steps() // eval_every > curve[-1]["env_steps"] // eval_every:
                evaluate(env_steps())
            return True

    if not curve:
        evaluate(0)
    remaining = -(-(timesteps - env_steps()) // hold)  # wrapper steps, rounded up
    if remaining > 0:
        model.learn(
            total_timesteps=remaining, callback=Validation(), reset_num_timesteps=not resume
        )
    if curve[-1]["env_steps"] != env_steps():
        evaluate(env_steps())
    final = record(complete=True)
    _write_json(files.record, final)
    venv.close()
    return final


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

    ``pairs`` and ``seeds`` as :func:`agents.train_v1.check_runs` returns them; ``timesteps``
    None: the :data:`BUDGETS`; ``eval_every`` None: every ``timesteps / EVALUATIONS`` env
    steps; ``budget``: the validation budget, a key of
    :data:`agents.train_v1.VALIDATION_BUDGETS`; ``threads``: torch's and the kernel's.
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


def load_policy(path: str | Path) -> SetPointPolicy:
    """A trained v2 run as the v1 suite's ``policy(obs (n, n_obs)) -> actions (n, 1)``.

    ``path``: the run's model (``<stem>.zip``), its record (``.json``) or its stem. The
    observations are normalised with the run's saved VecNormalize statistics (frozen), the
    model's deterministic set point is turned into the env's action by the speed-hold
    controller with the observed speed (:class:`agents.set_point.SetPointPolicy`). Raises
    ValueError where the path is not a run's or the run is not a set-point (v2) run.
    """
    p = Path(path)
    stem = p.stem if p.suffix in (".zip", ".json") else p.name
    name = parse_run_stem(stem)
    if name is None:
        raise ValueError(
            f"path = {str(path)!r} is not allowed: must name a run "
            "(<algo>_<task>_<observation>_s<seed>[.zip|.json])"
        )
    files = run_files(p.parent, stem)
    missing = [str(f) for f in (files.model, files.vecnormalize, files.record) if not f.exists()]
    if missing:
        raise ValueError(f"path = {str(path)!r}: the run's files {missing} do not exist")
    record = json.loads(files.record.read_text())
    if record.get("action") != ACTION:
        raise ValueError(
            f"path = {str(path)!r} is not allowed: its record's action is "
            f"{record.get('action')!r}, must be {ACTION!r} (a v1 run: agents.learned_v1)"
        )
    model, vecnorm = load_run_model(name.algo, files)
    controller = controller_of_task(
        record["task"], record["observation"], None, tuple(record["set_point_range"])
    )
    return SetPointPolicy(V1Policy(model, vecnorm, record), controller, record["hold_decisions"])
