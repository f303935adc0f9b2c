"""The first step a new user waits for: cold (empty numba cache) against warm, per env id.

    python scripts/bench_first_use.py                 # every id, single and 64-env vector
    python scripts/bench_first_use.py --ids vbi/Crossing-v0 --num-envs 1

Each case runs in a fresh Python process with its own empty ``NUMBA_CACHE_DIR`` (as on a fresh
install): ``gym.make`` (or the native vector env), ``reset`` and the first ``step`` are timed
apart, then the mean of later steps (warm). A second fresh process on the now filled cache
times the same first step again (what every later start pays: loading the compiled variant).
Prints a table and, with ``--json``, writes the rows.
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile

from bench_support import load, machine

from vbi_env.envs.spec import V0_IDS, V1_IDS

_CASE = r"""
import json, sys, time
t0 = time.perf_counter()
import gymnasium as gym
import numpy as np
import vbi_env
t_import = time.perf_counter() - t0
env_id, n = sys.argv[1], int(sys.argv[2])
t0 = time.perf_counter()
if n == 1:
    env = gym.make(env_id)
else:
    env = gym.make_vec(env_id, num_envs=n, vectorization_mode="vector_entry_point")
t_make = time.perf_counter() - t0
t0 = time.perf_counter()
env.reset(seed=0)
t_reset = time.perf_counter() - t0
env.action_space.seed(0)
t0 = time.perf_counter()
env.step(env.action_space.sample())
t_first = time.perf_counter() - t0
t0 = time.perf_counter()
for _ in range(20):
    env.step(env.action_space.sample())
t_warm = (time.perf_counter() - t0) / 20
print(json.dumps(dict(import_s=t_import, make_s=t_make, reset_s=t_reset, first_step_s=t_first,
                      warm_step_s=t_warm)))
"""


def run_case(env_id: str, num_envs: int, cache: str) -> dict:
    """Time one case in a fresh process whose numba cache is ``cache``."""
    env = dict(os.environ, NUMBA_CACHE_DIR=cache)
    out = subprocess.run(
        [sys.executable, "-c", _CASE, env_id, str(num_envs)],
        env=env,
        capture_output=True,
        text=True,
        check=True,
    )
    return json.loads(out.stdout.strip().splitlines()[-1])


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--ids", nargs="+", default=[*V0_IDS, *V1_IDS])
    parser.add_argument("--num-envs", type=int, nargs="+", default=[1, 64])
    parser.add_argument("--json", help="write the rows to this file")
    args = parser.parse_args()
    print(machine())
    print(load())
    rows = []
    header = (
        f"{'id':<22} {'envs':>4} {'cold first step s':>18} {'cached first step s':>20} "
        f"{'warm step ms':>12}"
    )
    print(header)
    for env_id in args.ids:
        for n in args.num_envs:
            with tempfile.TemporaryDirectory(prefix="vbi-numba-") as cache:
                cold = run_case(env_id, n, cache)
                cached = run_case(env_id, n, cache)
            row = {
                "id": env_id,
                "num_envs": n,
                "cold_reset_s": cold["reset_s"],
                "cold_first_step_s": cold["first_step_s"],
                "cached_reset_s": cached["reset_s"],
                "cached_first_step_s": cached["first_step_s"],
                "warm_step_s": cold["warm_step_s"],
            }
            rows.append(row)
            print(
                f"{env_id:<22} {n:>4} {cold['reset_s'] + cold['first_step_s']:>18.2f} "
                f"{cached['reset_s'] + cached['first_step_s']:>20.2f} "
                f"{1e3 * cold['warm_step_s']:>12.3f}",
                flush=True,
            )
    print(load())
    if args.json:
        with open(args.json, "w") as fh:
            json.dump({"machine": machine(), "rows": rows}, fh, indent=1)


if __name__ == "__main__":
    main()
