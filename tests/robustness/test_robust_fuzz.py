"""Bounded fuzz test: random valid and invalid configs through ``simulate``,
``gymnasium.make`` and ``gymnasium.make_vec`` (+ a few steps with random, also invalid,
actions). Only two outcomes are allowed: finite results, or a ``ValueError`` naming the field
(see ``fuzz_support``). ``scripts/fuzz.py`` runs the long version.

A fixed, seeded list of ``N_CASES`` cases runs, the same on every machine: how many run does
not depend on the machine's speed, and no case has a time limit (a slow valid case is not a
failure; a hang is pytest-timeout's to stop, not an assertion). The solver backend is forced to
numpy: the optional compiled kernel would add its one-off compile time to a random case.
"""

from __future__ import annotations

import collections
import time

import fuzz_support
import numpy as np
import pytest

SEED = 20240611
#: a fixed number of cases (the same ones on every machine, however fast)
N_CASES = 150


# a guard against a hang only, not an assertion (measured: 150 cases in about 60 s, the
# slowest 34 s, on the loaded 2-core machine)
@pytest.mark.timeout(900)
def test_fuzz_only_finite_results_or_a_validation_error():
    counts: collections.Counter = collections.Counter()
    failures = []
    t0 = time.perf_counter()
    for case in fuzz_support.cases(N_CASES, SEED, backend="numpy"):
        outcome = fuzz_support.run_case(case, n_steps=3, time_limit=None)
        counts[("valid" if case.valid else "mutated", outcome.kind)] += 1
        if outcome.kind == "failure":
            failures.append(f"{case.target} {case.mutations}: {outcome.detail}\n  {case.kwargs}")
    total = sum(counts.values())
    print(f"\nfuzz: {total} cases in {time.perf_counter() - t0:.1f} s: {dict(counts)}")  # info
    assert not failures, "\n".join(failures[:10])
    assert total == N_CASES
    # both kinds of case were exercised, and both allowed outcomes occurred
    assert counts[("valid", "ok")] > 0.2 * total
    assert counts[("mutated", "rejected")] > 0.2 * total


@pytest.mark.parametrize(
    "detail",
    [
        # each would be a failure: the classifier must not let them through
        ValueError("could not broadcast input array from shape (3,) into shape (2,)"),
        TypeError("iteration over a 0-d array"),
        MemoryError("Unable to allocate 17.4 GiB"),
    ],
)
def test_the_classifier_flags_obscure_errors(detail, monkeypatch):
    def boom(**kwargs):
        raise detail

    monkeypatch.setattr(fuzz_support.vbi_env, "simulate", boom)
    case = fuzz_support.Case("simulate", {})
    assert fuzz_support.run_case(case).kind == "failure"


def test_the_classifier_flags_non_finite_results(monkeypatch):
    real = fuzz_support.vbi_env.simulate

    def nan_daf(**kwargs):
        res = real(**kwargs)
        res.daf_moment = np.full_like(res.daf_moment, np.nan)
        return res

    monkeypatch.setattr(fuzz_support.vbi_env, "simulate", nan_daf)
    case = fuzz_support.Case("simulate", {"bridge": "simply-supported", "record": ()})
    out = fuzz_support.run_case(case)
    assert out.kind == "failure" and "daf_moment" in out.detail


def test_the_classifier_accepts_the_validation_error():
    case = fuzz_support.Case("make:vbi/Crossing-v0", {"sped": 3.0}, ["typo"])
    out = fuzz_support.run_case(case)
    assert out.kind == "rejected" and "did you mean 'speed'" in out.detail
