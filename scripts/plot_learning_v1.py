"""Draw the v1 training runs' learning curves and print one line per run kind.

    python scripts/plot_learning_v1.py                      # benchmarks/v1/models -> full/
    python scripts/plot_learning_v1.py --models DIR --out curves.png

Reads every run record ``<algo>_<task>_<observation>_s<seed>.json`` (a name that
:func:`agents.learned_v1.parse_run_stem` parses) that ``scripts/train_v1.py`` wrote in
``--models`` and draws
:func:`agents.plots_v1.plot_learning_curves_v1` (validation score against env steps: the
median over seeds and the seed range). Prints, per (task, algorithm, observation), the seeds,
the env-step budget, the median and range of the first and the last validation score, the
best validation score of each seed and the wall time of the runs.
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

import numpy as np

from agents.learned_v1 import parse_run_stem
from agents.plots_v1 import learning_curves, plot_learning_curves_v1


def main(argv: list[str] | None = None) -> int:
    """Draw the figure; exit 2 when the directory holds no run record."""
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--models", type=Path, default=Path("benchmarks/v1/models"))
    p.add_argument("--out", type=Path, default=Path("benchmarks/v1/full/learning_curves.png"))
    args = p.parse_args(argv)
    records = [
        json.loads(path.read_text())
        for path in sorted(args.models.glob("*.json"))
        if parse_run_stem(path.stem) is not None
    ]
    if not records:
        print(f"plot_learning_v1: error: no run records in {args.models}", file=sys.stderr)
        return 2
    args.out.parent.mkdir(parents=True, exist_ok=True)
    plot_learning_curves_v1(args.out, records)
    for (task, algo, obs), (steps, scores) in learning_curves(records).items():
        runs = [r for r in records if (r["task"], r["algo"], r["observation"]) == (task, algo, obs)]
        best = ", ".join(f"{r['best_validation_score']:+.2f}" for r in runs)
        print(
            f"{task} {algo} {obs}: {len(runs)} seeds x {runs[0]['timesteps']} env steps; "
            f"validation score at 0 steps {np.median(scores[:, 0]):+.2f} "
            f"[{scores[:, 0].min():+.2f}, {scores[:, 0].max():+.2f}], at {steps[-1]:.0f} "
            f"{np.median(scores[:, -1]):+.2f} [{scores[:, -1].min():+.2f}, "
            f"{scores[:, -1].max():+.2f}]; best per seed {best}; "
            f"{sum(r['wall_s'] for r in runs) / 60:.1f} min of runs"
        )
    print(f"wrote {args.out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
