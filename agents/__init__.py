"""Speed-control agents and the ``vbi-bench`` benchmark suite of vbi_env.

One job per module, each importing only the ones above it:

- :mod:`agents.policies`: the policy API (``policy(obs) -> action`` for single and batched
  observations of any vbi_env id), the task numbers a policy needs (:class:`TaskSpec`) and the
  baselines: constant speed, rule-based, constant deceleration.
- :mod:`agents.learned`: trained stable-baselines3 models as policies (:func:`load_policy`).
- :mod:`agents.registry`: the names of tasks, policies, seeds and model files;
  :func:`make_policy` builds a policy by name.
- :mod:`agents.rollout`: running episodes on the native vector env.
- :mod:`agents.metrics`: summary rows, confidence intervals, the constant-speed Pareto front.
- :mod:`agents.tables`: CSV files and Markdown tables; :mod:`agents.plots`: the figures.
- :mod:`agents.evaluate`: the benchmark protocol and the ``vbi-bench`` command.
- :mod:`agents.train`: PPO / SAC training (``scripts/train_speed_agent.py``).

The v1 suite (``vbi-bench --suite v1``, docs/benchmarks.md): :mod:`agents.suite_v1` (seed
sets, conditions, budgets, config hash, provenance), :mod:`agents.plugin` (``module:callable``),
:mod:`agents.rollout_v1` (batched v1 episodes), :mod:`agents.learned_v1` (trained v1 runs),
:mod:`agents.oracle` (constant-speed references and the CMA-ES oracle), :mod:`agents.scores`
(normalised scores, rliable CIs), :mod:`agents.plots_v1` and :mod:`agents.bench_v1` (the
protocol, :func:`score_policy`, the command line); training: :mod:`agents.train_v1`
(``scripts/train_v1.py``); :mod:`agents.pulsing` (does pulsing pay, ``scripts/check_pulsing.py``).

Importing :mod:`agents` does not import torch, stable-baselines3, matplotlib, cma or rliable.
"""

from __future__ import annotations

from agents.bench_v1 import score_policy
from agents.policies import ConstantDeceleration, ConstantSpeed, Policy, RuleBased, TaskSpec
from agents.registry import (
    DEFAULT_POLICIES,
    TASKS,
    TEST_SEED_START,
    TRAIN_SEEDS,
    benchmark_seeds,
    make_policy,
)

__all__ = [
    "DEFAULT_POLICIES",
    "TASKS",
    "TEST_SEED_START",
    "TRAIN_SEEDS",
    "ConstantDeceleration",
    "ConstantSpeed",
    "Policy",
    "RuleBased",
    "TaskSpec",
    "benchmark_seeds",
    "make_policy",
    "score_policy",
]
