"""The frozen v1 envs (``SpeedControl-v1``, ``Braking-v1``) replay their recorded trajectories.

``tests/data/v1_golden.npz`` (cases and recorder: ``tests/envs/golden.py``) holds single and
vector rollouts of both ids in both observation modes (sensor noise included), with reset
options pinning road class, payload and initial speed, on the compiled kernel and the numpy
backend, fixed seeds and actions. They must hold under the reproducibility policy
(``vbi_env.core.reproducibility``), as the v0 rollouts do: a change to any v1 trajectory fails
here, whatever the engine underneath.
"""

from __future__ import annotations

import pytest

from tests.envs.golden import CASES, assert_unchanged

pytestmark = pytest.mark.pinned  # compares with stored results: the reproducibility policy


@pytest.mark.parametrize("case", CASES["v1"], ids=[c.name for c in CASES["v1"]])
def test_v1_trajectories_unchanged(case):
    assert_unchanged("v1", case)
