"""``vbi-bench --suite v2``: policies against references that bound, on a drawn test set.

The protocol (docs/benchmarks.md "v2 suite"): for each task, the information ladder and the
optimiser (:mod:`agents.references`) on the test episodes of every test seed S
(:func:`agents.suite_v2.draw_test_seeds`), then every policy in every observation mode on the same
episodes. The upper reference of an episode is the **best known** return: the optimiser's or
any scored policy's, whichever is higher (:func:`agents.references.best_known`); each row
reports on how many episodes it beat the optimiser.

**Scores** are normalised per condition (task x test set x road class) with the condition's mean
reference returns (:func:`agents.scores.condition_normalised_score`): 0 = the mean return of the
best single constant speed, 1 = the mean best-known return. Aggregates: IQM and mean of the
scores of a score matrix (rows: run x episode within its road class; columns: road classes)
with 95 % stratified-bootstrap CIs (:func:`agents.scores.aggregate`); raw return, DAF and
travel time beside every score.

Policies: ``policy(obs) -> actions`` (n, 1) in [-1, 1] on the observations of the row's mode;
a policy may define ``reset(n)`` (called after each batch reset). Built-in factories
(:data:`BUILTIN_V2`) make one per (task, observation mode); ``--policy module:callable`` adds an
observation-mode-independent one.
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

from agents.bench_v1 import hold
from agents.experts import BrakingExpert, SpeedControlExpert
from agents.learned_v1 import parse_run_stem
from agents.oracle import constant_grid
from agents.plots_v1 import plot_learning_curves_v2, plot_pareto_v1
from agents.plugin import load_callable
from agents.policy_search import load_policy as load_search_policy
from agents.references import LADDER, best_known, ladder, optimise, replay
from agents.rollout_v1 import policy_controller, run_batch, run_stats
from agents.scores import aggregate, condition_normalised_score, ranking_agreement, score_matrix
from agents.suite_v1 import provenance
from agents.suite_v2 import (
    FULL_V2,
    OBSERVATIONS_V2,
    PUBLISHED_TEST_SEED,
    QUICK_V2,
    TASKS_V2,
    BudgetV2,
    draw_test_seeds,
    short_task,
    task_id_v2,
    validation_seeds,
)
from agents.tables import score_cell, score_tables, write_csv
from agents.training import load_policy as load_trained_policy
from vbi_env.core import kernels

__all__ = [
    "BUILTIN_V2",
    "COLUMNS_V2",
    "EPISODE_COLUMNS_V2",
    "episodes_v2",
    "learned_runs",
    "markdown_v2",
    "parser",
    "references_v2",
    "run",
    "run_suite_v2",
]

#: summary CSV columns
COLUMNS_V2: tuple[str, ...] = (
    "task",
    "env_id",
    "test_seed",
    "observation",
    "policy",
    "runs",
    "road",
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
    "beats_optimiser",
    "budget",
    "package_version",
    "git_commit",
    "config_hash",
)
#: per-episode CSV columns
EPISODE_COLUMNS_V2: tuple[str, ...] = (
    "task",
    "test_seed",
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

#: a policy factory: (task id, observation mode) -> policy, a list of policies (one per run),
#: or None where the policy does not apply to that mode
PolicyFactory = Callable[[str, str], Any]


def _hold(task: str, observation: str) -> Callable[[np.ndarray], np.ndarray]:
    """The v1 suite's built-in ``hold`` (u = 0), the same in every task and mode."""
    return hold


def _expert(task: str, observation: str) -> Any:
    """The task's expert (:mod:`agents.experts`) for the observation mode."""
    if short_task(task) == "braking":
        return BrakingExpert.for_env(observation=observation)
    return SpeedControlExpert.for_env(observation=observation)


#: policies known by name
BUILTIN_V2: dict[str, PolicyFactory] = {"hold": _hold, "expert": _expert}


def _finished(record: Mapping[str, Any]) -> bool:
    """Whether a run's record says it reached its budget (RL: ``complete``; the search: its
    generations)."""
    if "curve" in record:
        return len(record["curve"]) > int(record.get("settings", {}).get("generations", 0))
    return bool(record.get("complete"))


