"""``vbi-bench``: evaluate policies on the benchmark tasks' fixed test seeds.

Protocol
--------
- Tasks ``speed-control`` (``vbi/SpeedControl-v0``) and ``braking`` (``vbi/Braking-v0``), each
  with its env's default config (decision interval 0.1 s, class A road).
- Episode i of every (task, policy) uses env seed ``10_000 + i`` (i = 0 ... N - 1, N =
  ``--episodes``, default 100): every policy meets the same roads and initial speeds. Training
  and model selection use env seeds in [0, 10 000) only ([0, 9 000) training, [9 000, 10 000)
  validation); test seeds in that range, or in a model's recorded ranges, are refused.
- Policies act deterministically (the baselines are deterministic functions of the
  observation, the learned ones use their mean action), and the episodes run on the native
  vector env in chunks of ``--batch-size`` (default 100) seeds in order, so the same seeds and
  batch size give the same numbers.
- Metrics per (task, policy), over the N episodes (the final ``info`` of each episode):
  ``return_mean`` and ``return_ci95`` (half-width of the 95 % confidence interval of the mean,
  Student's t with N - 1 degrees of freedom), ``daf_mean`` and ``daf_p95`` (final
  ``info["daf"]``, the paper's 1 + IM at the primary point, midspan of span 1; p95 by linear
  interpolation), ``daf_max_mean`` (largest final DAF over the monitored points, what the
  reward's DAF term penalises), ``travel_time_mean`` (s, reset to the terminal step, i.e. until
  the last axle leaves the deck), ``peak_body_acc_mean`` (m/s^2, mean over episodes of the
  largest |body acceleration| over the axles and the episode), ``lift_off_rate`` (share of
  episodes in which a tyre force went tensile), ``jerk_mean`` (m/s^3, mean over the steps of
  |change of the applied acceleration| / decision interval: how much the policy works the
  throttle and brake), ``speed_limit_excess_mean`` (m, mean of
  integral max(v - v_lim, 0) dt; SpeedControl-v0), ``target_met_rate`` and
  ``speed_at_target_mean`` (m/s; Braking-v0), ``truncated`` (episodes cut short, e.g. by a
  numerical failure; 0 expected).

The episodes run in :mod:`agents.rollout`, the statistics come from :mod:`agents.metrics`, the
tables from :mod:`agents.tables` and the figures from :mod:`agents.plots`; this module holds the
protocol (:func:`benchmark`, :func:`constant_speed_sweep`) and the command line, one argparse
CLI for every suite: ``--suite`` (:data:`SUITES`, default ``v0``) is parsed first and picks the
parser of the other options, this protocol's, the v1 suite's (:mod:`agents.bench_v1`:
``vbi-bench --suite v1 --help``) or the v2 suite's (:mod:`agents.bench_v2`).
"""

from __future__ import annotations

import argparse
import sys
import time
from collections.abc import Iterable, Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from agents.bench_v1 import parser as parser_v1
from agents.bench_v1 import run as run_v1
from agents.bench_v2 import parser as parser_v2
from agents.bench_v2 import run as run_v2
from agents.metrics import COLUMNS, compare_to_constant_speeds, summarize
from agents.plots import plot_daf_vs_time, plot_trajectories
from agents.registry import (
    DEFAULT_POLICIES,
    TASKS,
    TEST_SEED_START,
    benchmark_seeds,
    check_policy_name,
    check_test_seeds,
    constant_speed_name,
    env_config_from_json,
    make_policy,
    task_name,
)
from agents.rollout import EPISODE_FIELDS, limit_threads, run_episodes
from agents.tables import comparison_markdown, markdown_table, write_csv

__all__ = [
    "QUICK_EPISODES",
    "SUITES",
    "SWEEP_SPEEDS",
    "benchmark",
    "constant_speed_sweep",
    "main",
    "parse_args",
    "suite_option",
]

#: episodes per (task, policy) of ``--quick``
QUICK_EPISODES = 8

