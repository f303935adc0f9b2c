"""Each v2 row's mean return gain over the best single constant speed on the same episodes.

    python scripts/paired_gains_v2.py benchmarks/v2/full/episodes.csv

Reads ``vbi-bench --suite v2 --episodes-out`` and prints a Markdown table of
:func:`agents.scores.paired_gains` (95 % bootstrap CIs).
"""

from __future__ import annotations

import argparse
import csv
from pathlib import Path

from agents.scores import paired_gains


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("episodes", type=Path)
    args = p.parse_args(argv)
    with args.episodes.open() as fh:
        rows = list(csv.DictReader(fh))
    print(
        "| task | S | observation | policy | runs x episodes | gain over best-constant [95 % CI] |"
    )
    print("| --- | --- | --- | --- | --- | --- |")
    for g in paired_gains(rows):
        print(
            f"| {g['task']} | {g['test_seed']} | {g['observation']} | {g['policy']} | {g['n']} | "
            f"{g['gain']:+.3f} [{g['gain_lo']:+.3f}, {g['gain_hi']:+.3f}] |"
        )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
