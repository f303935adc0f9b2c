"""Speed-control agents and the ``vbi-bench`` benchmark suite of vbi_env.

- :mod:`agents.baselines`: constant speed, rule-based and constant-deceleration policies,
  callables ``policy(obs) -> action`` for single and batched observations of any vbi_env id.
- :mod:`agents.registry`: the names of tasks, policies, seeds and model files;
  :func:`make_policy` builds a policy by name.
- :mod:`agents.train`: PPO / SAC training with stable-baselines3 (``scripts/train_speed_agent.py``)
  and loading the trained models as policies.
- :mod:`agents.evaluate`: the benchmark protocol and the ``vbi-bench`` command.

Importing :mod:`agents` does not import torch or stable-baselines3.
"""

from __future__ import annotations

from agents.baselines import ConstantDeceleration, ConstantSpeed, Policy, RuleBased, TaskSpec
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
]
