"""Speed of the simulation core, in one command (issue: simulation core, "Speed").

Times, in this process and on this machine:
  1. 600 crossings of the paper case (class C road, 10 m/s, dt 1 ms, default accuracy:
     modes="auto" with static correction) in ONE batched ``vbi_env.simulate`` call;
  2. one single crossing through the same call;
  3. one crossing of the straightforward implementation (dense assembly and dense solve of the
     coupled FE system every step, ``vbi_env.core.reference``).
Prints the absolute figures, the machine, and the per-crossing ratio 3 / (1 / 600).

    python scripts/bench_core.py [--repeat 3] [--crossings 600] [--json out.json]
"""

from __future__ import annotations

import argparse
import json
import time

import numpy as np
from bench_support import machine

import vbi_env
from vbi_env.core import build_bridge, build_road, build_vehicle
from vbi_env.core.reference import reference_crossing


def best_of(fn, repeat: int) -> float:
    times = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t0)
    return min(times)


def main(argv=None) -> dict:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--repeat", type=int, default=3, help="repetitions (best is reported)")
    p.add_argument("--crossings", type=int, default=600)
    p.add_argument("--json", help="also write the figures to this JSON file")
    args = p.parse_args(argv)
    case = {"road": "C", "speed": 10.0, "dt": 1e-3, "record": ()}
    seeds = list(range(args.crossings))
    vbi_env.simulate(**case, seeds=[0])  # warm-up: builds and caches the model
    t_batch = best_of(lambda: vbi_env.simulate(**case, seeds=seeds), args.repeat)
    t_single = best_of(lambda: vbi_env.simulate(**case, seeds=[0]), args.repeat)

    bridge, vehicle = build_bridge("nguyen-tri-phuong"), build_vehicle("foton-dumper")
    profile = build_road("C").sample(np.random.default_rng(0))
    t0 = time.perf_counter()
    ref = reference_crossing(bridge, vehicle, profile, 10.0, dt=1e-3, monitor=[11.175])
    t_ref = time.perf_counter() - t0
    fast = vbi_env.simulate(**case, seeds=[0], modes=None)
    per_crossing = t_batch / args.crossings
    out = {
        "machine": machine(),
        "crossings": args.crossings,
        "batch_s": t_batch,
        "single_s": t_single,
        "straightforward_s": t_ref,
        "per_crossing_batched_s": per_crossing,
        "ratio_straightforward_per_batched_crossing": t_ref / per_crossing,
        "ratio_straightforward_per_single_crossing": t_ref / t_single,
        "daf_check": {"straightforward": ref.daf, "core_full_fe": float(fast.daf[0])},
    }
    print(f"machine: {out['machine']}")
    print(f"{args.crossings} crossings, one batched call : {t_batch:8.3f} s  (target <= 2 s)")
    print(f"1 crossing, same call              : {t_single:8.3f} s")
    print(f"1 crossing, straightforward solver  : {t_ref:8.3f} s  (dense assembly + solve)")
    r_batch = out["ratio_straightforward_per_batched_crossing"]
    r_single = out["ratio_straightforward_per_single_crossing"]
    print(f"ratio straightforward / batched per crossing: {r_batch:8.0f}x  (target >= 1000x)")
    print(f"ratio straightforward / single crossing     : {r_single:8.0f}x")
    print(f"DAF of seed 0, straightforward {ref.daf:.6f} vs core (full FE) {fast.daf[0]:.6f}")
    if args.json:
        with open(args.json, "w") as fh:
            json.dump(out, fh, indent=2)
    return out


if __name__ == "__main__":
    main()