#: constant speeds (m/s) of the Pareto sweep (``--plot``, ``--sweep-out``), per task
SWEEP_SPEEDS: dict[str, tuple[float, ...]] = {
    "speed-control": (*(float(v) for v in range(4, 14)), 50 / 3.6, 14.0, 15.0, 16.0),
    "braking": (3.0, 4.0, 5.0, 6.0, 7.0, 8.0, 10.0, 12.0, 14.0, 16.0, 18.0, 25.0),
}


def benchmark(
    tasks: Iterable[str] = tuple(TASKS),
    policies: Iterable[str] = DEFAULT_POLICIES,
    seeds: Sequence[int] | None = None,
    *,
    episodes: int = 100,
    model_dir: str | Path | None = None,
    config: Mapping[str, Any] | None = None,
    batch_size: int = 100,
    log: Any = None,
    keep_episodes: bool = False,
) -> tuple[list[dict[str, Any]], list[dict[str, Any]]]:
    """Evaluate every policy on every task; (summary rows, per-episode rows).

    ``seeds`` default to the fixed test seeds 10 000 + i, i < ``episodes``. ``config``: env
    config keys applied to every task (default: each id's defaults, the benchmark). Names are
    checked (and every policy built) before any episode runs, so a bad name or a missing model
    fails fast. ``log``: a callable for progress lines. Per-episode rows only with
    ``keep_episodes``.
    """
    tasks = [task_name(t) for t in tasks]
    policies = [check_policy_name(p) for p in policies]
    seeds = benchmark_seeds(episodes) if seeds is None else check_test_seeds(seeds)
    config = dict(config or {})
    built = {
        (t, p): make_policy(p, TASKS[t], config=config, model_dir=model_dir)
        for t in tasks
        for p in policies
    }
    for (t, _), pol in built.items():
        _check_model_seeds(pol, seeds, t)
    rows: list[dict[str, Any]] = []
    per_episode: list[dict[str, Any]] = []
    for (t, p), pol in built.items():
        start = time.perf_counter()
        eps = run_episodes(pol, TASKS[t], seeds, config=config, batch_size=batch_size)
        rows.append(summarize(eps, t, p))
        if keep_episodes:
            for i in range(len(seeds)):
                per_episode.append(
                    {"task": t, "policy": p, **{k: _py(eps[k][i]) for k in EPISODE_FIELDS}}
                )
        if log is not None:
            r = rows[-1]
            log(
                f"{t:14s} {p:24s} return {r['return_mean']:+.4f} +- {r['return_ci95']:.4f}  "
                f"DAF {r['daf_mean']:.4f}  time {r['travel_time_mean']:.2f} s  "
                f"({time.perf_counter() - start:.1f} s)"
            )
    return rows, per_episode


def constant_speed_sweep(
    tasks: Iterable[str],
    seeds: Sequence[int],
    *,
    config: Mapping[str, Any] | None = None,
    batch_size: int = 100,
    log: Any = None,
) -> tuple[list[dict[str, Any]], list[dict[str, Any]]]:
    """The constant speeds :data:`SWEEP_SPEEDS` of each task; (summary rows, per-episode rows).

    Each task's speeds run as one :func:`benchmark` of ``constant-speed-<v>`` policies on the
    same ``seeds``, per-episode rows included.
    """
    rows: list[dict[str, Any]] = []
    per_episode: list[dict[str, Any]] = []
    for t in tasks:
        names = [constant_speed_name(v) for v in SWEEP_SPEEDS[task_name(t)]]
        more, more_episodes = benchmark(
            [t], names, seeds, config=config, batch_size=batch_size, log=log, keep_episodes=True
        )
        rows += more
        per_episode += more_episodes
    return rows, per_episode


def _check_model_seeds(policy: Any, seeds: Sequence[int], task: str) -> None:
    ranges = getattr(policy, "training_seeds", None)
    if ranges:
        try:
            check_test_seeds(seeds, ranges)
        except ValueError as err:
            raise ValueError(f"{policy.name} on {task}: {err}") from None


def _trajectory_policies(rows, task: str, policies: Sequence[str]) -> list[str]:
    """The policies other than constant speeds, plus the constant speed of the best return."""
    cs = [r for r in rows if r["task"] == task and r["policy"].startswith("constant-speed-")]
    best = [max(cs, key=lambda r: r["return_mean"])["policy"]] if cs else []
    return best + [p for p in policies if not p.startswith("constant-speed-")]


