"""Bounded fuzz test: random valid and invalid configs through ``simulate``,
``gymnasium.make`` and ``gymnasium.make_vec`` of every id, v0 and v1 (+ a few steps with
random, also invalid, actions, and resets with random, also invalid, options). Only two
outcomes are allowed: finite results, or a ``ValueError`` naming the field (see
:mod:`vbi_env.fuzz`). ``scripts/fuzz.py`` runs the long version.

A fixed, seeded list of ``N_CASES`` cases runs, the same on every machine: how many run does
not depend on the machine's speed, and no case has a time limit (a slow valid case is not a
failure; a hang is pytest-timeout's to stop, not an assertion). The solver backend is forced to
numpy: the optional compiled kernel would add its one-off compile time to a random case.

The v1 ids' reset options are also checked one by one: every option in every form pins what
``info`` shows, and every bad value of every option, alone or in a per-sub-env sequence, is
refused with a ``ValueError`` naming the option.
"""

from __future__ import annotations

import collections
import time

import gymnasium as gym
import numpy as np
import pytest

from vbi_env import fuzz
from vbi_env.envs import V1_IDS
from vbi_env.envs.options import OPTION_KEYS
from vbi_env.fuzz import options as fuzz_options
from vbi_env.fuzz import runner
from vbi_env.fuzz.configs import twelve_metre_span

SEED = 20240611
#: a fixed number of cases (the same ones on every machine, however fast): 15 per target
N_CASES = 15 * len(fuzz.TARGETS)
#: a small, quick v1 env (a 12 m span, 16 road harmonics, 0.1 s episodes)
SMALL_V1 = {
    "bridge": twelve_metre_span(),
    "road": {"harmonics": 16},
    "approach_length": 2.0,
    "decision_interval": 0.1,
    "max_episode_time": 0.1,
}


# a guard against a hang only, not an assertion (measured: 180 cases in 8-15 s on the shared
# 2-core machine)
@pytest.mark.timeout(900)
@pytest.mark.filterwarnings("ignore:.*is out of date.*:DeprecationWarning")
def test_fuzz_only_finite_results_or_a_validation_error():
    counts: collections.Counter = collections.Counter()
    by_target: collections.Counter = collections.Counter()
    done: collections.Counter = collections.Counter()
    failures = []
    t0 = time.perf_counter()
    for case in fuzz.cases(N_CASES, SEED, backend="numpy"):
        outcome = fuzz.run_case(case, n_steps=3, time_limit=None)
        counts[("valid" if case.valid else "mutated", outcome.kind)] += 1
        by_target[(case.target, outcome.kind)] += 1
        done.update(
            steps=outcome.steps,
            invalid_actions=outcome.invalid_actions,
            pinned_resets=outcome.pinned_resets,
            invalid_options=outcome.invalid_options,
        )
        if outcome.kind == "failure":
            failures.append(f"{case.target} {case.mutations}: {outcome.detail}\n  {case.kwargs}")
    total = sum(counts.values())
    print(f"\nfuzz: {total} cases in {time.perf_counter() - t0:.1f} s: {dict(counts)}, {done}")
    assert not failures, "\n".join(failures[:10])
    assert total == N_CASES
    # both kinds of case were exercised, and both allowed outcomes occurred
    assert counts[("valid", "ok")] > 0.2 * total
    assert counts[("mutated", "rejected")] > 0.2 * total
    # every target ran some cases to the end; the v1 ids with pins, refused options and actions
    for target in fuzz.TARGETS:
        assert by_target[(target, "ok")] > 0, target
    assert done["pinned_resets"] > 20 and done["invalid_options"] > 10
    assert done["invalid_actions"] > 10 and done["steps"] > 100


@pytest.fixture(scope="module", params=V1_IDS)
def v1_envs(request):
    """A single and a 3-wide vector env of a v1 id (small and quick)."""
    env = gym.make(request.param, **SMALL_V1)
    venv = gym.make_vec(request.param, 3, vectorization_mode="vector_entry_point", **SMALL_V1)
    env.reset(seed=0)
    venv.reset(seed=0)
    yield env, venv
    env.close()
    venv.close()


#: the forms of a pin on 3 sub-envs: one value (a Python or NumPy scalar, a 0-d array) or one
#: per sub-env (a list with a None entry, a tuple, an array, an object array with None entries)
PIN_FORMS = ("python", "numpy", "0-d", "list", "tuple", "array", "object-array")


def _pins(key, config, form):
    """(options value, pins per sub-env) of a valid pin of ``key`` in ``form`` (3 sub-envs)."""
    rng = np.random.default_rng(3)
    if form in fuzz_options.SCALAR_FORMS:
        a = fuzz_options.valid_value(rng, key, config, form)
        return a, [a] * 3
    a, b = (fuzz_options.valid_value(rng, key, config, "python") for _ in range(2))
    return {
        "list": ([a, None, b], [a, None, b]),
        "tuple": ((b, a, a), [b, a, a]),
        "array": (np.array([a, b, a]), [a, b, a]),
        "object-array": (np.array([None, b, None], dtype=object), [None, b, None]),
    }[form]


