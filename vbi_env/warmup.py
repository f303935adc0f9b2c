"""``python -m vbi_env.warmup``: compile the kernel variants before a first use waits for them.

    python -m vbi_env.warmup                      # the default trucks (2 variants)
    python -m vbi_env.warmup --all                # every library vehicle
    python -m vbi_env.warmup --vehicle two-axle-truck
    python -m vbi_env.warmup --jobs 2             # two variants compiling side by side
    python -m vbi_env.warmup --vehicle five-axle-semitrailer --lanes 1   # single envs only

Prints each (lanes, axles) variant and the seconds its first call took: seconds when it
compiled, well under one when numba's cache already held it (:mod:`vbi_env.core.warmup`).
"""

from __future__ import annotations

import argparse
import logging
import time
from collections.abc import Sequence

from vbi_env import presets
from vbi_env.core.warmup import DEFAULT_VEHICLES, LANE_WIDTHS, warm_up


def main(argv: Sequence[str] | None = None) -> int:
    """Run the warm-up; return the exit status."""
    parser = argparse.ArgumentParser(prog="python -m vbi_env.warmup", description=__doc__)
    parser.add_argument(
        "--vehicle",
        action="append",
        choices=sorted(presets.VEHICLE_PRESETS),
        help="a vehicle preset whose kernel variants to compile (repeatable; default: the "
        "default trucks, " + ", ".join(DEFAULT_VEHICLES) + ")",
    )
    parser.add_argument("--all", action="store_true", help="the variants of every library vehicle")
    parser.add_argument(
        "--lanes",
        type=int,
        action="append",
        choices=LANE_WIDTHS,
        help="only this block width (repeatable; default both: 1 for a single env or a small "
        "batch, the wide block for a large batch)",
    )
    parser.add_argument(
        "--jobs",
        type=int,
        default=1,
        help="processes compiling variants side by side (default 1; scripts/run.sh uses the "
        "number of CPUs)",
    )
    args = parser.parse_args(argv)
    if args.jobs < 1:
        parser.error(f"--jobs {args.jobs} is not allowed: must be >= 1")
    # each variant's line as it is ready (and the kernel's compile notice) on stderr
    logging.basicConfig(level=logging.INFO, format="%(message)s")
    start = time.perf_counter()
    vehicles = list(presets.VEHICLE_PRESETS) if args.all else args.vehicle
    done = warm_up(vehicles, jobs=args.jobs, lanes=args.lanes)
    print(f"{len(done)} kernel variant(s) ready in {time.perf_counter() - start:.1f} s")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
