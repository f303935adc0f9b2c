"""Steps per second of the environments, beside Gymnasium's CartPole-v1 for scale.

    python scripts/bench_env.py                 # the issue's numbers (~20 s)
    python scripts/bench_env.py --seconds 10 --profile
    python scripts/bench_env.py --backend numpy     # the core without its numba kernel

Measures (random actions, episodes reset as they end):

- CartPole-v1, one env, and its numpy vector env with ``--num-envs`` envs;
- one ``vbi/SpeedControl-v0`` env with ``decision_interval`` = 0.05 s (50 integrator steps of
  1 ms per env step);
- the native ``vbi/SpeedControl-v0`` vector env with ``--num-envs`` (64) envs, same settings;
- ``vbi/SpeedControl-v1`` and ``vbi/Braking-v1`` (their defaults: a 0.1 s decision interval of
  five 20 ms actuator sub-intervals, rigid-body trucks with payload levels) and their v2 ids
  (the speed-floor governor), single and vector, beside ``vbi/SpeedControl-v0`` at the same
  0.1 s interval (``--no-v1`` leaves them out).

Targets (issue #3, a 2-core machine): >= 2 000 steps/s single, >= 100 000 env-steps/s for 64
envs; for the v1 ids >= 2 000 single and >= 50 000 for 64 envs. ``--profile`` prints the
functions that dominate the vector env's time.
"""

from __future__ import annotations

import argparse
import cProfile
import io
import json
import pstats
import time

import gymnasium as gym
import numpy as np
from bench_support import load, machine

import vbi_env  # noqa: F401  (registers the ids)
from vbi_env.envs.spec import SPEED_CONTROL_ID

TARGET_SINGLE = 2_000.0
TARGET_VECTOR = 100_000.0


def _warm_up(step, actions, reset, limit: float = 30.0) -> None:
    """Step until an episode has ended (a reset, then an autoreset of some sub-env, has run
    every compiled code path of the kernel: the first call compiles or loads it from numba's
    cache) and at least 0.5 s has passed; at most ``limit`` s."""
    start, ended = time.perf_counter(), False
    while time.perf_counter() - start < limit:
        for a in actions:
            terminated, truncated = step(a)
            if np.any(terminated) or np.any(truncated):
                ended = True
                if reset is not None:
                    reset()
        if ended and time.perf_counter() - start > 0.5:
            return


def bench_single(env, seconds: float, seed: int = 0) -> float:
    """Env steps per second of a single env (random actions, resets included)."""
    env.action_space.seed(seed)
    env.reset(seed=seed)
    actions = [env.action_space.sample() for _ in range(256)]
    _warm_up(lambda a: env.step(a)[2:4], actions, env.reset)
    n = 0
    start = time.perf_counter()
    while (elapsed := time.perf_counter() - start) < seconds:
        for a in actions:
            _, _, terminated, truncated, _ = env.step(a)
            if terminated or truncated:
                env.reset()
        n += len(actions)
    return n / elapsed


def bench_vector(venv, seconds: float, seed: int = 0) -> float:
    """Env steps per second (num_envs x vector steps) of a vector env (autoreset)."""
    venv.action_space.seed(seed)
    actions = [venv.action_space.sample() for _ in range(64)]
    venv.reset(seed=seed)
    _warm_up(lambda a: venv.step(a)[2:4], actions, None)
    n = 0
    start = time.perf_counter()
    while (elapsed := time.perf_counter() - start) < seconds:
        for a in actions[:8]:
            venv.step(a)
        n += 8
    return n * venv.num_envs / elapsed