def _py(value: Any) -> Any:
    return value.item() if isinstance(value, np.generic) else value


# ---------------------------------------------------------------------------------------------
# command line
# ---------------------------------------------------------------------------------------------


#: the benchmark suites of ``vbi-bench --suite`` (the first is the default)
SUITES: tuple[str, ...] = ("v0", "v1", "v2")


def suite_option() -> argparse.ArgumentParser:
    """The ``--suite`` option, a parent of each suite's parser (and parsed first, alone)."""
    p = argparse.ArgumentParser(prog="vbi-bench", add_help=False)
    p.add_argument(
        "--suite",
        choices=SUITES,
        default=SUITES[0],
        help="the benchmark suite: v0 (the default: the v0 control tasks on their fixed test "
        "seeds), v1 (the v1 tasks against constant speeds and an oracle) or v2 (references "
        "that bound, per-condition scores, a drawn test set); each suite has its own options: "
        "'vbi-bench --suite v2 --help' lists v2's",
    )
    return p


def _parser(parents: Sequence[argparse.ArgumentParser] = ()) -> argparse.ArgumentParser:
    """The options of the v0 suite (``parents``: the ``--suite`` option)."""
    p = argparse.ArgumentParser(
        prog="vbi-bench",
        description=(
            "Evaluate speed-control policies on the fixed test seeds of the vbi_env benchmark "
            f"tasks (episode i uses env seed {TEST_SEED_START} + i), write a CSV and print a "
            "Markdown table."
        ),
        parents=list(parents),
    )
    p.add_argument(
        "--tasks",
        nargs="+",
        default=list(TASKS),
        metavar="TASK",
        help=f"tasks: {', '.join(TASKS)} (default: both)",
    )
    p.add_argument(
        "--policies",
        nargs="+",
        default=list(DEFAULT_POLICIES),
        metavar="POLICY",
        help="policies: constant-speed-<v m/s>, rule-based, constant-deceleration, "
        f"ppo, sac (default: {' '.join(DEFAULT_POLICIES)})",
    )
    p.add_argument(
        "--episodes",
        type=int,
        default=None,
        help=f"episodes per task and policy (default 100; --quick: {QUICK_EPISODES})",
    )
    p.add_argument(
        "--seed-start",
        type=int,
        default=TEST_SEED_START,
        help=f"first test seed (default {TEST_SEED_START}; must be >= "
        f"{TEST_SEED_START}, below are the training seeds)",
    )
    p.add_argument(
        "--seeds",
        type=int,
        nargs="+",
        default=None,
        help="explicit test seeds (instead of --seed-start/--episodes)",
    )
    p.add_argument(
        "--quick",
        action="store_true",
        help=f"a small version: {QUICK_EPISODES} episodes per task and policy",
    )
    p.add_argument(
        "--out", type=Path, default=Path("results.csv"), help="summary CSV (default results.csv)"
    )
    p.add_argument(
        "--episodes-out", type=Path, default=None, help="also write one CSV row per episode here"
    )
    p.add_argument(
        "--model-dir",
        type=Path,
        default=None,
        help="directory of the trained models (default benchmarks/models)",
    )
    p.add_argument(
        "--batch-size", type=int, default=100, help="episodes per native vector env (default 100)"
    )
    p.add_argument(
        "--plot",
        type=Path,
        default=None,
        help="write the DAF-against-travel-time figure here (runs the constant-speed sweep too)",
    )
    p.add_argument(
        "--trajectories",
        type=Path,
        default=None,
        help="write a figure of the first test episode's speed and acceleration per policy here",
    )
    p.add_argument(
        "--sweep-out",
        type=Path,
        default=None,
        help="write the constant-speed sweep's CSV here (runs the sweep)",
    )
    p.add_argument(
        "--env-config",
        default=None,
        metavar="JSON",
        help="env config keys for every task, as a JSON object, e.g. "
        '\'{"vehicle": {"preset": "foton-dumper", "cg_height": 0}}\' '
        "(default: the ids' defaults, the benchmark)",
    )
    p.add_argument(
        "--threads",
        type=int,
        default=1,
        help="threads for the compiled kernel and torch (default 1: the machine may be shared)",
    )
    return p


