"""Short speed measurements of the warm path, one line: the core's advance and the envs.

    python scripts/bench_quick.py              # prints the four figures below
    python scripts/bench_quick.py --against OTHER_TREE --rounds 10   # paired rounds

Figures: ``Simulator.advance`` of 50 steps (the paper's bridge and truck, class C, controlled,
the compiled kernel; best of 7 x 20 calls) at 1 and at 64 crossings, in ns per crossing-step,
then ``vbi/SpeedControl-v0`` env-steps/s, single (2000 steps after 200 of warm-up) and 64-env
vector (300 steps after 30), ``decision_interval`` 0.05 s (50 integrator steps per env step),
random actions from a seeded action space. A few seconds per run, so that two checkouts can
be alternated many times in one command on a machine whose speed drifts
(scripts/bench_against.sh): the median of the paired rounds compares them where one long run
of each (scripts/bench_kernel.py, scripts/bench_env.py) meets different machine states.

``--against DIR``: ``--rounds`` rounds, each a fresh process of the other checkout's vbi_env
(``PYTHONPATH=DIR``) and one of this one's, the other first in odd rounds and second in even
ones; prints each round and the median and range of this checkout's paired speed-ups (> 1:
this checkout is faster).
"""

from __future__ import annotations

import argparse
import os
import subprocess
import sys
import time

import gymnasium as gym
import numpy as np
from bench_support import best, make_simulator

import vbi_env  # noqa: F401  (registers the ids)


def advance(batch: int, steps: int = 50) -> float:
    """ns per crossing-step of a warm ``Simulator.advance`` of ``steps`` steps at ``batch``."""
    sim = make_simulator(batch)
    accel = np.full(batch, 0.05)
    wall, _ = best(lambda: sim.advance(steps, accel=accel), calls=20, repeat=7)
    return wall / (batch * steps) * 1e9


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


#: the figures of a run, in the order printed; True where larger is faster
FIGURES = (
    ("advance, 1 crossing (ns/crossing-step)", False),
    ("advance, 64 crossings (ns/crossing-step)", False),
    ("SpeedControl-v0 single (env-steps/s)", True),
    ("SpeedControl-v0 vector x64 (env-steps/s)", True),
)


def measure(tree: str) -> tuple[float, ...]:
    """The figures of one run in a fresh process importing the vbi_env of ``tree``."""
    env = dict(os.environ, PYTHONPATH=os.path.abspath(tree))
    out = subprocess.run(
        [sys.executable, os.path.abspath(__file__)],
        cwd=tree,
        env=env,
        capture_output=True,
        text=True,
        check=True,
    )
    return tuple(float(x) for x in out.stdout.split()[-len(FIGURES) :])


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--against", default=None, metavar="DIR", help="another checkout")
    p.add_argument("--rounds", type=int, default=4)
    args = p.parse_args(argv)
    if args.against is None:
        print(f"{advance(1):.0f} {advance(64):.0f} {single():.0f} {vector():.0f}")
        return 0
    here = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
    speedups = []
    print("round, then each figure as other / this:")
    for k in range(args.rounds):
        if k % 2 == 0:  # alternate which side runs first: a machine that slows the second
            other, this = measure(args.against), measure(here)  # of two runs favours neither
        else:
            this, other = measure(here), measure(args.against)
        # this checkout's speed-up over the other: > 1 where this one is faster
        speedups.append(
            [
                t / o if larger else o / t
                for o, t, (_, larger) in zip(other, this, FIGURES, strict=True)
            ]
        )
        print(
            f"{k + 1:3d}  "
            + "   ".join(f"{o:.0f} / {t:.0f}" for o, t in zip(other, this, strict=True))
        )
    r = np.array(speedups)
    print(f"speed-up of this checkout (> 1: faster), median [min, max] over {args.rounds} rounds:")
    for col, (name, _) in enumerate(FIGURES):
        x = r[:, col]
        print(f"  {name:42s} {np.median(x):.3f} [{x.min():.3f}, {x.max():.3f}]")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
