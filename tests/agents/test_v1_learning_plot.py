"""The learning curves of training records (agents.plots_v1.learning_curves and its figure)."""

from __future__ import annotations

import numpy as np
import pytest

from agents.plots_v1 import learning_curves, plot_learning_curves_v1


def _record(task, algo, obs, points):
    return {
        "task": task,
        "algo": algo,
        "observation": obs,
        "learning_curve": [{"env_steps": s, "score_mean": v} for s, v in points],
    }


RECORDS = [
    _record("braking", "ppo", "full", [(0, -4.0), (100, -1.0), (200, 0.5)]),
    # another seed evaluated at slightly different steps: interpolated onto the first's
    _record("braking", "ppo", "full", [(0, -2.0), (120, 0.0), (200, 1.0)]),
    _record("braking", "sac", "full", [(0, -3.0), (200, 0.0)]),
]


def test_curves_group_by_run_kind_and_interpolate_each_seed():
    got = learning_curves(RECORDS)
    assert set(got) == {("braking", "ppo", "full"), ("braking", "sac", "full")}
    steps, scores = got[("braking", "ppo", "full")]
    np.testing.assert_array_equal(steps, [0.0, 100.0, 200.0])
    # the second seed at step 100: -2 + (0 - -2) * 100 / 120
    np.testing.assert_allclose(scores, [[-4.0, -1.0, 0.5], [-2.0, -2.0 + 2.0 * 100 / 120, 1.0]])
    steps, scores = got[("braking", "sac", "full")]
    assert scores.shape == (1, 2)


def test_the_figure_is_a_png(tmp_path):
    pytest.importorskip("matplotlib")
    path = tmp_path / "curves.png"
    plot_learning_curves_v1(path, RECORDS)
    assert path.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert path.stat().st_size > 10_000
