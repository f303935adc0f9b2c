"""``vbi-bench --suite v1``: score policies on the v1 tasks against constant speeds and an oracle.

Protocol (docs/benchmarks.md, "v1 suite"; sizes in :mod:`agents.suite_v1`):

1. Per task, the constant-speed grid (:func:`agents.oracle.constant_grid`) runs on the
   validation episodes of every road class; the speed of the best mean return is the **best
   single constant speed** (one per task, whatever the road).
2. The grid runs on the test episodes: per episode the single speed's return (R_const) and the
   **hindsight best constant speed** (the grid's best on that episode).
3. The **oracle** (:func:`agents.oracle.optimise_profiles`) optimises a speed profile per test
   episode, starting from its hindsight constant.
4. Each scored policy (a callable ``obs (n, obs_dim) float32 -> actions (n, 1)``, or one per
   training seed) runs on every test episode in each observation mode; its normalised scores
   (:mod:`agents.scores`) are aggregated per (task, observation, road class) and per (task,
   observation) over the road classes.

The references are privileged (they read the exact speed and position from ``info``) and do not
depend on the observation mode (their rows say ``observation = "any"``). Every row records the
package version, the git commit, the env id and the env's config hash.
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from collections.abc import Callable, Iterable, Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from agents.learned_v1 import load_runs
from agents.oracle import constant_grid, optimise_profiles
from agents.plots_v1 import plot_pareto_v1
from agents.plugin import load_callable
from agents.rollout_v1 import policy_controller, run_batch, run_stats
from agents.scores import aggregate, normalised_score, score_matrix
from agents.suite_v1 import (
    FULL,
    OBSERVATIONS,
    QUICK,
    TASKS_V1,
    Budget,
    episode_seeds,
    provenance,
    task_id,
)
from agents.tables import score_cell, score_tables, write_csv
from vbi_env.core import kernels

__all__ = [
    "COLUMNS_V1",
    "EPISODE_COLUMNS_V1",
    "REFERENCES",
    "hold",
    "parser",
    "references",
    "run",
    "run_suite",
    "score_policy",
]

#: the reference rows
REFERENCES: tuple[str, ...] = ("best-constant", "hindsight-constant", "oracle")

#: summary columns
COLUMNS_V1: tuple[str, ...] = (
    "task",
    "env_id",
    "road",
    "observation",
    "policy",
    "runs",
    "episodes",
    "score_iqm",
    "score_iqm_lo",
    "score_iqm_hi",
    "score_mean",
    "score_mean_lo",
    "score_mean_hi",
    "return_mean",
    "daf_mean",
    "travel_time_mean",
    "budget",
    "package_version",
    "git_commit",
    "config_hash",
)
#: per-episode columns
EPISODE_COLUMNS_V1: tuple[str, ...] = (
    "task",
    "road",
    "observation",
    "policy",
    "run",
    "seed",
    "payload",
    "initial_speed",
    "return",
    "score",
    "daf",
    "travel_time",
)


def hold(obs: np.ndarray) -> np.ndarray:
    """The built-in policy ``hold``: u = 0 (no command) on every row: the actuator holds the
    initial speed (docs/model.md §9.1)."""
    return np.zeros((np.asarray(obs).shape[0], 1), dtype=np.float32)


#: policies known by name
BUILTIN: dict[str, Callable[[np.ndarray], np.ndarray]] = {"hold": hold}


def _episodes(split: str, budget: Budget) -> tuple[list[int], list[str]]:
    seeds: list[int] = []
    roads: list[str] = []
    n = budget.test_episodes if split == "test" else budget.validation_episodes
    for road in budget.roads:
        seeds += episode_seeds(split, road, n)
        roads += [road] * n
    return seeds, roads


def references(
    task: str,
    budget: Budget,
    *,
    split: str = "test",
    config: Mapping[str, Any] | None = None,
    log: Any = None,
) -> dict[str, Any]:
    """The three references of every episode of ``split`` (``"test"`` or ``"validation"``).

    Returns a dict: ``seeds``, ``roads``, ``best_speed`` (m/s, chosen on the validation set),
    ``hindsight_speed`` (m/s, per episode) and per reference name of :data:`REFERENCES` a dict
    of per-episode ``return``, ``daf``, ``travel_time``; ``oracle_knots``, ``config_hash``.
    """
    speeds = np.asarray(budget.speeds[_short(task)], dtype=float)
    val_seeds, val_roads = _episodes("validation", budget)
    val = constant_grid(task, val_seeds, val_roads, speeds, config=config)
    best = int(np.argmax(val["return"].mean(axis=0)))
    if split == "validation":
        seeds, roads, grid = val_seeds, val_roads, val
    else:
        seeds, roads = _episodes(split, budget)
        grid = constant_grid(task, seeds, roads, speeds, config=config)
    rows = np.arange(len(seeds))
    hind = np.argmax(grid["return"], axis=1)
    pick = {"best-constant": np.full(len(seeds), best), "hindsight-constant": hind}
    out: dict[str, Any] = {
        "seeds": seeds,
        "roads": roads,
        "best_speed": float(speeds[best]),
        "hindsight_speed": speeds[hind],
    }
    for name, idx in pick.items():
        out[name] = {k: grid[k][rows, idx] for k in ("return", "daf", "travel_time")}
    if log is not None:
        log(f"{task}: best single constant speed {speeds[best]:g} m/s (validation)")
    oracle = optimise_profiles(
        task,
        seeds,
        roads,
        speeds[hind],
        out["hindsight-constant"],
        budget,
        (float(speeds.min()), float(speeds.max())),
        config=config,
        log=log,
    )
    out["oracle"] = {k: oracle[k] for k in ("return", "daf", "travel_time")}
    out["oracle_knots"] = oracle["knots"]
    probe = run_batch(task, seeds[:1], roads[:1], policy_controller(hold), config=config)
    out["config_hash"] = probe.config_hash
    return out


def _short(task: str) -> str:
    tid = task_id(task)
    return next(k for k, v in TASKS_V1.items() if v == tid)


def score_policy(
    policy: Callable[[np.ndarray], Any] | Sequence[Callable[[np.ndarray], Any]],
    task: str = "speed-control",
    *,
    observation: str = "full",
    quick: bool = True,
    refs: Mapping[str, Any] | None = None,
    name: str = "policy",
    log: Any = None,
) -> tuple[list[dict[str, Any]], list[dict[str, Any]]]:
    """Score a policy on one v1 task and observation mode; (summary rows, per-episode rows).

    Parameters
    ----------
    policy : callable or sequence of callables
        ``policy(obs) -> actions``: observations (n, obs_dim) float32 of the v1 env in mode
        ``observation``, actions (n, 1) in [-1, 1]; a sequence: one policy per training seed
        (their scores are aggregated over seeds x episodes).
    task : str
        ``"speed-control"`` or ``"braking"`` (or the v1 env id).
    observation : str
        ``"full"`` or ``"onboard"``.
    quick : bool
        The :data:`~agents.suite_v1.QUICK` budget (else :data:`~agents.suite_v1.FULL`).
    refs : mapping, optional
        :func:`references` of the task for this budget (computed when None).
    name : str
        The policy's name in the rows.

    Returns
    -------
    tuple of lists
        Summary rows (one per road class and one over all, columns :data:`COLUMNS_V1`) and
        per-episode rows (:data:`EPISODE_COLUMNS_V1`).

    Examples
    --------
    >>> rows, _ = score_policy(lambda obs: np.zeros((len(obs), 1)), "braking")  # doctest: +SKIP
    >>> rows[-1]["score_iqm"]  # doctest: +SKIP
    """
    budget = QUICK if quick else FULL
    if observation not in OBSERVATIONS:
        raise ValueError(
            f"observation {observation!r} is not allowed: must be one of {', '.join(OBSERVATIONS)}"
        )
    refs = references(task, budget, log=log) if refs is None else refs
    runs = list(policy) if isinstance(policy, list | tuple) else [policy]
    for i, p in enumerate(runs):
        if not callable(p):
            raise ValueError(f"policy {name!r} run {i} is a {type(p).__name__}, not a callable")
    return _score_known(runs, task, observation, refs, budget, name)


def _rows(task, name, observation, stats, refs, budget, chash, results=None):
    const, oracle = refs["best-constant"]["return"], refs["oracle"]["return"]
    scores = normalised_score(stats["return"], const, oracle)
    roads = np.asarray(refs["roads"])
    order = list(dict.fromkeys(refs["roads"]))
    base = {
        "task": _short(task),
        "env_id": task_id(task),
        "observation": observation,
        "policy": name,
        "runs": scores.shape[0],
        "budget": "full" if budget == FULL else ("quick" if budget == QUICK else "custom"),
        **provenance(),
        "config_hash": chash,
    }
    rows = []
    for road in [*order, "all"]:
        cols = order if road == "all" else [road]
        mask = np.isin(roads, cols)
        agg = aggregate(score_matrix(scores[:, mask], roads[mask], cols), budget.bootstrap_reps)
        rows.append(
            {
                **base,
                "road": road,
                "episodes": int(mask.sum()),
                **{f"score_{k}": v for k, v in agg.items()},
                **{
                    f"{k}_mean": float(stats[k][:, mask].mean())
                    for k in ("return", "daf", "travel_time")
                },
            }
        )
    episodes = [
        {
            "task": base["task"],
            "road": refs["roads"][e],
            "observation": observation,
            "policy": name,
            "run": run,
            "seed": refs["seeds"][e],
            "payload": None if results is None else float(results[0]["payload"][e]),
            "initial_speed": None if results is None else float(results[0]["initial_speed"][e]),
            "return": float(stats["return"][run, e]),
            "score": float(scores[run, e]),
            "daf": float(stats["daf"][run, e]),
            "travel_time": float(stats["travel_time"][run, e]),
        }
        for run in range(scores.shape[0])
        for e in range(scores.shape[1])
    ]
    return rows, episodes


def run_suite(
    tasks: Iterable[str],
    policies: Mapping[str, Any],
    *,
    observations: Iterable[str] = OBSERVATIONS,
    budget: Budget = FULL,
    model_dir: str | Path | None = None,
    log: Any = None,
) -> tuple[list[dict[str, Any]], list[dict[str, Any]], dict[str, Any]]:
    """The v1 suite: references and every policy on every (task, observation mode).

    ``policies``: name -> policy callable (or a list, one per training seed). ``model_dir``:
    also the trained runs found there (:func:`agents.learned_v1.load_runs`), one row per
    (algorithm, task, observation) over its seeds. Returns the
    summary rows, the per-episode rows and a record of the run (budget, best speeds, oracle
    knots, provenance).
    """
    rows: list[dict[str, Any]] = []
    episodes: list[dict[str, Any]] = []
    record: dict[str, Any] = {"budget": budget.to_dict(), **provenance(), "tasks": {}}
    for task in tasks:
        start = time.perf_counter()
        refs = references(task, budget, log=log)
        for name in REFERENCES:
            stats = {k: np.asarray(refs[name][k])[None, :] for k in refs[name]}
            more, more_eps = _rows(task, name, "any", stats, refs, budget, refs["config_hash"])
            rows += more
            episodes += more_eps
        for obs_mode in observations:
            learned = {} if model_dir is None else load_runs(model_dir, _short(task), obs_mode)
            for name, pol in {**policies, **learned}.items():
                more, more_eps = _score_known(pol, task, obs_mode, refs, budget, name)
                rows += more
                episodes += more_eps
        record["tasks"][_short(task)] = {
            "best_speed": refs["best_speed"],
            "oracle_knots": np.asarray(refs["oracle_knots"]).round(6).tolist(),
            "seconds": round(time.perf_counter() - start, 1),
        }
        if log is not None:
            log(f"{task}: done in {time.perf_counter() - start:.1f} s")
    return rows, episodes, record


def _score_known(pol, task, observation, refs, budget, name):
    runs = list(pol) if isinstance(pol, list | tuple) else [pol]
    config = {"observation": observation}
    results = [
        run_batch(task, refs["seeds"], refs["roads"], policy_controller(p), config=config)
        for p in runs
    ]
    stats = run_stats(results)
    return _rows(task, name, observation, stats, refs, budget, results[0].config_hash, results)


#: the columns of the v1 tables: (header, cell of a summary row)
_COLUMNS_MD = (
    ("task", lambda r: r["task"]),
    ("road", lambda r: r["road"]),
    ("observation", lambda r: r["observation"]),
    ("policy", lambda r: r["policy"]),
    ("runs x episodes", lambda r: f"{r['runs']} x {r['episodes']}"),
    ("score IQM [95 % CI]", lambda r: score_cell(r, "iqm")),
    ("score mean [95 % CI]", lambda r: score_cell(r, "mean")),
    ("return", lambda r: f"{r['return_mean']:.3f}"),
    ("DAF", lambda r: f"{r['daf_mean']:.4f}"),
    ("travel time (s)", lambda r: f"{r['travel_time_mean']:.2f}"),
)


def markdown_v1(rows: Sequence[Mapping[str, Any]]) -> str:
    """Two Markdown tables: per observation mode (all road classes) and per road class."""
    return score_tables(
        rows, _COLUMNS_MD, ("Per observation mode (all road classes)", "Per road class")
    )


def parser(parents: Sequence[argparse.ArgumentParser] = ()) -> argparse.ArgumentParser:
    """The options of ``vbi-bench --suite v1`` (``parents``: ``vbi-bench``'s ``--suite``)."""
    p = argparse.ArgumentParser(
        prog="vbi-bench --suite v1",
        description="Score policies on the v1 tasks: 0 = best single constant speed, 1 = oracle.",
        parents=list(parents),
    )
    p.add_argument("--tasks", nargs="+", default=list(TASKS_V1), metavar="TASK")
    p.add_argument("--observations", nargs="+", default=list(OBSERVATIONS), metavar="MODE")
    p.add_argument(
        "--policy",
        action="append",
        default=None,
        metavar="POLICY",
        help="'hold' (u = 0) or an importable 'module:callable' mapping obs (n, obs_dim) to "
        "actions (n, 1); repeatable (default: hold)",
    )
    p.add_argument(
        "--quick",
        action="store_true",
        help="road classes A and D, 2 test and 2 validation episodes each, 5 grid speeds, "
        "oracle 6 x 3 (population x generations) with 4 knots, 200 bootstrap resamples",
    )
    p.add_argument(
        "--models",
        type=Path,
        default=None,
        help="also score the trained runs in this directory (scripts/train_v1.py), e.g. "
        "benchmarks/v1/models",
    )
    p.add_argument("--out", type=Path, default=Path("results_v1.csv"), help="summary CSV")
    p.add_argument("--episodes-out", type=Path, default=None, help="per-episode CSV")
    p.add_argument("--record", type=Path, default=None, help="JSON record (budget, speeds)")
    p.add_argument("--plot", type=Path, default=None, help="DAF-against-travel-time figure")
    p.add_argument("--threads", type=int, default=1, help="kernel threads (default 1)")
    return p


def run(args: argparse.Namespace) -> int:
    """Run ``vbi-bench --suite v1`` on the parsed options: exit status 0, or 2 on bad input."""
    start = time.perf_counter()

    def log(msg: str) -> None:
        print(msg, file=sys.stderr, flush=True)

    try:
        tasks = [task_id(t) for t in args.tasks]
        for mode in args.observations:
            if mode not in OBSERVATIONS:
                raise ValueError(
                    f"--observations {mode!r} is not allowed: must be in {', '.join(OBSERVATIONS)}"
                )
        policies = {
            name: BUILTIN[name] if name in BUILTIN else load_callable(name)
            for name in (args.policy or ["hold"])
        }
        kernels.set_threads(max(1, args.threads))
        budget = QUICK if args.quick else FULL
        rows, episodes, record = run_suite(
            tasks,
            policies,
            observations=args.observations,
            budget=budget,
            model_dir=args.models,
            log=log,
        )
    except (ValueError, FileNotFoundError) as err:
        print(f"vbi-bench: error: {err}", file=sys.stderr)
        return 2
    write_csv(args.out, rows, COLUMNS_V1)
    if args.episodes_out is not None:
        write_csv(args.episodes_out, episodes, EPISODE_COLUMNS_V1)
    if args.record is not None:
        args.record.write_text(json.dumps(record, indent=1) + "\n")
    if args.plot is not None:
        args.plot.parent.mkdir(parents=True, exist_ok=True)
        plot_pareto_v1(args.plot, rows)
    print(markdown_v1(rows))
    log(f"vbi-bench --suite v1: wrote {args.out} in {time.perf_counter() - start:.1f} s")
    return 0