def profile_vector(venv, steps: int = 400, top: int = 15) -> str:
    venv.reset(seed=1)
    actions = [venv.action_space.sample() for _ in range(steps)]
    prof = cProfile.Profile()
    prof.enable()
    for a in actions:
        venv.step(a)
    prof.disable()
    out = io.StringIO()
    pstats.Stats(prof, stream=out).sort_stats("tottime").print_stats(top)
    return out.getvalue()


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--seconds", type=float, default=4.0, help="time per measurement (s)")
    parser.add_argument("--num-envs", type=int, default=64)
    parser.add_argument("--decision-interval", type=float, default=0.05)
    parser.add_argument(
        "--backend", default=None, help="solver backend of the core (auto, numpy, numba)"
    )
    parser.add_argument("--profile", action="store_true", help="profile the vector env")
    parser.add_argument("--no-v1", action="store_true", help="leave the v1 and v2 ids out")
    parser.add_argument("--json", action="store_true", help="print the results as JSON")
    args = parser.parse_args(argv)
    n_envs, interval, seconds = args.num_envs, args.decision_interval, args.seconds
    config = {"decision_interval": interval}
    if args.backend is not None:
        config["backend"] = args.backend

    results: dict[str, float] = {}
    results["CartPole-v1 single"] = bench_single(
        gym.make("CartPole-v1", disable_env_checker=True).unwrapped, seconds
    )
    results[f"CartPole-v1 vector x{n_envs}"] = bench_vector(
        gym.make_vec("CartPole-v1", num_envs=n_envs, vectorization_mode="vector_entry_point"),
        seconds,
    )
    name = SPEED_CONTROL_ID.removeprefix("vbi/")
    single = gym.make(SPEED_CONTROL_ID, **config).unwrapped
    results[f"{name} single"] = bench_single(single, seconds)
    venv = gym.make_vec(
        SPEED_CONTROL_ID,
        num_envs=n_envs,
        vectorization_mode="vector_entry_point",
        **config,
    )
    results[f"{name} vector x{n_envs}"] = bench_vector(venv, seconds)

    if not args.no_v1:
        for env_id, cfg in (
            (SPEED_CONTROL_ID, {"decision_interval": 0.1}),
            ("vbi/SpeedControl-v1", {}),
            ("vbi/Braking-v1", {}),
            ("vbi/SpeedControl-v2", {}),
            ("vbi/Braking-v2", {}),
        ):
            label = env_id.removeprefix("vbi/") + (" @ 0.1 s" if cfg else "")
            if args.backend is not None:
                cfg = {**cfg, "backend": args.backend}
            results[f"{label} single"] = bench_single(gym.make(env_id, **cfg).unwrapped, seconds)
            results[f"{label} vector x{n_envs}"] = bench_vector(
                gym.make_vec(
                    env_id, num_envs=n_envs, vectorization_mode="vector_entry_point", **cfg
                ),
                seconds,
            )

    sc_single = results[f"{name} single"]
    sc_vec = results[f"{name} vector x{n_envs}"]
    steps = round(interval / 1e-3)
    if args.json:
        print(json.dumps({"steps_per_second": results, "decision_interval": interval}, indent=2))
    else:
        print(f"vbi_env env benchmark: {machine()}, gymnasium {gym.__version__}; {load()}")
        print(
            f"SpeedControl-v0: decision_interval = {interval} s = {steps} integrator steps, "
            f"solver backend {single.config.solver.backend!r}\n"
        )
        print(f"{'environment':32s} {'env-steps/s':>14s}")
        for name, value in results.items():
            print(f"{name:32s} {value:14,.0f}")
        print()
        cartpole = results["CartPole-v1 single"]
        print(f"SpeedControl single / CartPole single : {sc_single / cartpole:.4f}")
        print(f"SpeedControl vector / single          : {sc_vec / sc_single:.1f}x")
        print(
            f"integrator steps/s (single, vector)   : {sc_single * steps:,.0f}, "
            f"{sc_vec * steps:,.0f}"
        )
        print(
            f"target single >= {TARGET_SINGLE:,.0f}: {sc_single / TARGET_SINGLE:.0%} of target; "
            f"vector x{n_envs} >= {TARGET_VECTOR:,.0f}: {sc_vec / TARGET_VECTOR:.0%} of target"
        )
    if args.profile:
        print("\nprofile of the vector env (top functions by own time):")
        print(profile_vector(venv))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
