"""Does pulsing pay? A 2.5 Hz full-throttle/full-brake square wave against a constant action.

Issue 14's acceptance: over 20 test seeds, the square wave (actions +1 / -1 alternating every
0.2 s: two decision steps of 0.1 s each) changes the mean DAF by at most 0.03 against the
constant action that gives the same mean travel time, on both v1 tasks (and their v2 ids). The
seeds are the v1 suite's test seeds (``agents.pulsing.seeds_of_check``). The v0 tasks are
measured for contrast (their quasi-static load transfer follows the command at once).

The command line of :mod:`agents.pulsing` (the measurement is there). For each id it prints
the mean DAF of the square wave and of the constant action u* of the same mean travel time
(found by bisection), their difference, and the coasting action's for reference. All episodes
of one policy run as one native vector env (one sub-env per seed, default config of the id).

``--actuator`` overrides the actuator of the v1 ids' truck for an ablation (which part of the
physics keeps pulsing from paying), e.g. ``--actuator max_jerk=inf`` (the lags alone) or
``--actuator max_jerk=inf,drive_time_constant=0.001,brake_time_constant=0.001`` (an almost
instantaneous actuator: only the body's pitch dynamics between the command and the axle loads).

Usage::

    python scripts/check_pulsing.py                 # the six ids, 20 test seeds (30000...)
    python scripts/check_pulsing.py --ids vbi/SpeedControl-v1 --seeds 5
    python scripts/check_pulsing.py --ids vbi/SpeedControl-v1 --actuator max_jerk=inf
    python scripts/check_pulsing.py --ids vbi/Braking-v1 --half-period 1.0   # 0.5 Hz

Only the default run (2.5 Hz, the trucks' own actuators) is the acceptance: its exit status is
1 when a v1 id's change exceeds 0.03.
"""

from __future__ import annotations

import argparse
import sys
import time

from agents import pulsing


def main(argv: list[str] | None = None) -> int:
    """Measure every id; exit 1 when a v1 id exceeds the bound."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--ids", default=",".join(pulsing.IDS), help="comma-separated env ids")
    parser.add_argument("--seeds", type=int, default=pulsing.SEEDS, help="test episodes per policy")
    parser.add_argument(
        "--actuator", default="", help="key=value,... over the v1 truck's actuator table"
    )
    parser.add_argument(
        "--half-period", type=float, default=pulsing.HALF_PERIOD, help="s (0.2: the issue's 2.5 Hz)"
    )
    args = parser.parse_args(argv)
    half = args.half_period
    ids = args.ids.split(",")
    seeds = pulsing.seeds_of_check(args.seeds)
    if args.actuator:
        table = {k: float(v) for k, v in (item.split("=") for item in args.actuator.split(","))}
        pulsing.OVERRIDES.update(pulsing.actuator_overrides(ids, table))
        print(f"actuator of the v1 truck: {table}")
    print(f"seeds {seeds[0]}..{seeds[-1]}; square wave +1/-1 every {half} s ({0.5 / half:g} Hz)")
    print(
        "| id | mean DAF, square wave | constant u* (same mean travel time) | mean DAF, u* | "
        "change | mean DAF, u = 0 | mean travel time (s) |"
    )
    print("| --- | --- | --- | --- | --- | --- | --- |")
    failed = False
    for env_id in ids:
        t0 = time.perf_counter()
        m = pulsing.measure(env_id, args.seeds, half)
        print(
            f"| `{env_id}` | {m['daf_wave']:.4f} | {m['u']:+.4f} | {m['daf_constant']:.4f} | "
            f"{m['change']:+.4f} | {m['daf_coast']:.4f} | {m['travel_wave']:.3f} "
            f"(u*: {m['travel_constant']:.3f}) |",
            flush=True,
        )
        print(f"  ({time.perf_counter() - t0:.0f} s)", file=sys.stderr)
        failed |= pulsing.exceeds(env_id, m["change"], half)
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
