"""Names of the benchmark's tasks, policies, seeds and model files.

- Tasks: ``speed-control`` (``vbi/SpeedControl-v0``) and ``braking`` (``vbi/Braking-v0``), with
  their default configs; a full env id is accepted too.
- Policies: ``constant-speed-<v>`` (any speed v in m/s, e.g. ``constant-speed-10``),
  ``rule-based``, ``constant-deceleration`` (baselines, :mod:`agents.policies`), ``ppo`` and
  ``sac`` (the trained models of ``benchmarks/models``, :mod:`agents.learned`).
- Seeds: training uses env seeds in ``TRAIN_SEEDS`` = [0, 10 000); the benchmark's fixed test
  seeds are 10 000 + i (i = 0 ... N - 1). Both sides check the split
  (:func:`check_test_seeds`, :func:`check_train_seeds`).
"""

from __future__ import annotations

import difflib
import json
import math
import numbers
import re
from collections.abc import Iterable, Mapping, Sequence
from pathlib import Path
from typing import Any

from agents.learned import ALGOS, load_policy
from agents.policies import ConstantDeceleration, ConstantSpeed, Policy, RuleBased, TaskSpec
from vbi_env.envs import V0_CONTROL_IDS, V0_IDS

__all__ = [
    "ALGOS",
    "BASELINE_POLICIES",
    "DEFAULT_MODEL_DIR",
    "DEFAULT_POLICIES",
    "TASKS",
    "TEST_SEED_START",
    "TRAIN_SEEDS",
    "benchmark_seeds",
    "check_policy_name",
    "check_test_seeds",
    "check_train_seeds",
    "constant_speed_name",
    "env_config_from_json",
    "make_policy",
    "model_path",
    "resolve_task",
    "task_name",
]


def _short_name(env_id: str) -> str:
    """``"vbi/SpeedControl-v0"`` -> ``"speed-control"``: the id's name, hyphenated, lower case."""
    name = env_id.split("/")[-1].rsplit("-v", 1)[0]
    return re.sub(r"(?<!^)(?=[A-Z])", "-", name).lower()


#: benchmark task name -> env id (each with the id's default config): the env ids whose action
#: changes the truck's speed (``vbi_env.envs.V0_CONTROL_IDS``), in their order
TASKS: dict[str, str] = {_short_name(env_id): env_id for env_id in V0_CONTROL_IDS}

#: baselines of the benchmark table (any ``constant-speed-<v>`` is valid too)
BASELINE_POLICIES: tuple[str, ...] = (
    "constant-speed-8",
    "constant-speed-10",
    "constant-speed-12",
    "constant-speed-14",
    "rule-based",
    "constant-deceleration",
)
#: policies of the benchmark table
DEFAULT_POLICIES: tuple[str, ...] = (*BASELINE_POLICIES, *ALGOS)

#: env seeds reserved for training: [0, 10 000)
TRAIN_SEEDS = range(0, 10_000)
#: first fixed test seed; test episode i uses seed TEST_SEED_START + i
TEST_SEED_START = 10_000

#: where the committed models live (``<algo>_<task>.zip`` + ``_vecnormalize.pkl`` + ``.json``)
DEFAULT_MODEL_DIR = Path(__file__).resolve().parent.parent / "benchmarks" / "models"

_CONSTANT_SPEED = re.compile(r"^constant-speed-(?P<v>[0-9]+(\.[0-9]+)?)$")


def _valid_policies() -> str:
    return "constant-speed-<v> (v in m/s, e.g. constant-speed-10), rule-based, " + ", ".join(
        ("constant-deceleration", *ALGOS)
    )


def resolve_task(task: str) -> str:
    """Env id of a benchmark task name (``speed-control``, ``braking``) or of an env id."""
    if task in TASKS:
        return TASKS[task]
    if task in TASKS.values():
        return task
    close = difflib.get_close_matches(task, [*TASKS, *TASKS.values()], n=1)
    hint = f"; did you mean {close[0]!r}?" if close else ""
    raise ValueError(
        f"unknown task {task!r}: valid tasks are {', '.join(TASKS)} "
        f"(or their env ids {', '.join(TASKS.values())}){hint}"
    )


def task_name(task: str) -> str:
    """Short benchmark name (``speed-control``, ``braking``) of a task name or env id."""
    env_id = resolve_task(task)
    return next(name for name, eid in TASKS.items() if eid == env_id)


def check_policy_name(name: str) -> str:
    """``name`` if it is a valid policy name, else ValueError listing the valid ones."""
    if not isinstance(name, str):
        raise ValueError(f"policy name {name!r} is not allowed: must be a string")
    if _CONSTANT_SPEED.match(name) or name in ("rule-based", "constant-deceleration", *ALGOS):
        return name
    close = difflib.get_close_matches(name, DEFAULT_POLICIES, n=1)
    hint = f"; did you mean {close[0]!r}?" if close else ""
    raise ValueError(f"unknown policy {name!r}: valid policies are {_valid_policies()}{hint}")


