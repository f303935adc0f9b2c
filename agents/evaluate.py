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
"""

from __future__ import annotations

import argparse
import csv
import math
import sys
import time
from collections.abc import Iterable, Mapping, Sequence
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np

from agents.baselines import Policy
from agents.registry import (
    ALGOS,
    DEFAULT_POLICIES,
    TASKS,
    TEST_SEED_START,
    benchmark_seeds,
    check_policy_name,
    check_test_seeds,
    constant_speed_name,
    env_config_from_json,
    make_policy,
    resolve_task,
    task_name,
)
from vbi_env.envs.speed_control import speed_excess_integral

__all__ = [
    "COLUMNS",
    "QUICK_EPISODES",
    "SWEEP_SPEEDS",
    "benchmark",
    "compare_to_constant_speeds",
    "limit_threads",
    "main",
    "markdown_table",
    "run_episodes",
    "summarize",
]

#: columns of results.csv
COLUMNS: tuple[str, ...] = (
    "task",
    "policy",
    "episodes",
    "return_mean",
    "return_ci95",
    "daf_mean",
    "daf_ci95",
    "daf_p95",
    "daf_max_mean",
    "travel_time_mean",
    "peak_body_acc_mean",
    "lift_off_rate",
    "jerk_mean",
    "speed_limit_excess_mean",
    "target_met_rate",
    "speed_at_target_mean",
    "truncated",
)

#: episodes per (task, policy) of ``--quick``
QUICK_EPISODES = 8

#: constant speeds (m/s) of the Pareto sweep (``--plot``, ``--sweep-out``), per task
SWEEP_SPEEDS: dict[str, tuple[float, ...]] = {
    "speed-control": (*(float(v) for v in range(4, 14)), 50 / 3.6, 14.0, 15.0, 16.0),
    "braking": (3.0, 4.0, 5.0, 6.0, 7.0, 8.0, 10.0, 12.0, 14.0, 16.0, 18.0, 25.0),
}

#: per-episode fields of :func:`run_episodes`
EPISODE_FIELDS: tuple[str, ...] = (
    "seed",
    "return",
    "daf",
    "daf_max",
    "travel_time",
    "peak_body_acc",
    "lift_off",
    "jerk",
    "speed_limit_excess",
    "target_met",
    "speed_at_target",
    "truncated",
    "steps",
)


def limit_threads(n: int = 1) -> None:
    """Use ``n`` threads in the core's compiled kernel and in torch (the machine may be shared).

    The kernel shares large enough batches between threads (``vbi_env.core.kernels``); on a
    small or busy machine one thread is faster than oversubscribed threads.
    """
    from vbi_env.core import kernels

    kernels.set_threads(n)
    if "torch" in sys.modules:
        sys.modules["torch"].set_num_threads(n)


def run_episodes(
    policy: Policy | Any,
    env_id: str,
    seeds: Sequence[int],
    *,
    config: Mapping[str, Any] | None = None,
    batch_size: int = 100,
    max_steps: int = 100_000,
) -> dict[str, np.ndarray]:
    """Run one episode per seed with ``policy`` on ``env_id``; per-episode results.

    The episodes run on the native vector env (autoreset disabled) in chunks of
    ``batch_size`` seeds, in order. ``policy(obs)`` gets the (B, n_obs) observations and
    returns (B, 1) actions. Returns arrays (one entry per seed) named as
    :data:`EPISODE_FIELDS`: ``return`` (sum of rewards), ``daf``, ``daf_max``,
    ``travel_time`` (s), ``peak_body_acc`` (m/s^2), ``lift_off``, ``jerk`` (m/s^3, mean
    |change of the applied acceleration| per step / decision interval), ``speed_limit_excess`` (m,
    NaN without a speed limit), ``target_met``, ``speed_at_target`` (m/s; NaN without a
    target), ``truncated``, ``steps``.
    """
    env_id = resolve_task(env_id)
    seeds = [int(s) for s in seeds]
    if batch_size < 1:
        raise ValueError(f"batch_size = {batch_size!r} is not allowed: must be >= 1")
    parts = [
        _run_chunk(policy, env_id, seeds[i : i + batch_size], dict(config or {}), max_steps)
        for i in range(0, len(seeds), batch_size)
    ]
    return {k: np.concatenate([p[k] for p in parts]) for k in EPISODE_FIELDS}


def _run_chunk(policy, env_id, seeds, config, max_steps) -> dict[str, np.ndarray]:
    n = len(seeds)
    venv = gym.make_vec(
        env_id,
        num_envs=n,
        vectorization_mode="vector_entry_point",
        autoreset_mode="Disabled",
        **config,
    )
    try:
        task = venv.unwrapped.task
        limit = getattr(task.config, "speed_limit", None)
        braking = hasattr(task, "target_position")
        obs, info = venv.reset(seed=seeds)
        done = np.zeros(n, dtype=bool)
        ret = np.zeros(n)
        excess = np.zeros(n)
        jerk = np.zeros(n)
        a_prev = np.zeros(n)
        dt_d = float(task.config.decision_interval)
        steps = np.zeros(n, dtype=np.int64)
        final: dict[str, np.ndarray] = {}
        t_prev, v_prev = info["time"].copy(), info["speed"].copy()
        for _ in range(max_steps):
            action = policy(obs)
            obs, reward, term, trunc, info = venv.step(action)
            live = ~done
            ret[live] += reward[live]
            steps[live] += 1
            if limit is not None:
                dur = info["time"] - t_prev
                excess[live] += speed_excess_integral(v_prev, info["speed"], limit, dur)[live]
            t_prev, v_prev = info["time"].copy(), info["speed"].copy()
            if "acceleration" in info:
                a = info["acceleration"]
                jerk[live] += np.abs(a - a_prev)[live] / dt_d
                a_prev = a.copy()
            ended = (term | trunc) & live
            if ended.any():
                for key in ("time", "daf", "daf_monitors", "max_body_acceleration", "lift_off"):
                    _store(final, key, info[key], ended, n)
                _store(final, "truncated", trunc & ~term, ended, n)
                if braking:
                    for key in ("target_met", "speed_at_target"):
                        _store(final, key, info[key], ended, n)
                done |= ended
            if done.all():
                break
        else:
            raise RuntimeError(f"{env_id}: episodes did not end within {max_steps} steps")
    finally:
        venv.close()
    nan = np.full(n, np.nan)
    return {
        "seed": np.asarray(seeds, dtype=np.int64),
        "return": ret,
        "daf": final["daf"].astype(float),
        "daf_max": final["daf_monitors"].max(axis=1),
        "travel_time": final["time"].astype(float),
        "peak_body_acc": final["max_body_acceleration"].max(axis=1),
        "lift_off": final["lift_off"].astype(bool),
        "jerk": jerk / np.maximum(steps, 1),
        "speed_limit_excess": excess if limit is not None else nan,
        "target_met": final["target_met"].astype(bool) if braking else np.zeros(n, dtype=bool),
        "speed_at_target": final["speed_at_target"].astype(float) if braking else nan,
        "truncated": final["truncated"].astype(bool),
        "steps": steps,
    }


def _store(final: dict, key: str, value: np.ndarray, rows: np.ndarray, n: int) -> None:
    value = np.asarray(value)
    if key not in final:
        final[key] = np.zeros((n, *value.shape[1:]), dtype=value.dtype)
    final[key][rows] = value[rows]


def _ci95(x: np.ndarray) -> float:
    """Half-width of the 95 % confidence interval of the mean (Student's t, n - 1 dof)."""
    n = len(x)
    if n < 2:
        return math.nan
    from scipy.stats import t

    return float(t.ppf(0.975, n - 1) * np.std(x, ddof=1) / math.sqrt(n))


def summarize(episodes: Mapping[str, np.ndarray], task: str, policy: str) -> dict[str, Any]:
    """One results.csv row (see :data:`COLUMNS`) from :func:`run_episodes` output."""
    env_id = resolve_task(task)
    ret = episodes["return"]
    row: dict[str, Any] = {
        "task": task_name(task),
        "policy": policy,
        "episodes": len(ret),
        "return_mean": float(np.mean(ret)),
        "return_ci95": _ci95(ret),
        "daf_mean": float(np.mean(episodes["daf"])),
        "daf_ci95": _ci95(episodes["daf"]),
        "daf_p95": float(np.percentile(episodes["daf"], 95)),
        "daf_max_mean": float(np.mean(episodes["daf_max"])),
        "travel_time_mean": float(np.mean(episodes["travel_time"])),
        "peak_body_acc_mean": float(np.mean(episodes["peak_body_acc"])),
        "lift_off_rate": float(np.mean(episodes["lift_off"])),
        "jerk_mean": float(np.mean(episodes["jerk"])),
        "speed_limit_excess_mean": math.nan,
        "target_met_rate": math.nan,
        "speed_at_target_mean": math.nan,
        "truncated": int(np.sum(episodes["truncated"])),
    }
    if env_id == "vbi/SpeedControl-v0":
        row["speed_limit_excess_mean"] = float(np.mean(episodes["speed_limit_excess"]))
    if env_id == "vbi/Braking-v0":
        row["target_met_rate"] = float(np.mean(episodes["target_met"]))
        row["speed_at_target_mean"] = float(np.mean(episodes["speed_at_target"]))
    return row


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
# output: CSV, Markdown, comparison, plot
# ---------------------------------------------------------------------------------------------


def write_csv(path: str | Path, rows: Sequence[Mapping[str, Any]], columns: Sequence[str]) -> None:
    """Rows as CSV (floats with 6 significant digits, NaN as an empty cell)."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    with path.open("w", newline="") as fh:
        writer = csv.writer(fh, lineterminator="\n")
        writer.writerow(columns)
        for row in rows:
            writer.writerow([_cell(row.get(c)) for c in columns])


def _cell(value: Any) -> str:
    if value is None:
        return ""
    if isinstance(value, bool | np.bool_):
        return str(int(value))
    if isinstance(value, float | np.floating):
        return "" if math.isnan(value) else f"{value:.6g}"
    return str(value)


def markdown_table(rows: Sequence[Mapping[str, Any]]) -> str:
    """The score table in Markdown (one line per task and policy)."""
    head = (
        "| task | policy | return (95 % CI) | DAF mean | DAF p95 | travel time (s) | "
        "peak body acc. (m/s²) | lift-off | task-specific |\n"
        "| --- | --- | --- | --- | --- | --- | --- | --- | --- |\n"
    )
    lines = []
    for r in rows:
        if r["task"] == "braking":
            extra = (
                f"target met {100 * r['target_met_rate']:.0f} %, "
                f"v at target {r['speed_at_target_mean']:.2f} m/s"
            )
        elif not math.isnan(r.get("speed_limit_excess_mean", math.nan)):
            extra = f"over limit {r['speed_limit_excess_mean']:.2f} m"
        else:
            extra = ""
        lines.append(
            f"| {r['task']} | {r['policy']} | {r['return_mean']:+.3f} ± {r['return_ci95']:.3f} "
            f"| {r['daf_mean']:.4f} | {r['daf_p95']:.4f} | {r['travel_time_mean']:.2f} "
            f"| {r['peak_body_acc_mean']:.3f} | {100 * r['lift_off_rate']:.0f} % | {extra} |"
        )
    return head + "\n".join(lines) + "\n"


def _front(sweep: Sequence[Mapping[str, Any]], task: str) -> tuple[np.ndarray, np.ndarray]:
    pts = sorted(
        (r["travel_time_mean"], r["daf_mean"])
        for r in sweep
        if r["task"] == task and r["policy"].startswith("constant-speed-")
    )
    return np.array([p[0] for p in pts]), np.array([p[1] for p in pts])


def pareto_mask(t: np.ndarray, y: np.ndarray) -> np.ndarray:
    """Points not dominated in (travel time, DAF), both to be minimised."""
    keep = np.ones(len(t), dtype=bool)
    for i in range(len(t)):
        dominated = (t <= t[i]) & (y <= y[i]) & ((t < t[i]) | (y < y[i]))
        keep[i] = not dominated.any()
    return keep


def compare_to_constant_speeds(
    rows: Sequence[Mapping[str, Any]],
    sweep: Sequence[Mapping[str, Any]],
    returns: Mapping[tuple[str, str], np.ndarray] | None = None,
) -> list[dict[str, Any]]:
    """Each non-constant-speed policy against the constant speeds of its task.

    The constant speeds are those of ``rows`` and of the ``sweep`` together.
    ``return_gap``: its mean return minus the best constant-speed mean return (> 0: it beats
    them all); ``return_gap_ci95``: the 95 % half-width of that gap from the per-episode
    differences on the common test seeds (paired, Student's t; needs ``returns``, the
    per-episode returns by (task, policy)). ``daf_gap``: its mean DAF minus the constant-speed
    DAF at equal mean travel time, linearly interpolated along the constant speeds sorted by
    travel time (< 0: gentler for the bridge at the same travel time; NaN outside their
    travel times). ``daf_gap_pareto``: its DAF minus the lowest DAF of the constant speeds that
    are at least as fast (NaN if none is).
    """
    out = []
    for r in rows:
        if r["policy"].startswith("constant-speed-"):
            continue
        task = r["task"]
        cs = {
            x["policy"]: x
            for x in [*rows, *sweep]
            if x["task"] == task and x["policy"].startswith("constant-speed-")
        }
        if not cs:
            continue
        best = max(cs.values(), key=lambda x: x["return_mean"])
        t, y = _front(list(cs.values()), task)
        tt = r["travel_time_mean"]
        inside = t.min() <= tt <= t.max()
        faster = y[t <= tt]
        gap_ci = math.nan
        if (
            returns is not None
            and (task, r["policy"]) in returns
            and (task, best["policy"]) in returns
        ):
            diff = returns[(task, r["policy"])] - returns[(task, best["policy"])]
            gap_ci = _ci95(diff)
        at_equal = float(np.interp(tt, t, y)) if inside else math.nan
        out.append(
            {
                "task": task,
                "policy": r["policy"],
                "return_mean": r["return_mean"],
                "return_ci95": r["return_ci95"],
                "best_constant_speed": best["policy"],
                "best_constant_return": best["return_mean"],
                "best_constant_ci95": best["return_ci95"],
                "return_gap": r["return_mean"] - best["return_mean"],
                "return_gap_ci95": gap_ci,
                "travel_time_mean": tt,
                "daf_mean": r["daf_mean"],
                "daf_constant_at_equal_time": at_equal,
                "daf_gap": r["daf_mean"] - at_equal,
                "daf_gap_pareto": r["daf_mean"] - faster.min() if len(faster) else math.nan,
            }
        )
    return out


def _fmt(value: float, spec: str) -> str:
    """A number, or an en dash for NaN (outside the constant speeds' travel times)."""
    return "–" if math.isnan(value) else format(value, spec)


def comparison_markdown(comparison: Sequence[Mapping[str, Any]]) -> str:
    """The comparison of :func:`compare_to_constant_speeds` as a Markdown table."""
    head = (
        "| task | policy | return | best constant speed (return) | return gap (paired 95 % CI) "
        "| travel time (s) | DAF | constant-speed DAF at equal time | DAF gap |\n"
        "| --- | --- | --- | --- | --- | --- | --- | --- | --- |\n"
    )
    lines = [
        f"| {c['task']} | {c['policy']} | {c['return_mean']:+.3f} ± {c['return_ci95']:.3f} | "
        f"{c['best_constant_speed']} ({c['best_constant_return']:+.3f} ± "
        f"{c['best_constant_ci95']:.3f}) | {c['return_gap']:+.3f} ± {c['return_gap_ci95']:.3f} | "
        f"{c['travel_time_mean']:.2f} | {c['daf_mean']:.4f} | "
        f"{_fmt(c['daf_constant_at_equal_time'], '.4f')} | {_fmt(c['daf_gap'], '+.4f')} |"
        for c in comparison
    ]
    return head + "\n".join(lines) + "\n"


def plot_daf_vs_time(
    path: str | Path, rows: Sequence[Mapping[str, Any]], sweep: Sequence[Mapping[str, Any]]
) -> None:
    """Mean DAF against mean travel time, one panel per task.

    The constant-speed sweep is a line (labelled with the speeds in m/s; its points not
    dominated in travel time and DAF ringed as the Pareto front; on Braking-v0, the speeds that
    miss the target are hollow); the other policies of ``rows`` are markers, with the 95 %
    confidence interval of their mean DAF as an error bar.
    """
    import matplotlib

    matplotlib.use("Agg")
    from matplotlib.figure import Figure

    tasks = list(dict.fromkeys(r["task"] for r in [*rows, *sweep]))
    fig = Figure(figsize=(6.2 * len(tasks), 4.8), layout="constrained")
    axes = fig.subplots(1, len(tasks), squeeze=False)[0]
    markers = {"rule-based": "s", "constant-deceleration": "D", "ppo": "*", "sac": "P"}
    for ax, task in zip(axes, tasks, strict=True):
        cs = {
            r["policy"]: r
            for r in [*sweep, *rows]
            if r["task"] == task and r["policy"].startswith("constant-speed-")
        }
        cs = sorted(cs.values(), key=lambda r: r["travel_time_mean"])
        if cs:
            t = np.array([r["travel_time_mean"] for r in cs])
            y = np.array([r["daf_mean"] for r in cs])
            met = np.array([not r.get("target_met_rate", 1.0) < 1.0 for r in cs])
            keep = pareto_mask(t, y)
            ax.plot(t, y, "-", color="0.6", lw=1.2, label="constant speed")
            ax.plot(t[met], y[met], "o", color="0.45", ms=5)
            if (~met).any():
                ax.plot(
                    t[~met],
                    y[~met],
                    "o",
                    color="0.45",
                    mfc="white",
                    ms=5,
                    label="constant speed, target missed",
                )
            ax.plot(
                t[keep],
                y[keep],
                "o",
                color="k",
                ms=10,
                mfc="none",
                label="constant-speed Pareto front",
            )
            for r, ti, yi in zip(cs, t, y, strict=True):
                v = float(r["policy"].removeprefix("constant-speed-"))
                ax.annotate(
                    f"{v:.3g}",
                    (ti, yi),
                    textcoords="offset points",
                    xytext=(4, 4),
                    fontsize=7,
                    color="0.3",
                )
        for r in rows:
            p = r["policy"]
            if r["task"] != task or p.startswith("constant-speed-"):
                continue
            ax.errorbar(
                r["travel_time_mean"],
                r["daf_mean"],
                yerr=r.get("daf_ci95"),
                fmt=markers.get(p, "^"),
                ms=12 if p in ALGOS else 8,
                label=p,
                capsize=3,
            )
        ax.set_title(f"{task} ({TASKS[task]})", fontsize=10)
        ax.set_xlabel("mean travel time (s)")
        ax.set_ylabel("mean DAF, midspan of span 1 (–)")
        ax.grid(alpha=0.3)
        ax.legend(fontsize=7)
    fig.savefig(Path(path), dpi=110)


def trajectory(policy: Policy | Any, env_id: str, seed: int, config=None) -> dict[str, np.ndarray]:
    """One episode's front-axle position (m), speed (m/s), applied acceleration (m/s^2) and
    running DAF per step, starting with the reset state."""
    env = gym.make(resolve_task(env_id), **dict(config or {}))
    try:
        obs, info = env.reset(seed=int(seed))
        rows = [(info["position"], info["speed"], 0.0, info["daf"])]
        while True:
            obs, _, terminated, truncated, info = env.step(policy(obs))
            rows.append((info["position"], info["speed"], info["acceleration"], info["daf"]))
            if terminated or truncated:
                break
    finally:
        env.close()
    x, v, a, d = (np.array(c) for c in zip(*rows, strict=True))
    return {"position": x, "speed": v, "acceleration": a, "daf": d}


def plot_trajectories(
    path: str | Path,
    policies: Mapping[str, Sequence[str]],
    seed: int = TEST_SEED_START,
    model_dir: str | Path | None = None,
) -> None:
    """Speed and applied acceleration against position for one test episode per task.

    ``policies``: task -> policy names (one line each).
    """
    import matplotlib

    matplotlib.use("Agg")
    from matplotlib.figure import Figure

    check_test_seeds([seed])
    tasks = list(policies)
    fig = Figure(figsize=(12.0, 3.6 * len(tasks)), layout="constrained")
    axes = fig.subplots(len(tasks), 2, squeeze=False)
    for row, task in enumerate(tasks):
        env_id = resolve_task(task)
        deck = None
        for name in policies[task]:
            pol = make_policy(name, env_id, model_dir=model_dir)
            deck = pol.spec.deck_length
            tr = trajectory(pol, env_id, seed)
            label = f"{name} (DAF {tr['daf'][-1]:.3f})"
            axes[row, 0].plot(tr["position"], tr["speed"], label=label)
            axes[row, 1].step(
                tr["position"][:-1], tr["acceleration"][1:], where="post", label=name, lw=1.0
            )
        for ax in axes[row]:
            ax.axvspan(0.0, deck, color="0.9", zorder=0)
            ax.set_xlabel("front-axle position x (m); grey: on the deck")
            ax.grid(alpha=0.3)
        axes[row, 0].set_ylabel("speed (m/s)")
        axes[row, 1].set_ylabel("applied acceleration (m/s²)")
        axes[row, 0].set_title(f"{task_name(task)}: test seed {seed}")
        axes[row, 0].legend(fontsize=7)
    fig.savefig(Path(path), dpi=110)


# ---------------------------------------------------------------------------------------------
# command line
# ---------------------------------------------------------------------------------------------


def _parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(
        prog="vbi-bench",
        description=(
            "Evaluate speed-control policies on the fixed test seeds of the vbi_env benchmark "
            f"tasks (episode i uses env seed {TEST_SEED_START} + i), write a CSV and print a "
            "Markdown table."
        ),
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


def main(argv: Sequence[str] | None = None) -> int:
    """``vbi-bench``: exit status 0 on success, 2 on bad input (with a message naming it)."""
    parser = _parser()
    try:
        args = parser.parse_args(argv)
    except SystemExit as err:  # --help (0) or an argparse error (2), message already printed
        return int(err.code or 0)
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
            for t in tasks:
                names = [constant_speed_name(v) for v in SWEEP_SPEEDS[t]]
                more, more_episodes = benchmark(
                    [t],
                    names,
                    seeds,
                    config=config,
                    batch_size=args.batch_size,
                    log=log,
                    keep_episodes=True,
                )
                sweep += more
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
