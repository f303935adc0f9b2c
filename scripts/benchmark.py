"""``vbi-bench`` without installing the console script: same arguments.

    python scripts/benchmark.py --quick
    python scripts/benchmark.py --out benchmarks/results.csv \
        --plot docs/img/bench_daf_vs_travel_time.png --sweep-out benchmarks/constant_speed_sweep.csv

See ``python scripts/benchmark.py --help`` and :mod:`agents.evaluate`.
"""

from __future__ import annotations

import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))  # run from a checkout

from agents.evaluate import main

if __name__ == "__main__":
    sys.exit(main())