def learned_runs(model_dir: str | Path) -> dict[str, PolicyFactory]:
    """The learned rows of a model directory: one factory per algorithm, its runs the seeds.

    Files: ``cmaes_<task>_<observation>_s<seed>.json`` (:mod:`agents.policy_search`) and
    ``<algo>_<task>_<observation>_s<seed>.zip`` with its record (:mod:`agents.training`, the
    set-point runs); only finished runs (their budget reached). A factory gives, for a (task,
    observation), the list of that algorithm's runs there (sorted by seed), or None where it
    has none.
    """
    d = Path(model_dir)
    if not d.is_dir():
        raise FileNotFoundError(f"--models {str(d)!r} is not a directory")
    found: dict[str, dict[tuple[str, str], list[tuple[int, Path]]]] = {}
    for path in sorted(d.glob("*.json")):
        name = parse_run_stem(path.stem)
        if name is None or (name.algo != "cmaes" and not path.with_suffix(".zip").exists()):
            continue
        if not _finished(json.loads(path.read_text(encoding="utf-8"))):
            continue  # a run still training (or stopped early): not a result yet
        runs = found.setdefault(name.algo, {}).setdefault((name.task, name.observation), [])
        runs.append((name.seed, path))

    def factory(algo: str) -> PolicyFactory:
        load = load_search_policy if algo == "cmaes" else load_trained_policy

        def make(task: str, observation: str) -> list[Any] | None:
            runs = found[algo].get((short_task(task), observation))
            return None if not runs else [load(p) for _, p in sorted(runs)]

        return make

    return {algo.upper() if algo != "cmaes" else "CMA-ES": factory(algo) for algo in found}


def episodes_v2(budget: BudgetV2, test_seed: int | None = None) -> tuple[list[int], list[str]]:
    """(env seeds, road classes) of the validation set (``test_seed`` None) or of test set S."""
    seeds: list[int] = []
    roads: list[str] = []
    for road in budget.roads:
        if test_seed is None:
            s = validation_seeds(road, budget.validation_episodes)
        else:
            s = draw_test_seeds(test_seed, road, budget.test_episodes)
        seeds += s
        roads += [road] * len(s)
    return seeds, roads


def references_v2(
    task: str,
    budget: BudgetV2,
    test_seed_list: Sequence[int] = (PUBLISHED_TEST_SEED,),
    *,
    config: Mapping[str, Any] | None = None,
    log: Any = None,
) -> dict[int, dict[str, Any]]:
    """The ladder and the optimiser of one task on the test set of every S of ``test_seed_list``.

    Returns
    -------
    dict
        S -> ``seeds``, ``roads``, ``best_speed``, ``class_speed``, ``hindsight_speed``, per
        rung of :data:`agents.references.LADDER` a dict of per-episode ``return``, ``daf``,
        ``travel_time``, and ``optimiser`` (:func:`agents.references.optimise`'s details).
    """
    tid = task_id_v2(task)
    validation = episodes_v2(budget)
    speeds = np.asarray(budget.speeds[short_task(tid)], dtype=float)
    val_grid = constant_grid(tid, *validation, speeds, config=config)
    out: dict[int, dict[str, Any]] = {}
    for s in test_seed_list:
        start = time.perf_counter()
        test = episodes_v2(budget, int(s))
        refs = ladder(tid, budget, validation, test, config=config, validation_grid=val_grid)
        opt = optimise(
            tid,
            *test,
            {"speed": refs["hindsight_speed"], **refs["hindsight-constant"]},
            budget,
            config=config,
            log=log,
        )
        refs["oracle"] = {k: opt[k] for k in ("return", "daf", "travel_time")}
        refs["optimiser"] = opt
        refs["seeds"], refs["roads"] = test
        refs["seconds"] = time.perf_counter() - start
        out[int(s)] = refs
        if log is not None:
            log(
                f"{short_task(tid)} S={s}: best single constant {refs['best_speed']:g} m/s, per "
                f"class {refs['class_speed']}; references in {refs['seconds']:.1f} s"
            )
    return out


def _play(task, runs, observation, refs, config=None):
    cfg = {**dict(config or {}), "observation": observation}
    results = [
        run_batch(task, refs["seeds"], refs["roads"], policy_controller(p), config=cfg)
        for p in runs
    ]
    return run_stats(results)


