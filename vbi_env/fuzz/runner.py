"""Running a fuzz case and classifying its outcome.

:func:`run_case` runs a :class:`~vbi_env.fuzz.cases.Case`. Only two outcomes are allowed:

- ``"ok"``: finite results (every array of the :class:`~vbi_env.CrossingResult`, or every
  observation, reward and numeric ``info`` entry of a few env steps);
- ``"rejected"``: a ``ValueError`` whose message names the field, the value and what is
  allowed (the package's ``<field> = <value> is not allowed: ...`` wording, or ``unknown key``);
  for a ``"traffic"`` case a :class:`~vbi_env.errors.ConfigError`, nothing else.

An env case takes a few steps with random actions (:func:`random_action`: some NaN, inf, of
the wrong shape or type, which must raise the package's ``ValueError`` and change nothing; some
out of range, which are clipped), and resets with random options
(:func:`vbi_env.fuzz.options.random_options`): the v1 ids' pins in every form, which ``info``
must show, and faults, which must raise a ``ValueError`` naming the option; every other id must
refuse every option.

A ``simulate`` case still integrating at its time limit (it reported progress: validation
passed and the run is merely long, e.g. 10^7 steps) is ``"long"``, stopped, and not a failure;
one that times out before any progress is a failure (a long computation before validation).

Anything else (another exception, a ``ValueError`` in other words, a NaN/inf anywhere, a
numpy ``RuntimeWarning``, options or actions accepted that must be refused, valid pins refused
or not applied) is a ``"failure"``.
"""

from __future__ import annotations

import math
import re
import signal
import traceback
import warnings
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import gymnasium as gym
import numpy as np

from vbi_env.config import ConfigError
from vbi_env.core import CrossingResult, DtWarning, simulate
from vbi_env.envs import ACTUATOR_IDS, ENV_DEFINITIONS
from vbi_env.fuzz.cases import TARGETS, Case, cases
from vbi_env.fuzz.configs import small_bridge
from vbi_env.fuzz.options import check_pins, check_refusal, random_options
from vbi_env.study.config import StudyConfig

__all__ = [
    "MESSAGE",
    "CaseTimeout",
    "NonFiniteResult",
    "Outcome",
    "fuzz",
    "random_action",
    "run_case",
    "warm_up",
]

#: the package's error wording: "<field> = <value> is not allowed: <what is allowed>"
MESSAGE = re.compile(
    r"(\S+ = .+ is not allowed: \S)|(unknown key .+ in \S+)|(not allowed: \S)"
    r"|(key '\S+' in \S+ belongs in )"  # the study layer: a key in the wrong table
)
#: the probability that a reset of an env case passes options: valid pins at a v1 id's first
#: and later resets; options with a fault after the first reset (a v1 id's, or any option on
#: another id). A first reset always succeeds: gymnasium's passive env checker fails the first
#: step after a first reset that raised.
P_OPTIONS = {"pins": 0.6, "fault-v1": 0.4, "fault-other": 0.1}


@dataclass
class Outcome:
    """How a case ended.

    ``kind`` is ``"ok"``, ``"rejected"``, ``"long"`` or ``"failure"``, ``detail`` the message;
    then the counts of env steps, invalid actions refused, resets with pins and bad options
    refused.
    """

    kind: str
    detail: str = ""
    steps: int = 0
    invalid_actions: int = 0
    pinned_resets: int = 0
    invalid_options: int = 0


class NonFiniteResult(AssertionError):
    """A NaN or inf in results, observations, rewards or info."""


def _assert_finite(name: str, value: Any) -> None:
    if isinstance(value, dict):
        for k, v in value.items():
            _assert_finite(f"{name}[{k!r}]", v)
        return
    if value is None or isinstance(value, str | bool | np.bool_ | int):
        return
    arr = np.asarray(value)
    if arr.dtype == object:
        for i, v in enumerate(arr.ravel()):
            _assert_finite(f"{name}[{i}]", v)
        return
    if arr.dtype.kind in "biu":
        return
    if arr.dtype.kind in "fc" and not np.all(np.isfinite(arr)):
        raise NonFiniteResult(f"{name} is not finite: {arr!r}"[:400])


def _check_result(res: CrossingResult) -> None:
    for key, value in vars(res).items():
        if key != "model_info":
            _assert_finite(f"result.{key}", value)


