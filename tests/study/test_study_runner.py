"""run_study: env rollouts, statistics, durable results, resume, replay."""

from __future__ import annotations

import json
import os
import shutil
import subprocess
import sys

import numpy as np
import pandas as pd
import pytest
from study_support import small
from threadpoolctl import threadpool_info, threadpool_limits

import vbi_env
from vbi_env.core.simulate import REPRODUCIBILITY_RTOL
from vbi_env.study import RUN_COLUMNS, SUMMARY_COLUMNS, StudyError, load_study, replay, run_study
from vbi_env.study.chunks import blas_threads, plan_chunks

FILES = ("study.json", "runs.csv", "summary.csv")


def _read(out, names=FILES) -> dict[str, bytes]:
    return {n: (out / n).read_bytes() for n in names}


@pytest.fixture(scope="module")
def reference(tmp_path_factory):
    """The SMALL study run once, uninterrupted, with figures."""
    out = tmp_path_factory.mktemp("reference")
    res = run_study(small(), out=out, progress=False)
    return res, out


@pytest.fixture(scope="module")
def fast_reference(tmp_path_factory):
    """The SMALL study on one span, uninterrupted, no figures."""
    out = tmp_path_factory.mktemp("fast_reference")
    res = run_study(small(fast=True), out=out, progress=False, figures=False)
    return res, out


@pytest.mark.pinned
def test_runs_and_summary_tables(reference):
    res, out = reference
    cfg = res.config
    runs = res.runs
    assert tuple(runs.columns) == RUN_COLUMNS and tuple(res.summary.columns) == SUMMARY_COLUMNS
    assert len(runs) == cfg.n_crossings == 12 and res.computed == 12
    assert (runs.status == "ok").all()
    assert list(runs.seed) == [3, 4, 5, 6] * 3 and list(runs.profile) == [0, 1, 2, 3] * 3
    assert list(runs.road_class.unique()) == ["smooth", "C", "E"]
    np.testing.assert_allclose(runs.im, runs.daf - 1.0, rtol=0, atol=1e-15)
    # 1 + IM = R_D / R_S
    np.testing.assert_allclose(
        runs.daf, runs.max_dynamic_deflection / runs.max_static_deflection, rtol=1e-12
    )
    # the smooth road is the same crossing for every seed; rougher roads amplify more
    smooth = runs[runs.level == 0].daf
    # the paper case's smooth-road DAF (tests/core/test_paper_case.py pins it; docs: 1.0162)
    assert smooth.nunique() == 1
    assert smooth.iloc[0] == pytest.approx(1.016151507078702, rel=REPRODUCIBILITY_RTOL)
    means = res.summary["mean"].to_numpy()
    assert means[0] < means[1] < means[2]
    # the paper's Table 3 beside ours where it has the level
    s = res.summary
    assert s.loc[s.level == 1, "paper_mean"].item() == 1.175
    assert s.loc[s.level == 2, "paper_std"].item() == 0.405
    assert np.isnan(s.loc[s.level == 0, "paper_std"].item())
    for name in (
        *FILES,
        "report.md",
        "fig05_road_profiles.png",
        "fig07_deflections.png",
        "fig10_impact_factor.png",
        "fig11_mean_impact_factor.png",
    ):
        assert (out / name).stat().st_size > 0, name


def test_summary_recomputed_from_runs_csv_equals_summary_csv(reference):
    _, out = reference
    runs = pd.read_csv(out / "runs.csv")
    summary = pd.read_csv(out / "summary.csv")
    assert tuple(runs.columns) == RUN_COLUMNS
    stats = runs[runs.status == "ok"].groupby(["convention", "level", "speed"], sort=False).daf
    again = pd.DataFrame(
        {
            "n": stats.count(),
            "mean": stats.mean(),
            "max": stats.max(),
            "min": stats.min(),
            "std": stats.std(ddof=1),
            "median": stats.median(),
        }
    ).reset_index()
    assert len(again) == len(summary)
    for col in ("convention", "level", "speed", "n"):
        assert list(again[col]) == list(summary[col]), col
    for col in ("mean", "max", "min", "std", "median"):
        np.testing.assert_allclose(again[col], summary[col], rtol=1e-13, atol=1e-15, err_msg=col)


def test_rows_match_the_core_and_replay_exactly(reference):
    res, _ = reference
    cfg = res.config
    runs = res.runs
    # each crossing equals vbi_env.simulate with its seed (to rounding: other batch size)
    for level, gd in enumerate(cfg.levels):
        rows = runs[runs.level == level]
        sim = vbi_env.simulate(**cfg.core_kwargs("iso", gd, 10.0), seeds=list(rows.seed), record=())
        np.testing.assert_allclose(rows.daf, sim.daf, rtol=1e-12)
        np.testing.assert_array_equal(rows.lift_off, sim.lift_off)
    # replaying a row's chunk reproduces it bit for bit
    row = runs.iloc[7].to_dict()
    again = replay(cfg, row)
    for key in ("daf", "max_dynamic_deflection", "max_static_deflection", "min_contact_force"):
        assert again[key] == row[key], key
    alone = res.replay(7, exact=False)
    assert alone["daf"] == pytest.approx(row["daf"], rel=1e-12)


def test_in_memory_run_equals_written_run(reference):
    res, _ = reference
    mem = run_study(small(), progress=False, figures=False)
    pd.testing.assert_frame_equal(mem.runs, res.runs)
    pd.testing.assert_frame_equal(mem.summary, res.summary)
    back = load_study(reference[1])
    pd.testing.assert_frame_equal(back.runs, res.runs)
    pd.testing.assert_frame_equal(back.summary, res.summary)


