"""vbi_env/study/report.py at a tiny size: report.md, the printed and Markdown tables, skewness.

Every number a table prints is the study's summary value rounded as printed; the damping
section's ratios are the bridge's; skewness is scipy's bias-corrected estimator.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy import stats
from study_support import small

from vbi_env.core import build_bridge
from vbi_env.study import run_study
from vbi_env.study.report import markdown_table, skewness, summary_table, write_report


@pytest.fixture(scope="module")
def tiny():
    """One 22.35 m span, 2 levels x 3 profiles, deflection and moment: 6 crossings."""
    cfg = small(
        fast=True,
        levels=[0.0, 512e-6],
        profiles=3,
        chunk_size=None,
        responses=["deflection", "moment"],
    )
    return run_study(cfg, progress=False, figures=False)


def test_skewness_is_the_adjusted_fisher_pearson_estimator():
    x = np.random.default_rng(4).gamma(2.0, size=50)
    assert skewness(x) == pytest.approx(stats.skew(x, bias=False), rel=1e-12)
    assert skewness(np.array([1.0, 2.0, 4.0])) == pytest.approx(
        stats.skew([1.0, 2.0, 4.0], bias=False), rel=1e-12
    )
    assert math.isnan(skewness(np.array([1.0, 2.0])))  # below 3 values
    assert math.isnan(skewness(np.full(5, 1.3)))  # no spread


def test_markdown_and_printed_tables_carry_the_summary(tiny):
    s = tiny.summary
    first = s[(s.response == "deflection") & (s.point == s.point.iloc[0])]
    table = markdown_table(first, paper=True, extra=("median", "p95", "lift-off"))
    lines = table.splitlines()
    assert len(lines) == 2 + len(first)
    assert lines[0].startswith("| convention | S_r (1e-6 m³) | class | speed | n | mean |")
    for line, r in zip(lines[2:], first.itertuples(index=False), strict=True):
        cells = [c.strip() for c in line.strip("|").split("|")]
        assert cells[1] == f"{r.gd * 1e6:g}" and cells[4] == str(r.n) == "3"
        assert cells[5:9] == [f"{v:.3f}" for v in (r.mean, r.max, r.min, r.std)]
        assert cells[9:11] == [f"{r.median:.3f}", f"{r.p95:.3f}"]
        assert cells[11] == str(r.lift_off)
        paper = cells[12:]
        if r.level == 1:  # S_r = 512e-6: the paper's Table 3 mean
            assert paper[0] == "1.175"
        if math.isnan(r.paper_std):
            assert paper[3] == "–"
    printed = summary_table(tiny).splitlines()
    assert printed[0].startswith(f"vbi-study {tiny.config.name}: every response at every section")
    assert len(printed) >= 3 + len(s)
    for line, r in zip(printed[3 : 3 + len(s)], s.itertuples(index=False), strict=True):
        assert f"{r.mean:.3f}" in line and f"{r.std:.3f}" in line and r.response in line


def test_report_md(tiny, tmp_path):
    path = write_report(tiny, tmp_path)
    assert path == tmp_path / "report.md"
    text = path.read_text(encoding="utf-8")
    cfg = tiny.config
    assert text.startswith(f"# vbi-study: {cfg.name}\n")
    assert f"Study hash `{cfg.hash}`" in text
    assert "Levels S_r = G_d(n0): 0, 512 × 1e-6 m³" in text
    assert "## 1+IM at the primary monitored point (midspan of span 1)" in text
    assert "## Every response at every section" in text
    # every deflection mean at the primary point is in the main table
    s = tiny.summary
    for r in s[s.response == "deflection"].itertuples(index=False):
        assert f"| {r.mean:.3f} |" in text
    # a study with moments gets the damping section: this span's modal damping ratios
    assert "## Damping and the moments' impact factors" in text
    bridge = build_bridge("simply-supported")
    f, zeta = bridge.natural_frequencies(8), bridge.damping_ratios(8)
    assert f"| 1 | {f[0]:.2f} | {zeta[0]:.4f} |" in text
    assert zeta[0] == pytest.approx(0.027, abs=1e-4) and zeta[1] == pytest.approx(0.027, abs=1e-4)
    # no figures were drawn: none is linked
    assert "![" not in text
    assert "## Replaying a crossing" in text
