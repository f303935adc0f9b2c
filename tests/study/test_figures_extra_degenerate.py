"""The convergence figure where every crossing of a level has the same 1+IM (a smooth road).

Its bootstrap interval is then one value, which the running mean (a sum divided by n) can
miss by a rounding unit: the error bars must be clipped at zero, not passed to matplotlib as
negative lengths (which raises ValueError).
"""

from __future__ import annotations

from types import SimpleNamespace

import numpy as np
import pytest

pd = pytest.importorskip("pandas")
pytest.importorskip("matplotlib")

from vbi_env.study.figures_extra import _fig_convergence  # noqa: E402


def test_identical_crossings_draw_without_negative_error_bars(tmp_path):
    value = 1.1  # 0.1 is not a binary fraction: the running mean of 7 copies rounds
    x = np.full(7, value)
    running_mean = np.cumsum(x)[-1] / x.size
    assert running_mean != value  # the rounding this test is about
    runs = pd.DataFrame(
        {
            "convention": "iso",
            "speed": 10.0,
            "status": "ok",
            "level": 0,
            "profile": np.arange(x.size),
            "daf": x,
        }
    )
    summary = pd.DataFrame(
        {
            "convention": ["iso"],
            "speed": [10.0],
            "level": [0],
            "gd": [0.0],
            "road_class": ["smooth"],
            "mean_lo": [value],
            "mean_hi": [value],
            "p95_lo": [value],
            "p95_hi": [value],
        }
    )
    view = SimpleNamespace(
        config=SimpleNamespace(conventions=["iso"], speeds=[10.0]),
        runs=runs,
        summary=summary,
        label="1+IM",
    )
    path = _fig_convergence(view, tmp_path / "convergence.png")
    assert path.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
