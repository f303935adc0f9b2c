"""The benchmark figures (agents/plots.py, agents/plots_v1.py): each writes a PNG of the size
its figsize and dpi give, with the drawn markers in it (not a blank canvas)."""

from __future__ import annotations

import struct

import numpy as np
import pytest

matplotlib = pytest.importorskip("matplotlib")

from matplotlib.image import imread  # noqa: E402

from agents.plots import plot_daf_vs_time  # noqa: E402
from agents.plots_v1 import plot_pareto_v1  # noqa: E402


def png_size(path) -> tuple[int, int]:
    """(width, height) in pixels from the PNG's IHDR chunk."""
    data = path.read_bytes()
    assert data[:8] == b"\x89PNG\r\n\x1a\n" and data[12:16] == b"IHDR"
    return struct.unpack(">II", data[16:24])


def coloured_pixels(path, rgb, tol=0.08) -> int:
    """How many pixels are within ``tol`` of the colour ``rgb`` (0..1)."""
    img = imread(path)[..., :3]
    return int(np.sum(np.all(np.abs(img - np.asarray(rgb)) < tol, axis=-1)))


def test_daf_against_travel_time(tmp_path):
    rows = [
        {"task": "braking", "policy": "rule-based", "travel_time_mean": 6.0, "daf_mean": 1.10,
         "daf_ci95": 0.01},
    ]  # fmt: skip
    sweep = [
        {"task": "braking", "policy": f"constant-speed-{v}", "travel_time_mean": 50.0 / v,
         "daf_mean": 1.0 + 0.02 * v, "target_met_rate": 1.0 if v < 12 else 0.5}
        for v in (6, 8, 10, 12)
    ]  # fmt: skip
    path = tmp_path / "daf.png"
    plot_daf_vs_time(path, rows, sweep)
    assert png_size(path) == (round(6.2 * 110), round(4.8 * 110))  # one panel, figsize x dpi
    # the rule-based marker is matplotlib's first colour (tab:blue, #1f77b4)
    assert coloured_pixels(path, (0x1F / 255, 0x77 / 255, 0xB4 / 255)) > 50
    # (one panel per task: test_pareto_v1 draws two)


def test_pareto_v1(tmp_path):
    rows = [
        {"task": t, "road": "all", "policy": p, "observation": obs, "travel_time_mean": tt,
         "daf_mean": d}
        for t in ("braking-v1", "speed-control-v1")
        for p, obs, tt, d in (("rule-based", "any", 8.0, 1.2), ("ppo", "full", 7.0, 1.1),
                              ("sac", "onboard", 7.5, 1.15))
    ] + [{"task": "braking-v1", "road": "C", "policy": "ppo", "observation": "full",
          "travel_time_mean": 1.0, "daf_mean": 9.0}]  # fmt: skip
    path = tmp_path / "pareto.png"
    plot_pareto_v1(path, rows)
    assert png_size(path) == (round(2 * 5.5 * 120), round(4.2 * 120))  # one panel per task
    # filled markers: 'full' in tab:blue, 'onboard' in tab:orange (#ff7f0e)
    assert coloured_pixels(path, (0x1F / 255, 0x77 / 255, 0xB4 / 255)) > 50
    assert coloured_pixels(path, (1.0, 0x7F / 255, 0x0E / 255)) > 50
    assert path.stat().st_size > 10_000
