"""Calibrating the experts of :mod:`agents.experts` with batched v1 rollouts (one process).

- :func:`calibrate_speed_control_expert`: per observation mode, the road-class estimator is
  fitted on TRAINING seeds (its accuracy measured on other, held-out training seeds), the
  speed table is chosen on VALIDATION seeds (per estimated cell: the held speed of the grid of
  the best mean return of the expert itself, which holds the initial speed over the
  estimation window and then the candidate speed), and the expert is compared with the best
  single constant speed (:func:`agents.oracle.constant_grid`, chosen on the same validation
  episodes) on validation and on the held-out training seeds.
- :func:`calibrate_braking_expert`: the grid of (deceleration, margin, lead) of the best mean
  return on VALIDATION seeds.

Command line (writes the JSON files that the experts load by default)::

    python -m agents.expert_calibration speed-control   # agents/data/speed_control_expert.json
    python -m agents.expert_calibration braking         # agents/data/braking_expert.json

Test seeds (>= 30 000) are never used.
"""

from __future__ import annotations

import argparse
import itertools
import json
import sys
import time
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from agents.experts import (
    OBSERVATION_MODES,
    ROUGHNESS_CHANNELS,
    SPEED_CONTROL_DATA,
    TASK_IDS,
    BrakingExpert,
    EnvView,
    RoughnessEstimator,
    SpeedControlExpert,
)
from agents.oracle import constant_grid
from agents.rollout_v1 import policy_controller, run_batch
from agents.suite_v1 import ROADS, episode_seeds, provenance

__all__ = [
    "BRAKING_DATA",
    "calibrate_braking_expert",
    "calibrate_speed_control_expert",
    "main",
    "run_rows",
]

#: the braking expert's calibration record
BRAKING_DATA = SPEED_CONTROL_DATA.with_name("braking_expert.json")
#: rows per vector env of the calibration batches
CHUNK = 2048


def run_rows(
    task: str,
    seeds: Sequence[int],
    roads: Sequence[str],
    policy: Callable[[np.ndarray], Any],
    *,
    config: dict[str, Any] | None = None,
    keep: Sequence[str] = (),
    chunk: int = CHUNK,
) -> dict[str, np.ndarray]:
    """Run ``policy`` on one episode per row, in batches of ``chunk`` rows.

    Returns the per-row fields of :func:`agents.rollout_v1.run_batch` plus the policy's
    attributes named in ``keep`` (read after each batch). A policy with per-row parameters
    (``row_*`` arrays of the whole run) is given the batch's slice as ``policy.rows``.
    """
    seeds, roads = list(seeds), list(roads)
    parts: list[dict[str, np.ndarray]] = []
    for lo in range(0, len(seeds), chunk):
        hi = min(lo + chunk, len(seeds))
        policy.rows = slice(lo, hi)
        out = dict(
            run_batch(task, seeds[lo:hi], roads[lo:hi], policy_controller(policy), config=config)
        )
        for name in keep:
            out[name] = np.array(getattr(policy, name), copy=True)
        parts.append(out)
    return {k: np.concatenate([p[k] for p in parts]) for k in parts[0]}


def _seeds(split: str, episodes: int, skip: int = 0) -> tuple[list[int], list[str]]:
    seeds, roads = [], []
    for r in ROADS:
        s = episode_seeds(split, r, skip + episodes)[skip:]
        seeds += s
        roads += [r] * len(s)
    return seeds, roads


class _GridExpert(SpeedControlExpert):
    """The speed-control expert holding a per-row candidate speed after its estimate."""

    row_speeds: np.ndarray

    def _choose(self, rows, est, payload):
        return self.row_speeds[self.rows][rows]


def _mean_se(x: np.ndarray) -> tuple[float, float]:
    x = np.asarray(x, dtype=float)
    return float(x.mean()), float(x.std(ddof=1) / np.sqrt(x.size)) if x.size > 1 else 0.0