def test_resume_after_a_torn_write_equals_an_uninterrupted_run(fast_reference, tmp_path):
    _, ref_out = fast_reference
    out = tmp_path / "study"
    cfg = small(fast=True)
    shutil.copytree(ref_out, out)
    lines = (out / "runs.csv").read_text().splitlines(keepends=True)
    # keep the header, 5 rows (two whole chunks and half of one) and a torn sixth line
    (out / "runs.csv").write_text("".join(lines[:6]) + lines[6][:17])
    (out / "summary.csv").unlink()
    res = run_study(cfg, out=out, resume=True, progress=False, figures=False)
    assert res.reused == 5 and res.computed == 7
    assert _read(out) == _read(ref_out)
    # resuming a finished study computes nothing and changes nothing
    res = run_study(cfg, out=out, resume=True, progress=False, figures=False)
    assert res.computed == 0 and res.reused == 12
    assert _read(out) == _read(ref_out)


def test_resume_without_a_config_uses_study_json(fast_reference, tmp_path):
    _, ref_out = fast_reference
    out = tmp_path / "s"
    shutil.copytree(ref_out, out)
    lines = (out / "runs.csv").read_text().splitlines(keepends=True)
    (out / "runs.csv").write_text("".join(lines[:3]))
    res = run_study(None, out=out, resume=True, progress=False, figures=False)
    assert res.computed == 10 and res.config.hash == small(fast=True).hash
    assert _read(out, ("runs.csv", "summary.csv")) == _read(ref_out, ("runs.csv", "summary.csv"))


def test_another_study_is_refused_and_nothing_is_overwritten(fast_reference, tmp_path):
    out = tmp_path / "s"
    shutil.copytree(fast_reference[1], out)
    before = _read(out)
    for resume in (False, True):
        with pytest.raises(StudyError, match=r"different study .*profiles: 4 there, 5 now"):
            run_study(small(fast=True, profiles=5), out=out, resume=resume, progress=False)
        assert _read(out) == before
    # a folder with results but no study.json is not ours
    (out / "study.json").unlink()
    with pytest.raises(StudyError, match=r"without study\.json"):
        run_study(small(fast=True), out=out, progress=False)
    # the same study again without resume is recomputed (same numbers)
    out2 = tmp_path / "t"
    run_study(small(fast=True), out=out2, progress=False, figures=False)
    res = run_study(small(fast=True), out=out2, progress=False, figures=False)
    assert res.computed == 12 and _read(out2)["runs.csv"] == before["runs.csv"]


def test_foreign_rows_are_refused(fast_reference, tmp_path):
    out = tmp_path / "s"
    shutil.copytree(fast_reference[1], out)
    text = (
        (out / "runs.csv")
        .read_text()
        .replace("iso,1,C,0.000512,10.0,0,3,", "iso,1,C,0.000512,10.0,0,9,")
    )
    (out / "runs.csv").write_text(text)
    with pytest.raises(StudyError, match="does not belong to this study"):
        run_study(small(fast=True), out=out, resume=True, progress=False)


def test_chunks_do_not_depend_on_the_execution_order():
    cfg = small(conventions=["iso", "paper-angular"])
    chunks = plan_chunks(cfg)
    assert [c.index for c in chunks] == list(range(len(chunks)))
    assert len(chunks) == 2 * 3 * 2
    assert {k for c in chunks for k in c.row_keys()} == {
        (conv, lv, 0, j) for conv in cfg.conventions for lv in range(3) for j in range(4)
    }
    meta = json.loads(json.dumps(cfg.fingerprint()))
    assert meta["study"]["conventions"] == ["iso", "paper-angular"]


def _blas_thread_counts() -> list[int]:
    return [p["num_threads"] for p in threadpool_info() if p["user_api"] == "blas"]


def test_blas_threads_is_restored():
    """The BLAS libraries' thread counts (threadpoolctl) inside and after the block."""
    with threadpool_limits(limits=2, user_api="blas"):  # a known setting to restore
        before = _blas_thread_counts()
        assert before and all(n == 2 for n in before), before
        with blas_threads(1):
            assert _blas_thread_counts() == [1] * len(before)
            a = np.ones((50, 50)) @ np.ones((50, 50))
        assert a[0, 0] == 50.0
        assert _blas_thread_counts() == before
        with blas_threads(None):  # None and 0 leave the setting alone
            assert _blas_thread_counts() == before
        with blas_threads(0):
            assert _blas_thread_counts() == before
        assert _blas_thread_counts() == before


def test_a_running_study_locks_its_folder(fast_reference, tmp_path):
    out = tmp_path / "s"
    shutil.copytree(fast_reference[1], out)
    lock = out / ".vbi-study.lock"
    sleeper = subprocess.Popen([sys.executable, "-c", "import time; time.sleep(60)"])
    try:
        lock.write_text(f"{sleeper.pid}\n")  # a live process holds it
        with pytest.raises(StudyError, match=rf"another vbi-study \(pid {sleeper.pid}\)"):
            run_study(small(fast=True), out=out, resume=True, progress=False)
    finally:
        sleeper.kill()
        sleeper.wait()
    # the holder is gone (as after a SIGKILL): the lock is taken over, then released
    res = run_study(small(fast=True), out=out, resume=True, progress=False, figures=False)
    assert res.computed == 0 and not lock.exists()
    assert os.listdir(out)
