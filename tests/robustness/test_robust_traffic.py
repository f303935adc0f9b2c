"""Traffic in the fuzz harness: random mixes through ``simulate(traffic=...)``.

Valid cases (:func:`vbi_env.fuzz.configs.random_traffic`: every vehicle kind, both
directions, constant speed, accelerating or braking, starts before, on or beyond the deck) must
run to finite results; the faults of :func:`vbi_env.fuzz.mutations.mutate_traffic` must be
refused with a :class:`~vbi_env.errors.ConfigError`, never anything else (the runner counts any
other exception, even another ``ValueError``, as a failure). A fixed, seeded list of cases, the
same on every machine, numpy backend.
"""

from __future__ import annotations

import collections

import numpy as np
import pytest

from vbi_env import fuzz
from vbi_env.config import ConfigError
from vbi_env.config.rigid_vehicle import coerce_vehicle
from vbi_env.core import simulate
from vbi_env.fuzz.configs import random_traffic
from vbi_env.fuzz.mutations import mutate_traffic

SEED = 20261225
N_CASES = 60


def _kind(vehicle) -> str:
    if isinstance(vehicle, dict) and "vehicles" in vehicle:
        return "platoon"
    cfg = coerce_vehicle(vehicle)
    if getattr(cfg, "trailer", None) is not None:
        return "articulated"
    return type(cfg).__name__


@pytest.mark.timeout(600)
def test_traffic_cases_run_finite_or_raise_a_config_error():
    counts: collections.Counter = collections.Counter()
    failures = []
    for case in fuzz.cases(N_CASES, SEED, targets=("traffic",), backend="numpy"):
        outcome = fuzz.run_case(case, time_limit=None)
        counts[("valid" if case.valid else "mutated", outcome.kind)] += 1
        if outcome.kind == "failure" or (case.valid and outcome.kind != "ok"):
            failures.append(f"{case.mutations}: {outcome.detail}\n  {case.kwargs}")
    assert not failures, "\n".join(failures[:5])
    assert counts[("valid", "ok")] > 0.25 * N_CASES
    assert counts[("mutated", "rejected")] > 0.4 * N_CASES


def test_the_valid_mixes_cover_kinds_directions_accelerations_and_starts():
    rng = np.random.default_rng(SEED)
    seen: collections.Counter = collections.Counter()
    for _ in range(200):
        kw = random_traffic(rng)
        length = sum(kw["bridge"]["spans"])
        for e in kw["traffic"]:
            seen[_kind(e["vehicle"])] += 1
            seen["towards +x" if e["speed"] > 0 else "towards 0"] += 1
            a = e.get("acceleration", 0.0)
            seen["braking" if a < 0 else "accelerating" if a > 0 else "constant"] += 1
            p0 = e["position"] if e["speed"] > 0 else length - e["position"]
            seen["before the deck" if p0 < 0 else "on the deck"] += 1
            seen["beyond x = L" if e["position"] > length else "x <= L"] += 1
        seen[f"{len(kw['traffic'])} entries"] += 1
    kinds = ("VehicleConfig", "RigidVehicleConfig", "articulated", "platoon")
    for what in (*kinds, "towards +x", "towards 0", "braking", "accelerating", "constant"):
        assert seen[what] > 10, (what, seen)
    for what in ("before the deck", "on the deck", "beyond x = L", "1 entries", "3 entries"):
        assert seen[what] > 10, (what, seen)


def test_one_valid_mix_of_each_seed_runs_finite():
    rng = np.random.default_rng(SEED + 1)
    for _ in range(5):
        r = simulate(**{**random_traffic(rng), "record": ("deflection", "vehicle_acceleration")})
        assert np.isfinite(r.daf_all).all() and np.isfinite(r.vehicle_acceleration).all()


def test_every_traffic_fault_is_a_config_error_naming_the_traffic():
    rng = np.random.default_rng(SEED + 2)
    kinds: collections.Counter = collections.Counter()
    for _ in range(120):
        kw, what = mutate_traffic(rng, random_traffic(rng))
        if not what.startswith(("traffic", "del traffic", "typo", "unknown")):
            continue  # a mutation of the other keywords
        kinds[what.split(" ")[0].split("[")[0].split(".")[0]] += 1
        with pytest.raises(ConfigError, match=r"traffic|not allowed"):
            simulate(**kw)
    assert sum(kinds.values()) > 70, kinds