@pytest.mark.parametrize("form", PIN_FORMS)
@pytest.mark.parametrize("key", OPTION_KEYS)
def test_every_pin_in_every_form_shows_in_info(v1_envs, key, form):
    env, venv = v1_envs
    value, pins = _pins(key, env.unwrapped.config, form)
    options = fuzz_options.Options({key: value}, pins={key: pins}, what=repr(value))
    _, info = venv.reset(seed=1, options=options.value)
    fuzz_options.check_pins(info, options)
    mask = np.array([False, True, True])
    _, info = venv.reset(options={"reset_mask": mask, **options.value})
    fuzz_options.check_pins(info, options, np.flatnonzero(mask))
    if form in fuzz_options.SCALAR_FORMS:
        _, info = env.reset(seed=1, options=options.value)
        fuzz_options.check_pins(info, fuzz_options.Options(value, pins={key: pins[:1]}))


def test_all_pins_together(v1_envs):
    env, _ = v1_envs
    payload = env.unwrapped.config.payload_levels[-1]
    options = {"road": "smooth", "payload": payload, "initial_speed": 9.5}
    _, info = env.reset(seed=2, options=options)
    assert (info["road_class_index"], info["payload"], info["speed"]) == (0, payload, 9.5)


def _bad_cases():
    config = gym.make(V1_IDS[0], **SMALL_V1).unwrapped.config
    for key in OPTION_KEYS:
        for i, value in enumerate(fuzz_options.bad_values(key, config)):
            yield pytest.param(key, i, id=f"{key}-{i}-{type(value).__name__}")


@pytest.mark.parametrize(("key", "index"), list(_bad_cases()))
def test_every_bad_option_value_is_refused_naming_the_option(v1_envs, key, index):
    env, venv = v1_envs
    value = fuzz_options.bad_values(key, env.unwrapped.config)[index]
    valid = fuzz_options.valid_value(np.random.default_rng(0), key, env.unwrapped.config)
    for target, options in (
        (env, {key: value}),
        (venv, {key: value}),
        (venv, {key: [valid, value, valid]}),
        (venv, {key: [valid, valid]}),  # a sequence of the wrong length
    ):
        with pytest.raises(ValueError) as err:
            target.reset(options=options)
        fuzz_options.check_refusal(err.value, fuzz_options.Options(options, "value", key))


@pytest.mark.parametrize(
    ("options", "fault", "key"),
    [
        ({"speed": 10.0}, "unknown", "speed"),
        ({"road": "A", "Road": "B"}, "unknown", "Road"),
        (5, "not-a-dict", ""),
        (["road", "A"], "not-a-dict", ""),
    ],
)
def test_unknown_options_are_refused(v1_envs, options, fault, key):
    for target in v1_envs:
        with pytest.raises(ValueError) as err:
            target.reset(options=options)
        fuzz_options.check_refusal(err.value, fuzz_options.Options(options, fault, key))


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

    monkeypatch.setattr(runner, "simulate", boom)
    case = fuzz.Case("simulate", {})
    assert fuzz.run_case(case).kind == "failure"


def test_the_classifier_flags_non_finite_results(monkeypatch):
    real = runner.simulate

    def nan_daf(**kwargs):
        res = real(**kwargs)
        res.daf_moment = np.full_like(res.daf_moment, np.nan)
        return res

    monkeypatch.setattr(runner, "simulate", nan_daf)
    case = fuzz.Case("simulate", {"bridge": "simply-supported", "record": ()})
    out = fuzz.run_case(case)
    assert out.kind == "failure" and "daf_moment" in out.detail


def test_the_classifier_accepts_the_validation_error():
    case = fuzz.Case("make:vbi/Crossing-v0", {"sped": 3.0}, ["typo"])
    out = fuzz.run_case(case)
    assert out.kind == "rejected" and "did you mean 'speed'" in out.detail


def test_the_classifier_flags_accepted_bad_options_and_unclear_refusals():
    options = fuzz_options.Options({"road": "Z"}, "value", "road")
    with pytest.raises(AssertionError, match="unclear"):
        fuzz_options.check_refusal(ValueError("bad thing"), options)
    with pytest.raises(AssertionError, match="unclear"):
        fuzz_options.check_refusal(TypeError("options['road'] is not allowed"), options)
    fuzz_options.check_refusal(ValueError("options['road'] = 'Z' is not allowed: ..."), options)
    pinned = fuzz_options.Options({"payload": 0.5}, pins={"payload": [0.5, None]})
    fuzz_options.check_pins({"payload": np.array([0.5, 0.0])}, pinned)
    with pytest.raises(AssertionError, match=r"pinned 0\.5"):
        fuzz_options.check_pins({"payload": np.array([0.0, 0.5])}, pinned)


def test_a_run_reports_each_case_under_its_time_limit():
    seen = []
    targets = ("make:vbi/Braking-v1", "make_vec:vbi/SpeedControl-v1")
    out = fuzz.fuzz(
        4, 5, targets, on_case=lambda c, o: seen.append(o), time_limit=120.0, backend="numpy"
    )
    assert [o for _, o in out] == seen and len(seen) == 4
    assert {o.kind for o in seen} <= {"ok", "rejected", "failure"}