def random_action(
    rng: np.random.Generator, space: gym.Space, batch: int | None
) -> tuple[Any, bool]:
    """Draw a random action: usually valid (possibly out of range), sometimes invalid."""
    r = rng.random()
    shape = () if batch is None else (batch,)
    if r < 0.12:  # invalid: NaN, wrong shape, string, wrong type
        bad = [
            np.full((*shape, 1), np.nan),
            np.zeros((*shape, 3)),
            "up",
            np.array([[[1.0]]]),
            [math.inf],
            1j,
            np.ones(shape or (1,)) * 2 if isinstance(space, gym.spaces.Discrete) else None,
        ]
        choice = bad[int(rng.integers(len(bad)))]
        if choice is None:
            choice = np.full((*shape, 1), -np.inf)
        return choice, True
    if isinstance(space, gym.spaces.Discrete):
        return (0 if batch is None else np.zeros(batch, dtype=np.int64)), False
    if r < 0.3:  # out of range: clipped
        return rng.uniform(-50, 50, size=(*shape, 1)).astype(np.float32), False
    return rng.uniform(-1, 1, size=(*shape, 1)).astype(np.float32), False


def _reset(
    env: Any, rng: np.random.Generator, v1: bool, out: Outcome, seed: int | None = None
) -> tuple[np.ndarray, dict]:
    """Reset ``env``, a v1 id's with random valid pins with some probability.

    The pins must show in ``info``; a vector env's after its first reset are sometimes those
    of some sub-envs only (``reset_mask``).
    """
    if not v1 or rng.random() >= P_OPTIONS["pins"]:
        return env.reset(seed=seed)
    batch = getattr(env, "num_envs", 1)
    options = random_options(rng, env.unwrapped.config, batch, True, p_bad=0.0)
    rows = None
    try:
        if hasattr(env, "num_envs") and seed is None and rng.random() < 0.3:
            mask = rng.random(batch) < 0.5
            mask[int(rng.integers(batch))] = True
            rows = np.flatnonzero(mask)
            obs, info = env.reset(options={"reset_mask": mask, **options.value})
        else:
            obs, info = env.reset(seed=seed, options=options.value)
    except ValueError as err:  # not the config's rejection: the options are valid
        raise AssertionError(f"valid {options.what} refused: {err}") from err
    check_pins(info, options, rows)
    out.pinned_resets += 1
    return obs, info


def _refused_reset(env: Any, rng: np.random.Generator, v1: bool, out: Outcome) -> None:
    """Reset with options with a fault, with some probability: it must be refused, naming it.

    On a v1 id, a fault of :func:`~vbi_env.fuzz.options.random_options`; on another id, any
    option.
    """
    if rng.random() >= P_OPTIONS["fault-v1" if v1 else "fault-other"]:
        return
    batch = getattr(env, "num_envs", 1)
    options = random_options(rng, env.unwrapped.config, batch, v1, p_bad=1.0)
    try:
        env.reset(options=options.value)
    except ValueError as err:
        check_refusal(err, options)
        out.invalid_options += 1
        return
    raise AssertionError(f"{options.what} accepted")


def _run_env(case: Case, rng: np.random.Generator, n_steps: int) -> Outcome:
    kind, env_id = case.target.split(":", 1)
    kw = dict(case.kwargs)
    if kind == "make":
        env = gym.make(env_id, **kw)
        batch = None
    else:
        env = gym.make_vec(env_id, num_envs=2, vectorization_mode="vector_entry_point", **kw)
        batch = 2
    out = Outcome("ok")
    v1 = env_id in ACTUATOR_IDS  # the v1 ids and their v2 ids take the reset pins
    try:
        obs, info = _reset(env, rng, v1, out, seed=case.seed)
        _check_obs(env, obs, batch)
        _assert_finite("reset info", info)
        _refused_reset(env, rng, v1, out)  # and the episode goes on
        space = env.action_space if batch is None else env.single_action_space
        for _ in range(n_steps):
            action, invalid = random_action(rng, space, batch)
            if invalid:
                try:
                    env.step(action)
                except ValueError as err:
                    out.invalid_actions += 1
                    if not MESSAGE.search(str(err)) and "is not allowed" not in str(err):
                        raise AssertionError(f"unclear action error: {err}") from err
                    continue
                raise AssertionError(f"invalid action {action!r} accepted")
            obs, reward, terminated, truncated, info = env.step(action)
            out.steps += 1
            _check_obs(env, obs, batch)
            _assert_finite("reward", reward)
            _assert_finite("info", info)
            done = np.any(np.asarray(terminated) | np.asarray(truncated))
            if done and batch is None:
                obs, info = _reset(env, rng, v1, out)
                _check_obs(env, obs, batch)
        if batch is not None and v1:  # pins on a running vector env (some sub-envs only)
            obs, _ = _reset(env, rng, v1, out)
            _check_obs(env, obs, batch)
    finally:
        env.close()
    return out


def _check_obs(env: Any, obs: np.ndarray, batch: int | None) -> None:
    _assert_finite("observation", obs)
    space = env.observation_space
    if obs.dtype != np.float32 or obs.shape != space.shape:
        raise AssertionError(f"observation {obs.dtype} {obs.shape} does not fit {space}")