def _summary(base, stats, scores, roads, order, reps, beats):
    rows = []
    for road in [*order, "all"]:
        cols = order if road == "all" else [road]
        mask = np.isin(roads, cols)
        agg = aggregate(score_matrix(scores[:, mask], roads[mask], cols), reps)
        rows.append(
            {
                **base,
                "road": road,
                "episodes": int(mask.sum()),
                **{f"score_{k}": v for k, v in agg.items()},
                **{
                    f"{k}_mean": float(np.asarray(stats[k])[:, mask].mean())
                    for k in ("return", "daf", "travel_time")
                },
                "beats_optimiser": int(np.sum(beats[mask])) if road != "all" else int(beats.sum()),
            }
        )
    return rows


def run_suite_v2(
    tasks: Iterable[str],
    policies: Mapping[str, PolicyFactory],
    *,
    observations: Iterable[str] = OBSERVATIONS_V2,
    budget: BudgetV2 = FULL_V2,
    test_seed_list: Sequence[int] = (PUBLISHED_TEST_SEED,),
    log: Any = None,
) -> tuple[list[dict[str, Any]], list[dict[str, Any]], dict[str, Any]]:
    """The v2 suite: references and every policy on every (task, test seed, observation mode).

    Parameters
    ----------
    tasks : iterable of str
        v2 task names or ids.
    policies : mapping
        Name -> factory ``(task id, observation) -> policy | list of policies | None``.
    observations : iterable of str
        Observation modes of :data:`agents.suite_v2.OBSERVATIONS_V2`.
    budget : BudgetV2
        The run's sizes.
    test_seed_list : sequence of int
        The test seeds S: one test set each.

    Returns
    -------
    (rows, episodes, record)
        Summary rows (:data:`COLUMNS_V2`), per-episode rows (:data:`EPISODE_COLUMNS_V2`) and a
        record (budget, chosen speeds, the optimiser's solutions, counts, timings, provenance).
    """
    observations = list(observations)
    rows: list[dict[str, Any]] = []
    episodes: list[dict[str, Any]] = []
    label = "full" if budget == FULL_V2 else ("quick" if budget == QUICK_V2 else "custom")
    record: dict[str, Any] = {"budget": budget.to_dict(), **provenance(), "tasks": {}}
    for task in tasks:
        tid = task_id_v2(task)
        name_of_task = short_task(tid)
        all_refs = references_v2(tid, budget, test_seed_list, log=log)
        record["tasks"][name_of_task] = {}
        for s, refs in all_refs.items():
            start = time.perf_counter()
            roads = np.asarray(refs["roads"])
            order = list(dict.fromkeys(refs["roads"]))
            scored: dict[tuple[str, str], dict[str, Any]] = {}
            for mode in observations:
                for name, factory in policies.items():
                    made = factory(tid, mode)
                    if made is None:
                        continue
                    runs = list(made) if isinstance(made, list | tuple) else [made]
                    scored[(name, mode)] = _play(tid, runs, mode, refs)
            first = test_seed_list[0]
            if s != first:  # the first set's solutions replayed on this one: memorising fails
                scored[(f"replay (S={first})", "any")] = replay(tid, all_refs[first], refs)
            optimiser = refs["oracle"]["return"]
            top, beaten = best_known(
                optimiser, {f"{n} ({m})": st["return"] for (n, m), st in scored.items()}
            )
            constant = refs["best-constant"]["return"]
            chash = next(iter(scored.values()))["config_hash"] if scored else ""
            base_all = {
                "task": name_of_task,
                "env_id": tid,
                "test_seed": s,
                "budget": label,
                **provenance(),
                "config_hash": chash,
            }
            entries = [
                (rung, "any", {k: np.asarray(refs[rung][k])[None, :] for k in refs[rung]})
                for rung in LADDER
            ]
            entries.append(
                ("best-known", "any", {"return": top[None, :], "daf": None, "travel_time": None})
            )
            entries += [(n, m, st) for (n, m), st in scored.items()]
            for name, mode, stats in entries:
                returns = np.asarray(stats["return"], dtype=float)
                scores = condition_normalised_score(returns, roads, constant, top)
                beats = np.any(returns > optimiser + 1e-9, axis=0)
                if stats.get("daf") is None:  # best-known: a return per episode, no trajectory
                    stats = {
                        "return": returns,
                        "daf": np.full_like(returns, np.nan),
                        "travel_time": np.full_like(returns, np.nan),
                    }
                base = {**base_all, "observation": mode, "policy": name, "runs": len(returns)}
                rows += _summary(base, stats, scores, roads, order, budget.bootstrap_reps, beats)
                episodes += [
                    {
                        "task": name_of_task,
                        "test_seed": s,
                        "road": refs["roads"][e],
                        "observation": mode,
                        "policy": name,
                        "run": run,
                        "seed": refs["seeds"][e],
                        "payload": None if "payload" not in stats else float(stats["payload"][e]),
                        "initial_speed": None
                        if "initial_speed" not in stats
                        else float(stats["initial_speed"][e]),
                        "return": float(returns[run, e]),
                        "score": float(scores[run, e]),
                        "daf": float(stats["daf"][run, e]),
                        "travel_time": float(stats["travel_time"][run, e]),
                    }
                    for run in range(len(returns))
                    for e in range(returns.shape[1])
                ]
            opt = refs["optimiser"]
            record["tasks"][name_of_task][str(s)] = {
                "best_speed": refs["best_speed"],
                "class_speed": refs["class_speed"],
                "hindsight_speed": np.asarray(refs["hindsight_speed"]).tolist(),
                "optimiser_family": list(opt["family"]),
                "optimiser_knots": np.asarray(opt["knots"]).round(6).tolist(),
                "optimiser_onset": np.asarray(opt["onset"]).round(6).tolist(),
                "beats_optimiser": beaten,
                "episodes": len(refs["seeds"]),
                "seconds_references": round(refs["seconds"], 1),
                "seconds_policies": round(time.perf_counter() - start, 1),
            }
            if log is not None:
                log(f"{name_of_task} S={s}: policies in {time.perf_counter() - start:.1f} s")
    return rows, episodes, record


