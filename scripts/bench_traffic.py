"""Cost of a traffic per axle-step against the same axles as one vehicle, in one command.

Issue 28's target: a batch of crossings with traffic costs <= 1.3x per axle-step what the same
axles cost as one vehicle. Two cases on the paper's bridge (``nguyen-tri-phuong``), class C
road, ``--batch`` road seeds per ``simulate`` call, one BLAS thread, ``record=()``, each timed
``--repeat`` times alternating the order (best and median); cost = seconds / (crossings x
integrator steps x axles):

  1. *meeting FOTON trucks* (traffic: two ``foton-dumper`` at 10 m/s, one from each end, 6
     axles) against the *same six axles as one vehicle* (the platoon of the two trucks 10 m
     apart at 10 m/s, ``simulate(vehicle=[...], headway=10)``);
  2. *mixed meeting* (traffic: a ``two-axle-truck`` braking towards x = 0 and an ``hs20-44``
     towards increasing x, 5 axles) against *each vehicle alone* (its own ``simulate``, same
     start, speed and acceleration: the rigid bodies cannot be one vehicle), the axle-steps of
     the two summed.

Both sides on the numpy path (``backend="numpy"``: a traffic always runs there; for these
batches ``backend="auto"`` puts the one vehicle there too). ``--batch 8 --auto`` also times
the one vehicle on the compiled kernel (``backend="auto"`` for a batch <= 16), which a
traffic does not use.

    python scripts/bench_traffic.py [--batch 32] [--repeat 3] [--auto] [--json F]
"""

from __future__ import annotations

import argparse
import json
import statistics
import sys
import time

from bench_support import load, machine

import vbi_env

BRIDGE = "nguyen-tri-phuong"
L = 46.10  # its deck length (m)
MEETING_FOTON = [
    {"vehicle": "foton-dumper", "position": 0.0, "speed": 10.0},
    {"vehicle": "foton-dumper", "position": L, "speed": -10.0},
]
MIXED = [
    {"vehicle": "two-axle-truck", "position": L + 10.0, "speed": -15.0, "acceleration": -1.0},
    {"vehicle": "hs20-44", "position": -20.0, "speed": 20.0},
]


def timed(batch: int, backend: str, **kw) -> tuple[float, int]:
    """Seconds of one simulate call of ``batch`` class C crossings, and its step count."""
    t = time.perf_counter()
    r = vbi_env.simulate(BRIDGE, road="C", seeds=range(batch), record=(), backend=backend, **kw)
    return time.perf_counter() - t, len(r.time) - 1


def cases(batch: int, backend: str) -> dict:
    """Each timed thing: (run -> (seconds, axle-steps per crossing))."""
    traffic_axles = {"meeting": 6, "mixed": 5}

    def traffic(name, entries):
        def run():
            s, n = timed(batch, "numpy", traffic=entries)
            return s, n * traffic_axles[name]

        return run

    def platoon():
        s, n = timed(batch, backend, vehicle=["foton-dumper"] * 2, headway=10.0)
        return s, n * 6

    def alone():
        total_s = total_axle_steps = 0.0
        for entry, axles in zip(MIXED, (2, 3), strict=True):
            s, n = timed(batch, backend, traffic=[entry])
            total_s += s
            total_axle_steps += n * axles
        return total_s, total_axle_steps

    return {
        "meeting FOTON trucks (traffic)": traffic("meeting", MEETING_FOTON),
        "the six axles as one vehicle (platoon)": platoon,
        "mixed meeting (traffic)": traffic("mixed", MIXED),
        "each vehicle alone": alone,
    }


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--batch", type=int, default=32)
    p.add_argument("--repeat", type=int, default=3)
    p.add_argument("--auto", action="store_true", help="one vehicle with backend='auto'")
    p.add_argument("--json", help="write the numbers to this file")
    args = p.parse_args(argv)
    B = args.batch
    backend = "auto" if args.auto else "numpy"
    print(machine())
    print(load())
    print(f"{BRIDGE}, class C, batch {B}, record=(), one vehicle on backend={backend!r}")
    runs = cases(B, backend)
    for run in runs.values():  # warm-up: the model builds (and any kernel compile)
        run()
    times: dict[str, list[float]] = {k: [] for k in runs}
    work: dict[str, float] = {}
    for rep in range(args.repeat):
        order = list(runs) if rep % 2 == 0 else list(reversed(runs))
        for name in order:
            s, axle_steps = runs[name]()
            times[name].append(s)
            work[name] = axle_steps * B
    out: dict = {"machine": machine(), "batch": B, "backend": backend}
    cost = {}
    for name, ts in times.items():
        best, med = min(ts), statistics.median(ts)
        cost[name] = best / work[name] * 1e9
        out[name] = {"best_s": best, "median_s": med, "ns_per_axle_step": cost[name]}
        print(f"{name:<40} best {best:6.3f} s, median {med:6.3f} s, {cost[name]:7.1f} ns/axle-step")
    pairs = (
        ("meeting FOTON trucks (traffic)", "the six axles as one vehicle (platoon)"),
        ("mixed meeting (traffic)", "each vehicle alone"),
    )
    for a, b in pairs:
        ratio = cost[a] / cost[b]
        out[f"{a} / {b}"] = ratio
        verdict = "met" if ratio <= 1.3 else "NOT met"
        print(f"{a} / {b}: {ratio:.2f}x per axle-step (target <= 1.3x: {verdict})")
    print(load())
    if args.json:
        with open(args.json, "w") as fh:
            json.dump(out, fh, indent=2)
    return 0


if __name__ == "__main__":
    sys.exit(main())
