"""A short soak (``scripts/soak.py``, run as a program: tests import no scripts) of the v1 ids
and one v0 id: memory flat after the warm-up, pinned resets shown in ``info``, bad options
refused, no non-finite output. ``python scripts/soak.py --episodes 100000`` is the long run."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import pytest

from vbi_env.envs import V1_IDS

SCRIPT = Path(__file__).resolve().parents[2] / "scripts" / "soak.py"
IDS = (*V1_IDS, "vbi/Braking-v0")


# measured: 10-15 s on the shared 2-core machine (30 s when numba compiles the kernel first)
@pytest.mark.timeout(600)
def test_a_short_soak_of_the_v1_ids_keeps_memory_flat(tmp_path):
    out = tmp_path / "soak.json"
    argv = ["--episodes", "200", "--num-envs", "8", "--make-count", "20", "--out", str(out)]
    proc = subprocess.run(
        [sys.executable, str(SCRIPT), "--ids", ",".join(IDS), *argv],
        capture_output=True,
        text=True,
        timeout=540,
    )
    assert proc.returncode == 0, proc.stdout[-3000:] + proc.stderr[-3000:]
    summary = json.loads(out.read_text())
    assert summary["flat"] and "memory flat" in proc.stdout
    results = {r["label"]: r for r in summary["results"]}
    assert len(results) == 2 * len(IDS) + 1
    for env_id in IDS:
        single, vector = results[f"{env_id} single"], results[f"{env_id} vector x8"]
        assert single["episodes"] == 200 and single["steps"] == 200
        assert vector["episodes"] >= 200 and vector["steps"] >= 25
        for r in (single, vector):
            assert r["growth_after_warmup_mb"] <= summary["max_growth_mb"]
        if env_id in V1_IDS:  # 4 in 5 resets pinned, every 10th tried a bad option first
            assert single["resets_with_pins"] == 160 and single["bad_options_refused"] == 20
            assert vector["resets_with_pins"] >= 12