def calibrate_speed_control_expert(
    training_episodes: int = 400,
    holdout_episodes: int = 100,
    validation_episodes: int = 250,
    speeds: Sequence[float] = tuple(float(v) for v in range(6, 19)),
    estimation_distance: float = 20.0,
    observations: Sequence[str] = OBSERVATION_MODES,
    min_cell: int = 8,
    log: Callable[[str], None] | None = None,
) -> dict[str, Any]:
    """Fit the estimator, choose the speed table, measure the gain (see the module docstring).

    Parameters
    ----------
    training_episodes : int
        Training episodes per road class for the estimator's fit (seeds 2500 r + i).
    holdout_episodes : int
        Further training episodes per road class (after those) for the class accuracy and the
        held-out comparison with the best constant.
    validation_episodes : int
        Validation episodes per road class for the speed table.
    speeds : sequence of float
        The candidate held speeds (m/s).
    estimation_distance : float
        Travel before the estimate (m).
    observations : sequence of str
        The observation modes to calibrate.
    min_cell : int
        A cell (class, payload) with fewer validation episodes takes its class's speed (all
        payloads), or the best single constant with fewer again.

    Returns
    -------
    dict
        The JSON record: ``estimation_distance``, ``speeds_grid``, ``best_constant``, and per
        mode the ``estimator``, the ``speeds`` table (class x payload, m/s), ``accuracy`` and
        the ``validation`` and ``holdout`` returns.
    """
    say = log or (lambda m: None)
    speeds = [float(s) for s in speeds]
    t0 = time.perf_counter()
    task = "speed-control"
    env_id = TASK_IDS[task]
    vseeds, vroads = _seeds("validation", validation_episodes)
    hseeds, hroads = _seeds("training", holdout_episodes, skip=training_episodes)
    fseeds, froads = _seeds("training", training_episodes)
    grid = {"return": []}
    for lo in range(0, len(vseeds), max(CHUNK // len(speeds), 1)):
        hi = lo + max(CHUNK // len(speeds), 1)
        part = constant_grid(env_id, vseeds[lo:hi], vroads[lo:hi], speeds)
        grid["return"].append(part["return"])
    const_val = np.concatenate(grid["return"])  # (n_val, n_speeds)
    j_best = int(np.argmax(const_val.mean(axis=0)))
    best_speed = speeds[j_best]
    hold_const = constant_grid(env_id, hseeds, hroads, [best_speed])["return"][:, 0]
    say(f"best single constant {best_speed:g} m/s ({time.perf_counter() - t0:.0f} s)")
    record: dict[str, Any] = {
        "estimation_distance": float(estimation_distance),
        "speeds_grid": speeds,
        "seeds": {
            "fit": f"training 2500 r + [0, {training_episodes})",
            "holdout": f"training 2500 r + [{training_episodes}, "
            f"{training_episodes + holdout_episodes})",
            "validation": f"validation 20000 + 2500 r + [0, {validation_episodes})",
        },
        "best_constant": {
            "speed": best_speed,
            "validation_return": float(const_val[:, j_best].mean()),
            "holdout_return": _mean_se(hold_const)[0],
        },
        "modes": {},
    }
    for mode in observations:
        cfg = {"observation": mode}
        view = EnvView.for_task(task, mode)
        npay = len(view.payload_levels)
        recorder = SpeedControlExpert(view, None, np.ones((4, npay)), estimation_distance)
        keep = ("features", "window_speed")
        fit = run_rows(env_id, fseeds, froads, recorder, config=cfg, keep=keep)
        est = RoughnessEstimator.fit(
            fit["features"],
            fit["window_speed"],
            fit["road"],
            fit["payload"],
            recorder.estimator.channels if recorder.estimator else _groups(mode),
            view.payload_levels,
        )
        held = run_rows(env_id, hseeds, hroads, recorder, config=cfg, keep=keep)
        pay = held["payload"] if mode == "full" else None
        e = est.estimate(held["features"], held["window_speed"], pay)
        true_c = np.array([ROADS.index(r) for r in held["road"]])
        true_p = np.argmin(np.abs(held["payload"][:, None] - np.array(view.payload_levels)), 1)
        accuracy = {
            "road_class": float(np.mean(e["road_index"] == true_c)),
            "road_class_within_one": float(np.mean(np.abs(e["road_index"] - true_c) <= 1)),
            "payload": float(np.mean(e["payload_index"] == true_p)),
            "confusion": [
                [int(np.sum((true_c == a) & (e["road_index"] == b))) for b in range(4)]
                for a in range(4)
            ],
            "episodes": len(hseeds),
        }
        say(f"{mode}: class accuracy {accuracy['road_class']:.3f} on held-out training seeds")
        # validation: every episode x every candidate speed, the expert's own estimate
        n_val, m = len(vseeds), len(speeds)
        gx = _GridExpert(view, est, np.ones(est.means.shape[:2]), estimation_distance)
        gx.row_speeds = np.tile(speeds, n_val)
        out = run_rows(
            env_id,
            np.repeat(vseeds, m),
            np.repeat(vroads, m),
            gx,
            config=cfg,
            keep=("road_index", "payload_index"),
            chunk=(CHUNK // m) * m,
        )
        ret = out["return"].reshape(n_val, m)
        ci = out["road_index"].reshape(n_val, m)[:, 0]
        pi = out["payload_index"].reshape(n_val, m)[:, 0]
        table = np.full((4, npay), best_speed)
        counts = np.zeros((4, npay), dtype=int)
        for c in range(4):
            in_class = ci == c
            class_speed = (
                speeds[int(np.argmax(ret[in_class].mean(axis=0)))]
                if in_class.sum() >= min_cell
                else best_speed
            )
            for p in range(npay):
                cell = in_class & (pi == p)
                counts[c, p] = int(cell.sum())
                table[c, p] = (
                    speeds[int(np.argmax(ret[cell].mean(axis=0)))]
                    if cell.sum() >= min_cell
                    else class_speed
                )
        chosen = np.array([speeds.index(table[c, p]) for c, p in zip(ci, pi, strict=True)])
        expert_val = ret[np.arange(n_val), chosen]
        gain_val = expert_val - const_val[:, j_best]
        # held-out training seeds: the calibrated expert against the best constant
        expert = SpeedControlExpert(view, est, table, estimation_distance)
        h = run_rows(env_id, hseeds, hroads, expert, config=cfg)
        gain_h = h["return"] - hold_const
        record["modes"][mode] = {
            "estimator": est.to_dict(),
            "speeds": table.tolist(),
            "cell_counts": counts.tolist(),
            "accuracy": accuracy,
            "validation": {
                "episodes": n_val,
                "expert_return": _mean_se(expert_val)[0],
                "best_constant_return": float(const_val[:, j_best].mean()),
                "gain": _mean_se(gain_val)[0],
                "gain_se": _mean_se(gain_val)[1],
                "best_uniform_speed_after_estimate": speeds[int(np.argmax(ret.mean(axis=0)))],
                "note": "in-sample: the table was chosen on these episodes",
            },
            "holdout": {
                "episodes": len(hseeds),
                "expert_return": _mean_se(h["return"])[0],
                "best_constant_return": _mean_se(hold_const)[0],
                "gain": _mean_se(gain_h)[0],
                "gain_se": _mean_se(gain_h)[1],
                "wins": float(np.mean(gain_h > 0)),
            },
        }
        say(
            f"{mode}: table {table.tolist()}; validation gain {_mean_se(gain_val)[0]:+.3f}, "
            f"held-out gain {_mean_se(gain_h)[0]:+.3f} +- {_mean_se(gain_h)[1]:.3f} "
            f"({time.perf_counter() - t0:.0f} s)"
        )
    record["wall_s"] = round(time.perf_counter() - t0, 1)
    return record


def _groups(mode: str):

    return ROUGHNESS_CHANNELS[mode]


class _Stacked:
    """Several batched policies, each on its own consecutive block of ``size`` rows."""

    def __init__(self, policies: Sequence[Callable[[np.ndarray], Any]], size: int):
        self.policies, self.size = list(policies), int(size)

    def __call__(self, obs: np.ndarray) -> np.ndarray:
        s = self.size
        return np.concatenate(
            [p(obs[i * s : (i + 1) * s]) for i, p in enumerate(self.policies)], axis=0
        )


def calibrate_braking_expert(
    validation_episodes: int = 50,
    decelerations: Sequence[float] = (1.0, 2.0, 3.0, 4.0),
    margins: Sequence[float] = (0.0, 0.25, 0.5),
    leads: Sequence[float] = (0.0, 3.0, 6.0, 10.0),
    release_times: Sequence[float] = (0.3, 0.6, 0.9, 1.2),
    observation: str = "onboard",
    log: Callable[[str], None] | None = None,
) -> dict[str, Any]:
    """The braking expert's parameters of the best mean validation return over a grid.

    The expert reads only the speed and the position, which both observation modes hold
    alike, so one mode decides (``observation``). Returns the JSON record: the grid, the
    best parameters, their mean return and the best constant speed's mean return (grid
    3 ... 15 m/s) on the same episodes, with the fraction of episodes the expert beats it on.
    """
    say = log or (lambda m: None)
    t0 = time.perf_counter()
    view = EnvView.for_task("braking", observation)
    seeds, roads = _seeds("validation", validation_episodes)
    n = len(seeds)
    combos = list(itertools.product(decelerations, margins, leads, release_times))
    per = max(CHUNK // n, 1)
    returns = []
    for lo in range(0, len(combos), per):
        group = combos[lo : lo + per]
        pol = _Stacked([BrakingExpert(view, *c) for c in group], n)
        out = run_batch(
            TASK_IDS["braking"],
            seeds * len(group),
            roads * len(group),
            policy_controller(pol),
            config={"observation": observation},
        )
        returns.append(out["return"].reshape(len(group), n))
        say(f"braking grid {lo + len(group)}/{len(combos)} ({time.perf_counter() - t0:.0f} s)")
    ret = np.concatenate(returns)
    k = int(np.argmax(ret.mean(axis=1)))
    best = dict(zip(("deceleration", "margin", "lead", "release_time"), combos[k], strict=True))
    speeds = [float(v) for v in range(3, 16)]
    const = constant_grid(TASK_IDS["braking"], seeds, roads, speeds)["return"]
    jb = int(np.argmax(const.mean(axis=0)))
    return {
        "validation": f"validation 20000 + 2500 r + [0, {validation_episodes}), r = A ... D",
        "grid": {
            "deceleration": list(decelerations),
            "margin": list(margins),
            "lead": list(leads),
            "release_time": list(release_times),
        },
        "best": best,
        "best_return": float(ret[k].mean()),
        "best_return_se": float(ret[k].std(ddof=1) / np.sqrt(n)),
        "returns": {
            ",".join(f"{x:g}" for x in c): float(r)
            for c, r in zip(combos, ret.mean(1), strict=True)
        },
        "best_constant": {"speed": speeds[jb], "return": float(const[:, jb].mean())},
        "wins_over_best_constant": float(np.mean(ret[k] > const[:, jb])),
        "episodes": n,
        "wall_s": round(time.perf_counter() - t0, 1),
    }


def main(argv: Sequence[str] | None = None) -> int:
    """``python -m agents.expert_calibration {speed-control,braking} [--out PATH] [--small]``."""
    ap = argparse.ArgumentParser(prog="python -m agents.expert_calibration")
    ap.add_argument("task", choices=("speed-control", "braking"))
    ap.add_argument("--out", type=Path, default=None)
    ap.add_argument("--small", action="store_true", help="a tiny run (for trying it out)")
    args = ap.parse_args(argv)
    log = lambda m: print(m, file=sys.stderr, flush=True)  # noqa: E731
    if args.task == "speed-control":
        kw = (
            dict(training_episodes=40, holdout_episodes=10, validation_episodes=20)
            if args.small
            else {}
        )
        rec = calibrate_speed_control_expert(log=log, **kw)
        out = args.out or SPEED_CONTROL_DATA
    else:
        kw = dict(validation_episodes=5) if args.small else {}
        rec = calibrate_braking_expert(log=log, **kw)
        out = args.out or BRAKING_DATA
    rec = {
        "command": "python -m agents.expert_calibration " + " ".join(argv or sys.argv[1:]),
        **provenance(),
        "created_utc": time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime()),
        **rec,
    }
    out.parent.mkdir(parents=True, exist_ok=True)
    out.write_text(json.dumps(rec, indent=1) + "\n", encoding="utf-8")
    log(f"wrote {out}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