class CaseTimeout(Exception):
    """A case ran longer than its time limit (a long computation that validation missed)."""


def _alarm(signum, frame) -> None:
    """Handle the time limit's signal: a timeout, unless numba is compiling.

    Interrupting a compile leaves its dispatcher unusable, and compile time is not the case's
    fault: look again later.
    """
    f = frame
    while f is not None:
        if f.f_globals.get("__name__", "").startswith(("numba", "llvmlite")):
            signal.setitimer(signal.ITIMER_REAL, 2.0)
            return
        f = f.f_back
    raise CaseTimeout


def run_case(case: Case, n_steps: int = 3, time_limit: float | None = 30.0) -> Outcome:
    """Run ``case``; classify the outcome (see the module docstring).

    ``time_limit`` (s, POSIX only): a case running longer is a failure (validation must reject
    a config before any long computation).
    """
    rng = np.random.default_rng(case.seed)
    use_alarm = time_limit is not None and hasattr(signal, "setitimer")
    started = []
    if case.target in ("simulate", "traffic") and "progress" not in case.kwargs:
        case = Case(
            case.target,
            {**case.kwargs, "progress": lambda d, n: started.append(d)},
            case.mutations,
            case.seed,
        )
    if use_alarm:
        previous = signal.signal(signal.SIGALRM, _alarm)
        signal.setitimer(signal.ITIMER_REAL, time_limit)
    try:
        return _run_case(case, rng, n_steps)
    except CaseTimeout:
        if started:  # validated and integrating (progress reported): a long run, not a hang
            return Outcome("long", f"stopped after {time_limit:g} s at step {started[-1]}")
        return Outcome("failure", f"timeout: still running after {time_limit:g} s")
    finally:
        if use_alarm:
            signal.setitimer(signal.ITIMER_REAL, 0)
            signal.signal(signal.SIGALRM, previous)


def _run_case(case: Case, rng: np.random.Generator, n_steps: int) -> Outcome:
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", DtWarning)
            warnings.simplefilter("ignore", UserWarning)  # gymnasium's passive checker
            warnings.simplefilter("error", RuntimeWarning)
            if case.target in ("simulate", "traffic"):
                res = simulate(**case.kwargs)
                _check_result(res)
                return Outcome("ok")
            if case.target == "study":
                StudyConfig.from_dict(case.kwargs).validate_cells()
                return Outcome("ok")
            return _run_env(case, rng, n_steps)
    except NonFiniteResult as err:
        return Outcome("failure", f"non-finite: {err}")
    except ValueError as err:
        msg = str(err)
        if type(err).__module__.startswith("numpy") or not MESSAGE.search(msg):
            return Outcome("failure", f"unclear ValueError ({type(err).__name__}): {msg[:300]}")
        if case.target == "traffic" and not isinstance(err, ConfigError):
            return Outcome("failure", f"not a ConfigError ({type(err).__name__}): {msg[:300]}")
        return Outcome("rejected", msg[:300])
    except CaseTimeout:
        raise
    except Exception as err:  # every other exception is a finding
        tb = traceback.format_exception(type(err), err, err.__traceback__)
        where = next((ln.strip() for ln in reversed(tb) if "vbi_env" in ln), "")
        return Outcome("failure", f"{type(err).__name__}: {str(err)[:300]} @ {where}")


def warm_up() -> None:
    """Compile the optional numba kernels first, outside any case's time limit.

    A compile interrupted by the time limit's signal would leave numba's dispatcher unusable.
    """
    small = small_bridge()
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        for backend in ("auto", "numba", "numpy"):
            simulate(small, road="A", seeds=[0, 1], record=(), backend=backend)
        for env_id in ENV_DEFINITIONS:
            kw = {"bridge": small, "road": {"class": "A", "harmonics": 8}, "approach_length": 1.0}
            env = gym.make(env_id, **kw)
            env.reset(seed=0)
            env.step(env.action_space.sample())
            venv = gym.make_vec(env_id, 2, vectorization_mode="vector_entry_point", **kw)
            venv.reset(seed=0)
            venv.step(venv.action_space.sample())


def fuzz(
    n: int,
    seed: int = 0,
    targets: tuple[str, ...] = TARGETS,
    p_mutate: float = 0.6,
    n_steps: int = 3,
    on_case: Callable[[Case, Outcome], None] | None = None,
    time_limit: float | None = 30.0,
    backend: str | None = None,
) -> list[tuple[Case, Outcome]]:
    """Run and classify the cases of :func:`~vbi_env.fuzz.cases.cases`."""
    out = []
    for case in cases(n, seed, targets, p_mutate, backend):
        outcome = run_case(case, n_steps, time_limit)
        out.append((case, outcome))
        if on_case is not None:
            on_case(case, outcome)
    return out
