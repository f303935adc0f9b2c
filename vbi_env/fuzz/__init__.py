"""Fuzzing the robustness contract (docs/robustness.md): random valid and invalid inputs.

Every call ends in finite results or in a ``ValueError`` naming the field; this package
generates the inputs and classifies what happens. A case (:mod:`vbi_env.fuzz.cases`) is a
target (``simulate``, ``gymnasium.make`` or ``gymnasium.make_vec`` of every env id, v0 and v1,
or the study config) with a random *valid* configuration of small, cheap models
(:mod:`vbi_env.fuzz.configs`) and, for some, *mutations* (:mod:`vbi_env.fuzz.mutations`: wrong
types, NaN/inf, negatives, zeros, empty lists, unknown keys and typos, huge/tiny values,
deleted keys, inconsistent combinations). :func:`run_case` (:mod:`vbi_env.fuzz.runner`) runs one
(env cases: a few steps with random, also invalid, actions, and resets with random reset
options, :mod:`vbi_env.fuzz.options`) and classifies the outcome; :func:`fuzz` runs many.

The bounded test (``tests/robustness/test_robust_fuzz.py``) and the long run
(``scripts/fuzz.py``) both use it. It imports the study's config, so it sits above the study.
"""

from __future__ import annotations

from vbi_env.fuzz.cases import TARGETS, Case, cases, make_case
from vbi_env.fuzz.configs import (
    random_bridge,
    random_env_kwargs,
    random_road,
    random_simulate,
    random_solver,
    random_study,
    random_v1_env_kwargs,
    random_vehicle,
)
from vbi_env.fuzz.mutations import BAD_VALUES, mutate
from vbi_env.fuzz.options import Options, random_options
from vbi_env.fuzz.runner import MESSAGE, Outcome, fuzz, random_action, run_case, warm_up

__all__ = [
    "BAD_VALUES",
    "MESSAGE",
    "TARGETS",
    "Case",
    "Options",
    "Outcome",
    "cases",
    "fuzz",
    "make_case",
    "mutate",
    "random_action",
    "random_bridge",
    "random_env_kwargs",
    "random_options",
    "random_road",
    "random_simulate",
    "random_solver",
    "random_study",
    "random_v1_env_kwargs",
    "random_vehicle",
    "run_case",
    "warm_up",
]
