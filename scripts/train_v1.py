"""Train PPO / SAC on the v1 tasks for the v1 benchmark: N seeds per (algorithm, task, observation).

The command line of :mod:`agents.train_v1` (the training loop, hyperparameters, budgets, seeds
and the validation evaluations are there; the run files are named by
:func:`agents.learned_v1.run_stem`). Outputs in ``--out`` (default benchmarks/v1/models):
``<algo>_<task>_<observation>_s<k>.zip``, ``..._vecnormalize.pkl`` and ``....json``; the
validation references cached as ``validation_<task>_<budget>.json``.

The stated env-step budgets (``agents.train_v1.BUDGETS``) are the defaults; ``--timesteps``
overrides them (e.g. a tiny run in the tests). Runs of one call go one after another; start
several calls (for instance one per algorithm) to run them in parallel. Exit status 2 on bad
input.

Usage::

    python scripts/train_v1.py --seeds 5                         # the v1 table's runs
    python scripts/train_v1.py --algos ppo --tasks braking --observations onboard --seeds 5
    python scripts/train_v1.py --timesteps 256 --eval-every 128 --quick --seeds 1 --out /tmp/m
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from agents.suite_v1 import TASKS_V1
from agents.train_v1 import EVALUATIONS, check_runs, train_runs


def main(argv: list[str] | None = None) -> int:
    """Train every (algorithm, task, observation, seed) asked for; exit 2 on bad input."""
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--algos", nargs="+", default=None, help="ppo, sac (default: DEFAULT_PAIRS)")
    p.add_argument("--tasks", nargs="+", default=list(TASKS_V1))
    p.add_argument("--observations", nargs="+", default=None, help="full, onboard")
    p.add_argument("--seeds", type=int, default=5, help="run seeds 0 ... N-1 (default 5)")
    p.add_argument("--first-seed", type=int, default=0)
    p.add_argument("--timesteps", type=int, default=None, help="override BUDGETS")
    p.add_argument(
        "--eval-every", type=int, default=None, help=f"default: timesteps / {EVALUATIONS}"
    )
    p.add_argument("--quick", action="store_true", help="the QUICK validation budget")
    p.add_argument("--out", type=Path, default=Path("benchmarks/v1/models"))
    p.add_argument("--threads", type=int, default=1)
    args = p.parse_args(argv)
    try:
        pairs, seeds = check_runs(args.algos, args.observations, args.seeds, args.first_seed)
    except ValueError as err:
        print(f"train_v1: error: {err}", file=sys.stderr)
        return 2

    def log(msg: str) -> None:
        print(msg, file=sys.stderr, flush=True)

    records = train_runs(
        args.tasks,
        pairs,
        seeds,
        args.out,
        timesteps=args.timesteps,
        eval_every=args.eval_every,
        budget="quick" if args.quick else "full",
        threads=args.threads,
        log=log,
    )
    for r in records:
        print(
            f"{r['algo']} {r['task']} {r['observation']} seed {r['seed']}: "
            f"{r['env_steps_done']} steps, best validation score "
            f"{r['best_validation_score']:+.3f}, {r['wall_s']:.1f} s"
        )
    return 0


if __name__ == "__main__":
    sys.exit(main())
