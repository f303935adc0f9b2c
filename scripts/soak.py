"""Soak test: many short episodes of every env id, v0 and v1, memory (RSS) checked at intervals.

Each single-env episode is a reset (new road profile and road table, new initial speed) and
one step (``max_episode_time = decision_interval``); the vector variant runs ``--num-envs``
sub-envs in ``SameStep`` autoreset mode, so every step ends and restarts all of them. On the
v1 ids the resets go through the reset options too: single-env episodes pin, in turn, nothing,
the road class, the payload level, the initial speed and all three (one value each), every
tenth reset first tries a bad option (which must be refused naming it), and every other vector
step resets all sub-envs with one pin per sub-env (lists with unpinned entries); each pin must
show in ``info``. A third phase builds and closes envs of changing configs (the model caches
must stay bounded). Memory must stay flat: after a warm-up, the RSS may not grow by more than
``--max-growth-mb``.

    python scripts/soak.py --episodes 100000 --out results/soak.json
    python scripts/soak.py --episodes 2000 --ids vbi/Braking-v0 --phases single   # quick
    python scripts/soak.py --episodes 2000 --ids vbi/SpeedControl-v1,vbi/Braking-v1
"""

from __future__ import annotations

import argparse
import gc
import json
import sys
import time
import warnings
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np
import psutil

from vbi_env.envs import ENV_DEFINITIONS, V1_IDS, env_definition
from vbi_env.envs.options import OPTION_KEYS
from vbi_env.fuzz.configs import twelve_metre_span
from vbi_env.fuzz.options import Options, check_pins, check_refusal, valid_value

IDS = tuple(ENV_DEFINITIONS)

#: a 12 m span on a coarse mesh, a rough road of 32 harmonics, 20-step decisions
SOAK_CONFIG: dict[str, Any] = {
    "bridge": twelve_metre_span(),
    "road": {"class": "B", "harmonics": 32},
    "approach_length": 2.0,
    "decision_interval": 0.02,
    "max_episode_time": 0.02,
}
#: what the v1 single-env episodes pin, in turn (None: nothing)
PIN_CYCLE: tuple[tuple[str, ...] | None, ...] = (None, *((k,) for k in OPTION_KEYS), OPTION_KEYS)
#: bad options a v1 reset must refuse (the option at fault, its kind: see vbi_env.fuzz.options)
BAD_OPTIONS: tuple[tuple[dict[str, Any], str, str], ...] = (
    ({"road": "Z"}, "value", "road"),
    ({"payload": -1.0}, "value", "payload"),
    ({"initial_speed": float("nan")}, "value", "initial_speed"),
    ({"speed": 10.0}, "unknown", "speed"),
)


def rss_mb() -> float:
    return psutil.Process().memory_info().rss / 2**20


def _action(env_id: str, rng: np.random.Generator, batch: int | None = None):
    if not env_definition(env_id).controlled:
        return 0 if batch is None else np.zeros(batch, dtype=np.int64)
    shape = (1,) if batch is None else (batch, 1)
    return rng.uniform(-1.0, 1.0, size=shape).astype(np.float32)


class Tracker:
    """RSS samples against episodes done; the growth after the warm-up."""

    def __init__(self, label: str, warmup: int):
        self.label = label
        self.warmup = warmup
        self.samples: list[tuple[int, float, float]] = []  # (episodes, rss MB, seconds)
        self.t0 = time.perf_counter()
        self.sample(0)

    def sample(self, episodes: int) -> None:
        gc.collect()
        self.samples.append((episodes, rss_mb(), time.perf_counter() - self.t0))

    def summary(self) -> dict[str, Any]:
        eps = np.array([s[0] for s in self.samples])
        rss = np.array([s[1] for s in self.samples])
        after = eps >= self.warmup
        base = rss[after][0] if after.any() else rss[0]
        tail = after & (eps >= eps.max() / 2)
        slope = float(np.polyfit(eps[tail], rss[tail], 1)[0]) if tail.sum() >= 3 else 0.0
        elapsed = self.samples[-1][2]
        return {
            "label": self.label,
            "episodes": int(eps.max()),
            "seconds": round(elapsed, 1),
            "episodes_per_s": round(eps.max() / max(elapsed, 1e-9), 1),
            "rss_start_mb": round(float(rss[0]), 1),
            "rss_after_warmup_mb": round(float(base), 1),
            "rss_end_mb": round(float(rss[-1]), 1),
            "rss_max_mb": round(float(rss.max()), 1),
            "growth_after_warmup_mb": round(float(rss[-1] - base), 2),
            "slope_second_half_kb_per_1000_episodes": round(slope * 1000 * 1024, 2),
            "samples": [(int(e), round(r, 1), round(t, 1)) for e, r, t in self.samples],
        }


