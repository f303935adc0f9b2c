"""The frozen v0 envs replay the trajectories recorded before the layout change.

``tests/data/v0_golden.npz`` was written at commit 75389fa (before any module moved; the
cases and the recorder are ``tests/envs/golden.py``): observations, rewards, flags and every
numeric ``info`` entry of single and vector rollouts of the three v0 ids, numba and numpy
backends, on fixed seeds and actions, on a machine whose OpenBLAS ran its SkylakeX kernels.
They must hold under the reproducibility policy (``vbi_env.core.reproducibility``): the float32
observations within ``OBSERVATION_ULPS`` float32 ulps (or epsilons of each column's scale),
rewards, flags and ``info`` at ``REPRODUCIBILITY_RTOL`` of each entry and its column's scale;
bit for bit only on the machine that wrote the file.
"""

from __future__ import annotations

import pytest

from tests.envs.golden import CASES, assert_unchanged

pytestmark = pytest.mark.pinned  # compares with stored results: the reproducibility policy


@pytest.mark.parametrize("case", CASES["v0"], ids=[c.name for c in CASES["v0"]])
def test_v0_trajectories_unchanged(case):
    assert_unchanged("v0", case)