def _maybe(value: float, spec: str) -> str:
    return "" if np.isnan(value) else format(value, spec)


#: the columns of the v2 tables: (header, cell of a summary row)
_COLUMNS_MD = (
    ("task", lambda r: r["task"]),
    ("S", lambda r: str(r["test_seed"])),
    ("road", lambda r: r["road"]),
    ("observation", lambda r: r["observation"]),
    ("policy", lambda r: r["policy"]),
    ("runs x episodes", lambda r: f"{r['runs']} x {r['episodes']}"),
    ("score IQM [95 % CI]", lambda r: score_cell(r, "iqm")),
    ("score mean [95 % CI]", lambda r: score_cell(r, "mean")),
    ("return", lambda r: f"{r['return_mean']:.3f}"),
    ("DAF", lambda r: _maybe(r["daf_mean"], ".4f")),
    ("travel time (s)", lambda r: _maybe(r["travel_time_mean"], ".2f")),
    ("beats optimiser", lambda r: str(r["beats_optimiser"])),
)


def markdown_v2(rows: Sequence[Mapping[str, Any]]) -> str:
    """Markdown tables: over all road classes, then per road class (every test seed), and
    whether the test sets rank alike (:func:`agents.scores.ranking_agreement`)."""
    out = [score_tables(rows, _COLUMNS_MD)]
    pairs = ranking_agreement(rows)
    if pairs:
        agree = sum(p["agree"] for p in pairs)
        out.append(
            f"Ranking on both test sets: of the {len(pairs)} pairs of rows whose mean-score CIs "
            f"are disjoint on both sets, {agree} are ordered alike."
        )
    return "\n\n".join(out)


