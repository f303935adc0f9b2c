"""Throughput of the drive-by data set: labelled crossings per second, in one command.

The default truck (``foton-dumper``) on the paper's bridge (``nguyen-tri-phuong``, undamaged),
10 m/s, ISO class A road, ``--crossings`` road seeds in chunks of ``--chunk`` (one batched
``simulate`` call each), one BLAS thread, timed three ways, alternating which goes first,
``--repeat`` times (best and median):

  1. labelled: ``vbi_env.study.run_driveby(config, out=TMP, figures=False)`` -- the data set's
     own path end to end: the crossings with the drive-by records (vehicle DOF accelerations,
     deck and road under each axle, 100 Hz), the labels and FE frequencies, one NPZ file per
     chunk written atomically, then labels.csv and the baseline analysis over every chunk;
  2. records only: the same crossings through ``vbi_env.simulate(..., record=("vehicle_
     acceleration", "contact_response", "position"), record_interval=10)``, one call per
     chunk, nothing written;
  3. without drive-by records: ``vbi_env.simulate(..., record=())``, same calls.

The target (issue 28 item 4) is >= 100 labelled crossings per second.

    python scripts/bench_driveby.py [--crossings 200] [--chunk 100] [--repeat 3] [--json F]
"""

from __future__ import annotations

import argparse
import json
import statistics
import sys
import tempfile
import time

from bench_support import load, machine

import vbi_env
from vbi_env.study import DrivebyConfig, run_driveby
from vbi_env.study.driveby_chunks import RECORDS


def config(crossings: int, chunk: int) -> DrivebyConfig:
    """The benchmark's data set: one cell (undamaged, FOTON truck, class A, 10 m/s)."""
    return DrivebyConfig.from_dict(
        {
            "name": "bench-driveby",
            "bridge": "nguyen-tri-phuong",
            "severities": [0.0],
            "vehicles": ["foton-dumper"],
            "levels": ["A"],
            "speeds": [10.0],
            "profiles": crossings,
            "chunk_size": chunk,
            "record_interval": 10,
        }
    )


def run_labelled(cfg: DrivebyConfig) -> float:
    """Seconds of run_driveby into a fresh folder (files written, no figure)."""
    with tempfile.TemporaryDirectory() as tmp:
        t = time.perf_counter()
        run_driveby(cfg, out=tmp, progress=False, figures=False)
        return time.perf_counter() - t


def run_simulate(cfg: DrivebyConfig, record: tuple[str, ...]) -> float:
    """Seconds of the same crossings through simulate, one call per chunk."""
    seeds = list(cfg.cell_seeds(cfg.levels[0]))
    size = cfg.chunk_size or len(seeds)
    t = time.perf_counter()
    for start in range(0, len(seeds), size):
        vbi_env.simulate(
            bridge="nguyen-tri-phuong",
            vehicle="foton-dumper",
            road={"gd": cfg.levels[0]},
            speed=cfg.speeds[0],
            seeds=seeds[start : start + size],
            record=record,
            record_interval=cfg.record_interval,
            backend="numpy",
        )
    return time.perf_counter() - t


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--crossings", type=int, default=200)
    p.add_argument("--chunk", type=int, default=100)
    p.add_argument("--repeat", type=int, default=3)
    p.add_argument("--json", help="write the numbers to this file")
    args = p.parse_args(argv)
    cfg = config(args.crossings, args.chunk)
    n = cfg.n_crossings
    print(machine())
    print(load())
    print(
        f"{n} crossings of foton-dumper on nguyen-tri-phuong, 10 m/s, class A, chunks of "
        f"{args.chunk}, records at {cfg.sampling_rate:g} Hz"
    )
    run_simulate(config(2, 2), RECORDS)  # warm-up: the model build and first call
    cases = {
        "labelled": lambda: run_labelled(cfg),
        "records only": lambda: run_simulate(cfg, RECORDS),
        "without drive-by records": lambda: run_simulate(cfg, ()),
    }
    times: dict[str, list[float]] = {k: [] for k in cases}
    for rep in range(args.repeat):
        order = list(cases) if rep % 2 == 0 else list(reversed(cases))
        for name in order:
            times[name].append(cases[name]())
    out = {"machine": machine(), "crossings": n, "chunk": args.chunk}
    for name, ts in times.items():
        best, med = min(ts), statistics.median(ts)
        out[name] = {"best_s": best, "median_s": med, "per_s_best": n / best}
        print(f"{name:<26} best {best:6.2f} s ({n / best:6.1f} crossings/s), median {med:6.2f} s")
    ratio = times["labelled"][0] and min(times["labelled"]) / min(times["without drive-by records"])
    print(
        f"labelled / without records: {ratio:.2f}x; target >= 100 labelled crossings/s: "
        f"{'met' if n / min(times['labelled']) >= 100 else 'NOT met'}"
    )
    print(load())
    if args.json:
        with open(args.json, "w") as fh:
            json.dump(out, fh, indent=2)
    return 0


if __name__ == "__main__":
    sys.exit(main())
