"""Structured policy search (CMA-ES) on the v2 tasks: ``agents.policy_search`` (issue 27).

    python scripts/train_policy_search.py --tasks speed-control braking --seeds 5
    python scripts/train_policy_search.py --start expert   # from the experts' parameters
    python scripts/train_policy_search.py --tasks braking --observations onboard --seeds 1 \\
        --generations 5 --out /tmp/ps

Runs resume from their state in ``--out`` (default benchmarks/v2/models).
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from agents.experts import OBSERVATION_MODES
from agents.policy_search import FAMILIES, SearchSettings, centre_parameters, train

DEFAULT_OUT = Path(__file__).resolve().parent.parent / "benchmarks" / "v2" / "models"


def main(argv: list[str] | None = None) -> int:
    defaults = SearchSettings()
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--tasks", nargs="+", choices=list(FAMILIES), default=list(FAMILIES))
    ap.add_argument(
        "--observations", nargs="+", choices=OBSERVATION_MODES, default=list(OBSERVATION_MODES)
    )
    ap.add_argument(
        "--start",
        choices=("centre", "expert"),
        default="centre",
        help="centre: every parameter at the middle of its bounds (uninformed, the default); "
        "expert: the calibrated expert's parameters",
    )
    ap.add_argument("--seeds", type=int, default=5, help="run seeds 0 ... N-1")
    ap.add_argument("--generations", type=int, default=defaults.generations)
    ap.add_argument("--popsize", type=int, default=defaults.popsize)
    ap.add_argument("--episodes", type=int, default=defaults.episodes)
    ap.add_argument("--validation-episodes", type=int, default=defaults.validation_episodes)
    ap.add_argument("--out", type=Path, default=DEFAULT_OUT)
    args = ap.parse_args(argv)
    try:
        settings = SearchSettings(
            args.generations, args.popsize, args.episodes, args.validation_episodes
        )
    except ValueError as exc:
        ap.error(str(exc))
    for task in args.tasks:
        for obs in args.observations:
            for seed in range(args.seeds):
                rec = train(
                    task,
                    obs,
                    seed,
                    settings,
                    out_dir=args.out,
                    start=centre_parameters(task) if args.start == "centre" else None,
                    log=lambda m: print(m, file=sys.stderr, flush=True),
                )
                print(
                    f"{task} {obs} s{seed}: best validation {rec['best_validation_return']:.4f} "
                    f"(best constant {rec['reference']['validation_return']:.4f}), "
                    f"{rec['wall_s']:.0f} s"
                )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
