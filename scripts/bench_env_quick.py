"""Short env-steps/s measurement of SpeedControl-v0, single and 64-env vector, one line.

    python scripts/bench_env_quick.py          # prints: single vector (env-steps/s)
    python scripts/bench_env_quick.py --against OTHER_TREE --rounds 8   # paired rounds

A few seconds per run (2000 single-env steps after 200 of warm-up, 300 vector steps after 30),
so that two checkouts can be alternated many times in one command on a machine whose speed
drifts (scripts/bench_against.sh): the median of the rounds compares them where one long run
of each (scripts/bench_env.py) meets different machine states. ``decision_interval`` 0.05 s
(50 integrator steps per env step), random actions from a seeded action space.

``--against DIR``: ``--rounds`` rounds, each a fresh process of the other checkout's vbi_env
(``PYTHONPATH=DIR``) and then one of this one's; prints each round and the median and range
of the paired ratios (this / other; > 1: this checkout is faster).
"""

from __future__ import annotations

import argparse
import os
import subprocess
import sys
import time

import gymnasium as gym
import numpy as np

import vbi_env  # noqa: F401  (registers the ids)


def single(steps: int = 2000, warm: int = 200) -> float:
    """Env-steps/s of one env (resets included)."""
    env = gym.make("vbi/SpeedControl-v0", decision_interval=0.05)
    env.reset(seed=0)
    env.action_space.seed(0)
    actions = [env.action_space.sample() for _ in range(warm + steps)]
    episode = 0

    def run(batch):
        nonlocal episode
        for a in batch:
            _, _, terminated, truncated, _ = env.step(a)
            if terminated or truncated:
                episode += 1
                env.reset(seed=episode)

    run(actions[:warm])
    t0 = time.perf_counter()
    run(actions[warm:])
    return steps / (time.perf_counter() - t0)


def vector(num_envs: int = 64, steps: int = 300, warm: int = 30) -> float:
    """Env-steps/s (num_envs x vector steps) of the native vector env (autoreset)."""
    venv = gym.make_vec(
        "vbi/SpeedControl-v0",
        num_envs=num_envs,
        vectorization_mode="vector_entry_point",
        decision_interval=0.05,
    )
    venv.reset(seed=0)
    venv.action_space.seed(0)
    actions = [venv.action_space.sample() for _ in range(warm + steps)]
    for a in actions[:warm]:
        venv.step(a)
    t0 = time.perf_counter()
    for a in actions[warm:]:
        venv.step(a)
    return steps * num_envs / (time.perf_counter() - t0)


def measure(tree: str) -> tuple[float, float]:
    """(single, vector) env-steps/s in a fresh process importing the vbi_env of ``tree``."""
    env = dict(os.environ, PYTHONPATH=os.path.abspath(tree))
    out = subprocess.run(
        [sys.executable, os.path.abspath(__file__)],
        cwd=tree,
        env=env,
        capture_output=True,
        text=True,
        check=True,
    )
    single_rate, vector_rate = out.stdout.split()[-2:]
    return float(single_rate), float(vector_rate)


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--against", default=None, metavar="DIR", help="another checkout")
    p.add_argument("--rounds", type=int, default=4)
    args = p.parse_args(argv)
    if args.against is None:
        print(f"{single():.0f} {vector():.0f}")
        return 0
    here = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
    ratios = []
    print("round   other: single vector   this: single vector   (env-steps/s)")
    for k in range(args.rounds):
        other, this = measure(args.against), measure(here)
        ratios.append((this[0] / other[0], this[1] / other[1]))
        print(f"{k + 1:5d} {other[0]:15.0f} {other[1]:7.0f} {this[0]:14.0f} {this[1]:7.0f}")
    r = np.array(ratios)
    for col, name in enumerate(("single", "vector x64")):
        x = r[:, col]
        print(
            f"{name}: this / other median {np.median(x):.3f} [{x.min():.3f}, {x.max():.3f}] "
            f"over {len(x)} rounds"
        )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