class Pins:
    """The reset options of the v1 soak episodes: pins drawn in turn, bad options refused."""

    def __init__(self, env: Any, batch: int | None):
        self.config = env.unwrapped.config
        self.batch = batch
        self.rng = np.random.default_rng(1)
        self.resets = 0
        self.pinned = 0
        self.refused = 0

    def single(self) -> Options:
        """The options of the next single-env reset (in the turn of :data:`PIN_CYCLE`)."""
        keys = PIN_CYCLE[self.resets % len(PIN_CYCLE)]
        self.resets += 1
        if keys is None:
            return Options(None)
        value = {k: valid_value(self.rng, k, self.config, "python") for k in keys}
        return Options(value, pins={k: [v] for k, v in value.items()}, what=repr(value))

    def per_env(self) -> Options:
        """Options pinning every key, one value per sub-env (every third unpinned)."""
        n = self.batch or 1
        per = {
            k: [
                None
                if (i + self.resets) % 3 == 0
                else valid_value(self.rng, k, self.config, "python")
                for i in range(n)
            ]
            for k in OPTION_KEYS
        }
        self.resets += 1
        return Options(per, pins=per, what=repr(per))

    def refuse(self, env: Any) -> None:
        """A reset with a bad option must be refused with a ValueError naming it."""
        value, fault, key = BAD_OPTIONS[self.refused % len(BAD_OPTIONS)]
        try:
            env.reset(options=value)
        except ValueError as err:
            check_refusal(err, Options(value, fault, key))
            self.refused += 1
            return
        raise AssertionError(f"options {value!r} accepted")

    def check(self, info: dict[str, Any], options: Options) -> None:
        """The pins show in ``info``."""
        if options.pins:
            check_pins(info, options)
            self.pinned += 1


def soak_single(env_id: str, episodes: int, interval: int, warmup: int) -> dict[str, Any]:
    env = gym.make(env_id, **SOAK_CONFIG)
    rng = np.random.default_rng(0)
    tr = Tracker(f"{env_id} single", warmup)
    pins = Pins(env, None) if env_id in V1_IDS else None
    steps = 0
    for ep in range(1, episodes + 1):
        if pins is None:
            obs, _ = env.reset(seed=ep)
        else:
            if ep % 10 == 0:
                pins.refuse(env)
            options = pins.single()
            obs, info = env.reset(seed=ep, options=options.value)
            pins.check(info, options)
        done = False
        while not done:
            obs, reward, terminated, truncated, info = env.step(_action(env_id, rng))
            steps += 1
            done = terminated or truncated
            if not np.all(np.isfinite(obs)) or not np.isfinite(reward):
                raise FloatingPointError(f"{env_id}: a non-finite output in episode {ep}")
            if "numerical_error" in info:
                raise FloatingPointError(f"{env_id}: {info['numerical_error']}")
        if ep % interval == 0 or ep == episodes:
            tr.sample(ep)
    env.close()
    out = tr.summary()
    out["steps"] = steps
    if pins is not None:
        out["resets_with_pins"] = pins.pinned
        out["bad_options_refused"] = pins.refused
    return out