def make_policy(
    name: str,
    env: Any = "vbi/SpeedControl-v0",
    *,
    config: Mapping[str, Any] | None = None,
    model_dir: str | Path | None = None,
    **params: Any,
) -> Policy:
    """The policy ``name`` bound to ``env`` (an env id, with ``config``, or an env object).

    ``params`` go to the baseline's constructor (e.g. ``bridge_speed=8.0`` for
    ``rule-based``). ``ppo``/``sac`` load ``<model_dir>/<algo>_<task>.zip`` (default
    ``benchmarks/models``) for the env's task; on ``vbi/Crossing-v0`` every policy is the no-op.
    Unknown names raise ValueError listing the valid ones; missing model files raise
    FileNotFoundError naming the file.
    """
    check_policy_name(name)
    if isinstance(env, str) and env not in V0_IDS:
        env = resolve_task(env)
    spec = TaskSpec.from_env(env, config)
    m = _CONSTANT_SPEED.match(name)
    if m:
        policy: Policy = ConstantSpeed(spec, float(m["v"]), **params)
    elif name == "rule-based":
        policy = RuleBased(spec, **params)
    elif name == "constant-deceleration":
        policy = ConstantDeceleration(spec, **params)
    else:
        if spec.control == "none":
            policy = ConstantSpeed(spec, 1.0)  # the no-op; the speed is fixed by the env
        else:
            path = model_path(name, task_name(spec.env_id), model_dir)
            policy = load_policy(path, spec, **params)
    policy.name = name
    return policy


def model_path(algo: str, task: str, model_dir: str | Path | None = None) -> Path:
    """``<model_dir>/<algo>_<task>.zip`` (``model_dir`` default: ``benchmarks/models``)."""
    if algo not in ALGOS:
        raise ValueError(f"unknown algorithm {algo!r}: valid algorithms are {', '.join(ALGOS)}")
    directory = DEFAULT_MODEL_DIR if model_dir is None else Path(model_dir)
    return directory / f"{algo}_{task_name(task)}.zip"


def benchmark_seeds(episodes: int, start: int = TEST_SEED_START) -> list[int]:
    """The fixed test seeds start, start + 1, ..., start + episodes - 1."""
    if isinstance(episodes, bool) or not isinstance(episodes, int) or episodes < 1:
        raise ValueError(f"episodes = {episodes!r} is not allowed: must be an integer >= 1")
    return check_test_seeds(range(start, start + episodes))


def check_test_seeds(
    seeds: Iterable[int], training_seeds: Sequence[range] | None = None
) -> list[int]:
    """The seeds as a list, if none is a training seed; else ValueError naming them.

    ``training_seeds``: extra ranges to exclude (e.g. those recorded with a model); the
    reserved :data:`TRAIN_SEEDS` are always excluded.
    """
    out = []
    for s in seeds:
        if isinstance(s, bool) or not isinstance(s, numbers.Integral) or s < 0:
            raise ValueError(f"seed {s!r} is not allowed: seeds must be integers >= 0")
        out.append(int(s))
    if not out:
        raise ValueError("the seed list is empty: give at least one test seed")
    if len(set(out)) != len(out):
        dup = sorted({s for s in out if out.count(s) > 1})
        raise ValueError(f"the test seeds repeat: {_short(dup)}; give each seed once")
    ranges = [TRAIN_SEEDS, *(training_seeds or ())]
    bad = sorted({s for s in out for r in ranges if s in r})
    if bad:
        raise ValueError(
            f"test seeds {_short(bad)} overlap the training seeds "
            f"({', '.join(_range_text(r) for r in ranges)}): test seeds must be >= "
            f"{TEST_SEED_START} (the default test seeds are {TEST_SEED_START} + i)"
        )
    return out


def check_train_seeds(seed: int, n_envs: int) -> range:
    """The env seeds seed ... seed + n_envs - 1 of a training run, if all lie in TRAIN_SEEDS."""
    if isinstance(seed, bool) or not isinstance(seed, numbers.Integral) or seed < 0:
        raise ValueError(f"seed = {seed!r} is not allowed: must be an integer >= 0")
    seeds = range(int(seed), int(seed) + int(n_envs))
    if seeds.stop > TRAIN_SEEDS.stop:
        raise ValueError(
            f"training env seeds {_range_text(seeds)} (seed {seed} + n_envs {n_envs}) overlap "
            f"the test seeds (>= {TEST_SEED_START}): training seeds must lie in "
            f"{_range_text(TRAIN_SEEDS)}"
        )
    return seeds


def _range_text(r: range) -> str:
    return f"[{r.start}, {r.stop})"


def _short(values: Sequence[int], n: int = 8) -> str:
    text = ", ".join(map(str, values[:n]))
    return f"[{text}{', ...' if len(values) > n else ''}] ({len(values)} seed(s))"


def constant_speed_name(speed: float) -> str:
    """Registry name of the constant-speed policy at ``speed`` m/s (``constant-speed-10``)."""
    if not (math.isfinite(speed) and speed > 0):
        raise ValueError(f"speed = {speed!r} m/s is not allowed: must be a positive number")
    text = f"{speed:.2f}".rstrip("0").rstrip(".")
    return f"constant-speed-{text}"


def env_config_from_json(text: str | None) -> dict[str, Any]:
    """Env config keys from a JSON object (``--env-config``); ValueError naming the problem."""
    if text is None:
        return {}
    try:
        value = json.loads(text)
    except json.JSONDecodeError as err:
        raise ValueError(f"--env-config {text!r} is not valid JSON: {err}") from None
    if not isinstance(value, dict):
        raise ValueError(f"--env-config {text!r} is not allowed: must be a JSON object")
    return value
