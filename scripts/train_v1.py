"""Train PPO / SAC on the v1 tasks for the v1 benchmark: N seeds per (algorithm, task, observation).

Each run trains through the batched SB3 adapter (:func:`vbi_env.envs.sb3.make_sb3_vec_env`:
``n_envs`` episodes on one native vector env) under ``VecNormalize`` (observations normalised
and clipped at 10; PPO also normalises rewards), on the env's default config (road classes
A-D drawn per episode) in the run's observation mode.

Seeds: run seed k seeds torch / numpy / SB3 with k and the training envs with
``k * 1000 + i`` (i < n_envs), all in the v1 training set (``agents.suite_v1.SEED_SETS``: env
seeds below 20 000). Every ``--eval-every`` env steps the deterministic policy (with the
VecNormalize statistics of that moment) runs on the validation episodes of the budget
(``--quick``: agents.suite_v1.QUICK, else FULL) and its normalised score (0 = the best single
constant speed, 1 = the oracle of each validation episode, agents.scores) is logged: the
learning curve. The model of the best mean validation score is the one saved.

The validation references (constant-speed grid and oracle on the validation episodes) are
computed once per (task, budget) and cached as ``validation_<task>_<budget>.json`` in ``--out``.

Outputs in ``--out`` (default benchmarks/v1/models): ``<algo>_<task>_<observation>_s<k>.zip``,
``..._vecnormalize.pkl`` and ``....json`` (settings, env-step budget, learning curve with the
wall time of each point, total wall time).

The stated env-step budgets (:data:`BUDGETS`) are the defaults; ``--timesteps`` overrides them
(e.g. a tiny run in the tests). Runs of one call go one after another; start several calls (for
instance one per algorithm) to run them in parallel.

Usage::

    python scripts/train_v1.py --seeds 5                         # the v1 table's runs
    python scripts/train_v1.py --algos ppo --tasks braking --observations onboard --seeds 5
    python scripts/train_v1.py --timesteps 256 --eval-every 128 --quick --seeds 1 --out /tmp/m
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path
from typing import Any

import numpy as np

from agents.bench_v1 import references
from agents.rollout_v1 import policy_controller, run_batch
from agents.scores import normalised_score
from agents.suite_v1 import FULL, OBSERVATIONS, QUICK, TASKS_V1, provenance, task_id
from vbi_env.core import kernels
from vbi_env.envs.sb3 import make_sb3_vec_env

#: torch threads of the runs (``--threads``)
THREADS = [1]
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
DEFAULT_PAIRS = (("ppo", "full"), ("sac", "full"), ("ppo", "onboard"))
#: env seeds per run seed (training env i of run k: k * SEED_STRIDE + i)
SEED_STRIDE = 1000


def validation_references(task: str, quick: bool, out: Path, log) -> dict[str, Any]:
    """The validation references of ``task`` (cached in ``out``)."""
    name = "quick" if quick else "full"
    path = out / f"validation_{task}_{name}.json"
    if path.exists():
        return json.loads(path.read_text())
    refs = references(task, QUICK if quick else FULL, split="validation", log=log)
    plain = {
        "seeds": refs["seeds"],
        "roads": refs["roads"],
        "best_speed": refs["best_speed"],
        "constant": np.asarray(refs["best-constant"]["return"]).tolist(),
        "oracle": np.asarray(refs["oracle"]["return"]).tolist(),
    }
    path.write_text(json.dumps(plain, indent=1) + "\n")
    return plain


def _policy(model, venv):
    """The deterministic policy of ``model`` with the current VecNormalize statistics."""
    obs_rms, clip, eps = venv.obs_rms, venv.clip_obs, venv.epsilon
    mean, std = obs_rms.mean.copy(), np.sqrt(obs_rms.var + eps)

    def policy(obs: np.ndarray) -> np.ndarray:
        x = np.clip((obs - mean) / std, -clip, clip).astype(np.float32)
        return model.predict(x, deterministic=True)[0]

    return policy


def train_run(algo, task, observation, seed, timesteps, eval_every, refs, out, log):
    """One training run; returns its record (also written as JSON beside the model)."""
    import stable_baselines3 as sb3
    import torch
    from stable_baselines3.common.callbacks import BaseCallback
    from stable_baselines3.common.vec_env import VecNormalize

    torch.manual_seed(seed)
    torch.set_num_threads(THREADS[0])
    n_envs = N_ENVS[algo]
    venv = make_sb3_vec_env(
        task_id(task), n_envs=n_envs, seed=seed * SEED_STRIDE, observation=observation
    )
    venv = VecNormalize(venv, norm_obs=True, norm_reward=algo == "ppo", clip_obs=10.0)
    cls = {"ppo": sb3.PPO, "sac": sb3.SAC}[algo]
    model = cls("MlpPolicy", venv, seed=seed, verbose=0, device="cpu", **HYPERPARAMETERS[algo])
    stem = f"{algo}_{task}_{observation}_s{seed}"
    curve: list[dict[str, float]] = []
    best = {"score": -np.inf}
    start = time.perf_counter()

    def evaluate(steps: int) -> None:
        result = run_batch(
            task,
            refs["seeds"],
            refs["roads"],
            policy_controller(_policy(model, venv)),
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
            model.save(out / f"{stem}.zip")
            venv.save(str(out / f"{stem}_vecnormalize.pkl"))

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
    (out / f"{stem}.json").write_text(json.dumps(record, indent=1) + "\n")
    venv.close()
    return record


def main(argv: list[str] | None = None) -> int:
    """Train every (algorithm, task, observation, seed) asked for; exit 2 on bad input."""
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--algos", nargs="+", default=None, help="ppo, sac (default: DEFAULT_PAIRS)")
    p.add_argument("--tasks", nargs="+", default=list(TASKS_V1))
    p.add_argument("--observations", nargs="+", default=None, help="full, onboard")
    p.add_argument("--seeds", type=int, default=5, help="run seeds 0 ... N-1 (default 5)")
    p.add_argument("--first-seed", type=int, default=0)
    p.add_argument("--timesteps", type=int, default=None, help="override BUDGETS")
    p.add_argument("--eval-every", type=int, default=None, help="default: timesteps / 10")
    p.add_argument("--quick", action="store_true", help="the QUICK validation budget")
    p.add_argument("--out", type=Path, default=Path("benchmarks/v1/models"))
    p.add_argument("--threads", type=int, default=1)
    args = p.parse_args(argv)
    pairs = [
        (a, o)
        for a, o in DEFAULT_PAIRS
        if (args.algos is None or a in args.algos)
        and (args.observations is None or o in args.observations)
    ]
    if args.algos is not None and args.observations is not None:
        pairs = [(a, o) for a in args.algos for o in args.observations]
    bad = [a for a, _ in pairs if a not in BUDGETS] + [o for _, o in pairs if o not in OBSERVATIONS]
    last = args.first_seed + args.seeds - 1
    if bad or not pairs or args.seeds < 1 or args.first_seed < 0 or last * SEED_STRIDE >= 20_000:
        print(f"train_v1: error: bad algorithms/observations {bad} or seeds", file=sys.stderr)
        return 2
    args.out.mkdir(parents=True, exist_ok=True)
    kernels.set_threads(args.threads)
    THREADS[0] = args.threads

    def log(msg: str) -> None:
        print(msg, file=sys.stderr, flush=True)

    records = []
    for task in args.tasks:
        refs = validation_references(task, args.quick, args.out, log)
        for algo, obs in pairs:
            steps = BUDGETS[algo] if args.timesteps is None else args.timesteps
            every = args.eval_every or max(1, steps // EVALUATIONS)
            for seed in range(args.first_seed, last + 1):
                records.append(train_run(algo, task, obs, seed, steps, every, refs, args.out, log))
    for r in records:
        print(
            f"{r['algo']} {r['task']} {r['observation']} seed {r['seed']}: "
            f"{r['env_steps_done']} steps, best validation score "
            f"{r['best_validation_score']:+.3f}, {r['wall_s']:.1f} s"
        )
    return 0


if __name__ == "__main__":
    sys.exit(main())