def soak_vector(
    env_id: str, episodes: int, interval: int, warmup: int, num_envs: int
) -> dict[str, Any]:
    venv = gym.make_vec(
        env_id,
        num_envs,
        vectorization_mode="vector_entry_point",
        autoreset_mode="SameStep",
        **SOAK_CONFIG,
    )
    rng = np.random.default_rng(0)
    venv.reset(seed=0)
    pins = Pins(venv, num_envs) if env_id in V1_IDS else None
    tr = Tracker(f"{env_id} vector x{num_envs}", warmup)
    done_eps = steps = 0
    next_sample = interval
    while done_eps < episodes:
        if pins is not None and steps % 2 == 1:
            options = pins.per_env()
            _, info = venv.reset(options=options.value)
            pins.check(info, options)
        obs, reward, terminated, truncated, info = venv.step(_action(env_id, rng, num_envs))
        steps += 1
        done_eps += int(np.sum(terminated | truncated))
        if not (np.all(np.isfinite(obs)) and np.all(np.isfinite(reward))):
            raise FloatingPointError(f"{env_id}: a non-finite output at vector step {steps}")
        if "numerical_error" in info:
            raise FloatingPointError(f"{env_id}: {info['numerical_error']}")
        if done_eps >= next_sample or done_eps >= episodes:
            tr.sample(done_eps)
            next_sample += interval
    venv.close()
    out = tr.summary()
    out["steps"] = steps
    if pins is not None:
        out["resets_with_pins"] = pins.pinned
    return out


def soak_make(ids: tuple[str, ...], count: int, interval: int, warmup: int) -> dict[str, Any]:
    """Build, step and close envs of ``ids`` of changing configs (more than the model caches
    hold)."""
    tr = Tracker("make/close, changing configs", warmup)
    rng = np.random.default_rng(0)
    for i in range(1, count + 1):
        env_id = ids[i % len(ids)]
        cfg = dict(SOAK_CONFIG)
        cfg["bridge"] = {**SOAK_CONFIG["bridge"], "spans": [10.0 + (i % 97) * 0.05]}
        env = gym.make(env_id, **cfg)
        env.reset(seed=i)
        env.step(_action(env_id, rng))
        env.close()
        if i % interval == 0 or i == count:
            tr.sample(i)
    return tr.summary()


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawTextHelpFormatter)
    ap.add_argument("--episodes", type=int, default=100_000, help="episodes per id and phase")
    ap.add_argument("--ids", default=",".join(IDS))
    ap.add_argument("--phases", default="single,vector,make", help="single, vector, make")
    ap.add_argument("--num-envs", type=int, default=64)
    ap.add_argument("--interval", type=int, default=0, help="episodes between samples")
    ap.add_argument("--warmup", type=int, default=0, help="episodes before the baseline")
    ap.add_argument("--make-count", type=int, default=300, help="envs built in phase 'make'")
    ap.add_argument("--max-growth-mb", type=float, default=25.0)
    ap.add_argument("--out", type=Path, default=None)
    args = ap.parse_args(argv)
    interval = args.interval or max(1, args.episodes // 20)
    warmup = args.warmup or max(1, args.episodes // 10)
    phases = args.phases.split(",")
    warnings.simplefilter("ignore", UserWarning)
    warnings.filterwarnings("ignore", ".*is out of date", DeprecationWarning)  # the v0 ids
    results: list[dict[str, Any]] = []

    def report(r: dict[str, Any]) -> None:
        results.append(r)
        print(
            f"{r['label']}: {r['episodes']} episodes in {r['seconds']} s "
            f"({r['episodes_per_s']}/s); RSS {r['rss_start_mb']} -> "
            f"{r['rss_after_warmup_mb']} (after warm-up) -> {r['rss_end_mb']} MB, "
            f"growth {r['growth_after_warmup_mb']} MB",
            flush=True,
        )

    ids = tuple(args.ids.split(","))
    for env_id in ids:
        if "single" in phases:
            report(soak_single(env_id, args.episodes, interval, warmup))
        if "vector" in phases:
            report(soak_vector(env_id, args.episodes, interval, warmup, args.num_envs))
    if "make" in phases:
        make_interval = max(1, args.make_count // 10)
        report(soak_make(ids, args.make_count, make_interval, args.make_count // 5))
    bad = [r for r in results if r["growth_after_warmup_mb"] > args.max_growth_mb]
    summary = {
        "episodes_per_id_and_phase": args.episodes,
        "config": SOAK_CONFIG,
        "python": sys.version.split()[0],
        "max_growth_mb": args.max_growth_mb,
        "flat": not bad,
        "results": results,
    }
    if args.out is not None:
        args.out.parent.mkdir(parents=True, exist_ok=True)
        args.out.write_text(json.dumps(summary, indent=2))
    print("memory flat" if not bad else f"MEMORY GREW: {[r['label'] for r in bad]}")
    return 1 if bad else 0


if __name__ == "__main__":
    raise SystemExit(main())
