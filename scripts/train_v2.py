"""Train PPO / SAC with the set-point action on the v1 tasks (the v2 recipe): N seeds per
(algorithm, task, observation), each run resumable.

The command line of :mod:`agents.training` (the set-point action, the discount per task, the
budgets, hyperparameters, seeds, checkpoints and the validation evaluations are there).
Outputs in ``--out`` (default benchmarks/v2/models): ``<algo>_<task>_<observation>_s<k>.zip``,
``..._vecnormalize.pkl``, ``....json`` and the ``..._checkpoint*`` files; the validation
references cached as ``validation_<task>_<budget>.json``. Rerunning a command continues its
unfinished runs from their last checkpoint (a larger ``--timesteps`` extends finished ones).
Exit status 2 on bad input.

Usage::

    python scripts/train_v2.py --algos ppo --observations full --seeds 5   # PPO, 1 M steps
    python scripts/train_v2.py --algos sac --observations full --tasks braking --seeds 5
    python scripts/train_v2.py --timesteps 256 --eval-every 128 --quick --seeds 1 --out /tmp/m
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from agents.suite_v1 import TASKS_V1
from agents.training import EVALUATIONS, check_runs, train_runs


def main(argv: list[str] | None = None) -> int:
    """Train (or continue) every (algorithm, task, observation, seed) asked for; exit 2 on bad
    input."""
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--algos", nargs="+", default=["ppo"], help="ppo, sac (default: ppo)")
    p.add_argument("--tasks", nargs="+", default=list(TASKS_V1))
    p.add_argument("--observations", nargs="+", default=["full"], help="full, onboard")
    p.add_argument("--seeds", type=int, default=5, help="run seeds first ... first+N-1")
    p.add_argument("--first-seed", type=int, default=0)
    p.add_argument("--timesteps", type=int, default=None, help="override BUDGETS")
    p.add_argument(
        "--eval-every", type=int, default=None, help=f"default: timesteps / {EVALUATIONS}"
    )
    p.add_argument("--quick", action="store_true", help="the QUICK validation budget")
    p.add_argument("--out", type=Path, default=Path("benchmarks/v2/models"))
    p.add_argument("--threads", type=int, default=1)
    args = p.parse_args(argv)
    try:
        pairs, seeds = check_runs(args.algos, args.observations, args.seeds, args.first_seed)
        bad = [t for t in args.tasks if t not in TASKS_V1]
        if bad:
            raise ValueError(f"tasks {bad} are not allowed: must be among {', '.join(TASKS_V1)}")
        for name, value in (("--timesteps", args.timesteps), ("--eval-every", args.eval_every)):
            if value is not None and value < 1:
                raise ValueError(f"{name} = {value} is not allowed: must be >= 1")
    except ValueError as err:
        print(f"train_v2: error: {err}", file=sys.stderr)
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
            f"{r['best_validation_score']:+.3f} at {r['best_env_steps']} steps, "
            f"{r['wall_s']:.1f} s"
        )
    return 0


if __name__ == "__main__":
    sys.exit(main())
