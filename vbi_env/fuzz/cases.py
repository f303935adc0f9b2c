"""Fuzz cases: a target and its keyword arguments.

The keyword arguments are a random valid configuration (:mod:`vbi_env.fuzz.configs`) with, for
some cases, one to three mutations (:mod:`vbi_env.fuzz.mutations`). A target is
``"simulate"``, ``"make:<id>"`` (``gymnasium.make``) or ``"make_vec:<id>"``
(``gymnasium.make_vec``) of every env id, v0 and v1, ``"study"`` (the study config,
validated, not run) or ``"traffic"`` (``simulate(traffic=...)``: a random mix of vehicles,
directions, accelerations and starts; its faults, :func:`~vbi_env.fuzz.mutations.mutate_traffic`,
must raise a ``ConfigError``). :func:`cases` gives the cases of a run, each a fixed function of the
run's seed and its index.
"""

from __future__ import annotations

from collections.abc import Iterator
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from vbi_env.envs import ENV_DEFINITIONS
from vbi_env.fuzz.configs import random_env_kwargs, random_simulate, random_study, random_traffic
from vbi_env.fuzz.mutations import mutate, mutate_traffic

__all__ = ["TARGETS", "Case", "cases", "make_case"]

#: every target, in the order of the round robin of :func:`cases`
TARGETS: tuple[str, ...] = (
    "simulate",
    *(f"make:{i}" for i in ENV_DEFINITIONS),
    *(f"make_vec:{i}" for i in ENV_DEFINITIONS),
    "study",
    "traffic",
)


@dataclass
class Case:
    """One fuzz case: ``target`` and keyword arguments (``mutations`` empty if valid)."""

    target: str
    kwargs: dict[str, Any]
    mutations: list[str] = field(default_factory=list)
    seed: int = 0

    @property
    def valid(self) -> bool:
        """True where no mutation was applied."""
        return not self.mutations


def make_case(
    rng: np.random.Generator,
    target: str | None = None,
    p_mutate: float = 0.6,
    backend: str | None = None,
) -> Case:
    """Draw a random case; with probability ``p_mutate`` it has 1-3 mutations.

    ``backend`` forces the solver backend of every case (None: random).
    """
    target = target or str(rng.choice(TARGETS))
    seed = int(rng.integers(2**31))
    if target == "simulate":
        kw = random_simulate(rng)
    elif target == "traffic":
        kw = random_traffic(rng)
    elif target == "study":
        kw = random_study(rng)
    else:
        kw = random_env_kwargs(rng, target.split(":", 1)[1])
        if target.startswith("make_vec") and rng.random() < 0.5:
            kw["autoreset_mode"] = str(rng.choice(["NextStep", "SameStep", "Disabled"]))
    if backend is not None and target != "study":
        kw["backend"] = backend
    muts: list[str] = []
    if rng.random() < p_mutate:
        for _ in range(int(rng.choice([1, 1, 1, 2, 3]))):
            kw, what = (mutate_traffic if target == "traffic" else mutate)(rng, kw)
            muts.append(what)
    return Case(target, kw, muts, seed)


def cases(
    n: int,
    seed: int = 0,
    targets: tuple[str, ...] = TARGETS,
    p_mutate: float = 0.6,
    backend: str | None = None,
) -> Iterator[Case]:
    """Yield the ``n`` random cases of a run (round-robin over ``targets``).

    Case i depends only on the arguments, not on how earlier cases ended.
    """
    rng = np.random.default_rng(seed)
    for i in range(n):
        yield make_case(rng, targets[i % len(targets)], p_mutate, backend)
