"""agents.pulsing's parts (the measurement itself: tests/envs/test_v1_pulsing.py); and
scripts/check_pulsing.py's command line (run as a program: tests import no scripts)."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import numpy as np

from agents import pulsing
from agents.suite_v1 import SEED_SETS
from vbi_env.envs import V0_CONTROL_IDS, V1_IDS, V2_IDS

SCRIPT = Path(__file__).resolve().parents[2] / "scripts" / "check_pulsing.py"


def test_the_square_wave_and_the_constant_action():
    wave = pulsing.square_wave(0.1)  # 2.5 Hz: two decision steps of +1, two of -1
    assert [float(wave(k, 3)[0, 0]) for k in range(6)] == [1, 1, -1, -1, 1, 1]
    assert wave(0, 3).shape == (3, 1) and wave(0, 3).dtype == np.float32
    assert np.all(pulsing.constant(0.25)(7, 2) == np.float32(0.25))


def test_the_seeds_are_the_v1_suites_test_seeds():
    """Never a training (0 ... 19 999) or validation seed: the test set's first block."""
    seeds = pulsing.seeds_of_check()
    assert seeds == list(range(SEED_SETS["test"], SEED_SETS["test"] + pulsing.SEEDS))
    assert min(seeds) >= SEED_SETS["test"] > SEED_SETS["validation"] > 19_999
    assert pulsing.seeds_of_check(6) == seeds[:6]


def test_the_acceptance_is_the_official_v1_and_v2_run_only(monkeypatch):
    assert (*V1_IDS, *V2_IDS, *V0_CONTROL_IDS) == pulsing.IDS
    assert pulsing.exceeds(V1_IDS[0], 0.031) and not pulsing.exceeds(V1_IDS[1], -0.03)
    assert pulsing.exceeds(V2_IDS[1], -0.031)
    assert not pulsing.exceeds(V0_CONTROL_IDS[0], 0.8)  # v0: the contrast, not the acceptance
    assert not pulsing.exceeds(V1_IDS[0], 0.5, half_period=1.0)
    monkeypatch.setitem(pulsing.OVERRIDES, V1_IDS[0], {"approach_length": 5.0})
    assert not pulsing.exceeds(V1_IDS[0], 0.5)


def test_the_actuator_ablation_overrides_the_v1_and_v2_truck_only():
    ids = [*V1_IDS, *V2_IDS, V0_CONTROL_IDS[0]]
    out = pulsing.actuator_overrides(ids, {"max_jerk": float("inf")})
    assert set(out) == {*V1_IDS, *V2_IDS}
    for table in out.values():
        assert table == {
            "vehicle": {"preset": "foton-dumper-rigid", "actuator": {"max_jerk": np.inf}}
        }


def test_a_tiny_run(monkeypatch):
    small = {"bridge": "simply-supported", "approach_length": 2.0, "road": {"harmonics": 8}}
    monkeypatch.setitem(pulsing.OVERRIDES, V2_IDS[1], small)
    seeds = pulsing.seeds_of_check(2)
    daf, travel = pulsing.run(V2_IDS[1], seeds, pulsing.constant(0.0))
    assert daf.shape == travel.shape == (2,) and np.all(daf >= 1.0) and np.all(travel > 0)


def test_the_command_line_parses():
    proc = subprocess.run(
        [sys.executable, str(SCRIPT), "--help"], capture_output=True, text=True, timeout=120
    )
    assert proc.returncode == 0 and "--actuator" in proc.stdout, proc.stderr