def parser(parents: Sequence[argparse.ArgumentParser] = ()) -> argparse.ArgumentParser:
    """The options of ``vbi-bench --suite v2`` (``parents``: ``vbi-bench``'s ``--suite``)."""
    p = argparse.ArgumentParser(
        prog="vbi-bench --suite v2",
        description="Score policies on the v2 tasks, per condition: 0 = best single constant "
        "speed, 1 = best known (optimiser or any scored policy), on a drawn test set.",
        parents=list(parents),
    )
    p.add_argument("--tasks", nargs="+", default=list(TASKS_V2), metavar="TASK")
    p.add_argument("--observations", nargs="+", default=list(OBSERVATIONS_V2), metavar="MODE")
    p.add_argument(
        "--policy",
        action="append",
        default=None,
        metavar="POLICY",
        help=f"a built-in ({', '.join(BUILTIN_V2)}) or an importable 'module:callable' mapping "
        "obs (n, obs_dim) to actions (n, 1); repeatable (default: every built-in)",
    )
    p.add_argument(
        "--test-seed",
        type=int,
        default=PUBLISHED_TEST_SEED,
        help=f"S of the test set (default {PUBLISHED_TEST_SEED}, the published table's): any "
        "other S draws episodes no policy has seen; the references are computed for it",
    )
    p.add_argument(
        "--fresh-test-seed",
        type=int,
        default=None,
        help="a second test seed scored beside --test-seed (the published table reports one)",
    )
    p.add_argument(
        "--quick",
        action="store_true",
        help="road classes A and D, 2 test and 2 validation episodes each, 5 grid speeds, a "
        "small optimiser, 200 bootstrap resamples",
    )
    p.add_argument(
        "--models",
        type=Path,
        default=None,
        help="also score the learned runs in this directory (scripts/train_policy_search.py, "
        "scripts/train_v2.py), e.g. benchmarks/v2/models",
    )
    p.add_argument("--out", type=Path, default=Path("results_v2.csv"), help="summary CSV")
    p.add_argument("--episodes-out", type=Path, default=None, help="per-episode CSV")
    p.add_argument("--record", type=Path, default=None, help="JSON record (budget, solutions)")
    p.add_argument("--plot", type=Path, default=None, help="DAF-against-travel-time figure")
    p.add_argument(
        "--curves",
        type=Path,
        default=None,
        help="the learning curves of the --models runs (validation return against training)",
    )
    p.add_argument("--threads", type=int, default=1, help="kernel threads (default 1)")
    return p


def _policy_factory(name: str) -> PolicyFactory:
    if name in BUILTIN_V2:
        return BUILTIN_V2[name]
    policy = load_callable(name)
    return lambda task, observation: policy


def run(args: argparse.Namespace) -> int:
    """Run ``vbi-bench --suite v2`` on the parsed options: exit status 0, or 2 on bad input."""
    start = time.perf_counter()

    def log(msg: str) -> None:
        print(msg, file=sys.stderr, flush=True)

    try:
        tasks = [task_id_v2(t) for t in args.tasks]
        for mode in args.observations:
            if mode not in OBSERVATIONS_V2:
                raise ValueError(
                    f"--observations {mode!r} is not allowed: must be in "
                    f"{', '.join(OBSERVATIONS_V2)}"
                )
        seeds = [args.test_seed] + ([] if args.fresh_test_seed is None else [args.fresh_test_seed])
        for s in seeds:
            draw_test_seeds(s, "A", 1)  # refuses a bad S before anything runs
        if len(set(seeds)) != len(seeds):
            raise ValueError(f"--fresh-test-seed {args.fresh_test_seed} equals --test-seed")
        policies = {name: _policy_factory(name) for name in (args.policy or list(BUILTIN_V2))}
        if args.models is not None:
            policies.update(learned_runs(args.models))
        kernels.set_threads(max(1, args.threads))
        rows, episodes, record = run_suite_v2(
            tasks,
            policies,
            observations=args.observations,
            budget=QUICK_V2 if args.quick else FULL_V2,
            test_seed_list=seeds,
            log=log,
        )
    except (ValueError, FileNotFoundError) as err:
        print(f"vbi-bench: error: {err}", file=sys.stderr)
        return 2
    write_csv(args.out, rows, COLUMNS_V2)
    if args.episodes_out is not None:
        write_csv(args.episodes_out, episodes, EPISODE_COLUMNS_V2)
    if args.record is not None:
        args.record.write_text(json.dumps(record, indent=1) + "\n")
    if args.plot is not None:
        args.plot.parent.mkdir(parents=True, exist_ok=True)
        shown = [r for r in rows if r["test_seed"] == seeds[0] and r["policy"] != "best-known"]
        plot_pareto_v1(args.plot, shown)
    if args.curves is not None and args.models is not None:
        records = [
            json.loads(p.read_text())
            for p in sorted(args.models.glob("*_s*.json"))
            if parse_run_stem(p.stem) is not None
        ]
        args.curves.parent.mkdir(parents=True, exist_ok=True)
        plot_learning_curves_v2(args.curves, records)
    print(markdown_v2(rows))
    log(f"vbi-bench --suite v2: wrote {args.out} in {time.perf_counter() - start:.1f} s")
    return 0
