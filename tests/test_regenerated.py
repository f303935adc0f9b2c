"""The published benchmark tables regenerate within the reproducibility policy on this machine.

Runs ``python scripts/check_regenerated.py`` (as a program: tests import no scripts) for the
two benchmark targets that take seconds: ``results`` (``vbi-bench``: ``benchmarks/results.csv``
and the constant-speed sweep, the learned rows at ``LEARNED_POLICY_RTOL``) and ``v1-quick``
(``vbi-bench --suite v1 --quick``: ``benchmarks/v1/quick/``). The documents and the full v1 table
take minutes: ``python scripts/check_regenerated.py`` and ``--all`` check them.
"""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]

pytestmark = pytest.mark.pinned  # compares with stored results: the reproducibility policy


@pytest.mark.parametrize("target", ["results", "v1-quick"])
def test_benchmark_tables_regenerate_within_tolerance(target):
    done = subprocess.run(
        [sys.executable, str(ROOT / "scripts" / "check_regenerated.py"), target],
        cwd=ROOT,
        capture_output=True,
        text=True,
        timeout=600,
    )
    assert done.returncode == 0, done.stdout + done.stderr
    assert "differs" not in done.stdout, done.stdout