def parse_args(argv: Sequence[str]) -> argparse.Namespace:
    """Parse ``vbi-bench``'s arguments: ``--suite`` first, then all with that suite's parser.

    Raises ``SystemExit`` as ``argparse`` does (0 after ``--help``, 2 on a bad argument).
    """
    suite = suite_option().parse_known_args(argv)[0].suite
    make = {"v0": _parser, "v1": parser_v1, "v2": parser_v2}[suite]
    return make([suite_option()]).parse_args(argv)


def main(argv: Sequence[str] | None = None) -> int:
    """``vbi-bench``: exit status 0 on success, 2 on bad input (with a message naming it)."""
    argv = list(sys.argv[1:] if argv is None else argv)
    try:
        args = parse_args(argv)
    except SystemExit as err:  # --help (0) or an argparse error (2), message already printed
        return int(err.code or 0)
    if args.suite == "v1":
        return run_v1(args)
    if args.suite == "v2":
        return run_v2(args)
    start = time.perf_counter()

    def log(msg: str) -> None:
        print(msg, file=sys.stderr, flush=True)

    try:
        if args.quick and args.episodes is None:
            args.episodes = QUICK_EPISODES
        if args.seeds is not None:
            if args.episodes is not None or args.seed_start != TEST_SEED_START:
                raise ValueError("give either --seeds or --episodes/--seed-start, not both")
            seeds = check_test_seeds(args.seeds)
        else:
            seeds = benchmark_seeds(
                100 if args.episodes is None else args.episodes, args.seed_start
            )
        tasks = [task_name(t) for t in args.tasks]
        policies = [check_policy_name(p) for p in args.policies]
        if args.batch_size < 1:
            raise ValueError(f"--batch-size {args.batch_size} is not allowed: must be >= 1")
        if args.threads < 1:
            raise ValueError(f"--threads {args.threads} is not allowed: must be >= 1")
        config = env_config_from_json(args.env_config)
        limit_threads(args.threads)
        log(
            f"vbi-bench: {len(tasks)} task(s) x {len(policies)} policies x {len(seeds)} "
            f"episodes (seeds {seeds[0]}...{seeds[-1]})"
        )
        rows, per_episode = benchmark(
            tasks,
            policies,
            seeds,
            model_dir=args.model_dir,
            config=config,
            batch_size=args.batch_size,
            log=log,
            keep_episodes=True,
        )
        sweep: list[dict[str, Any]] = []
        if args.plot is not None or args.sweep_out is not None:
            sweep, more_episodes = constant_speed_sweep(
                tasks, seeds, config=config, batch_size=args.batch_size, log=log
            )
            per_episode += more_episodes
    except (ValueError, FileNotFoundError) as err:
        print(f"vbi-bench: error: {err}", file=sys.stderr)
        return 2
    write_csv(args.out, rows, COLUMNS)
    if args.episodes_out is not None:
        write_csv(args.episodes_out, per_episode, ("task", "policy", *EPISODE_FIELDS))
    returns: dict[tuple[str, str], list[float]] = {}
    for e in per_episode:
        returns.setdefault((e["task"], e["policy"]), []).append(e["return"])
    if args.sweep_out is not None:
        write_csv(args.sweep_out, sweep, COLUMNS)
    print(markdown_table(rows))
    comparison = compare_to_constant_speeds(
        rows, sweep, {k: np.array(v) for k, v in returns.items()}
    )
    if comparison:
        print(comparison_markdown(comparison))
    if args.plot is not None:
        args.plot.parent.mkdir(parents=True, exist_ok=True)
        plot_daf_vs_time(args.plot, rows, sweep)
    if args.trajectories is not None:
        args.trajectories.parent.mkdir(parents=True, exist_ok=True)
        shown = {t: _trajectory_policies(rows, t, policies) for t in tasks}
        plot_trajectories(args.trajectories, shown, seeds[0], args.model_dir)

    log(f"vbi-bench: wrote {args.out} in {time.perf_counter() - start:.1f} s")
    return 0


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
