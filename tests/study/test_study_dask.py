"""Dask scale-out: a LocalCluster computes the same numbers as the in-process run."""

from __future__ import annotations

import pandas as pd
import pytest
from study_support import SMALL_TOML, small

from vbi_env.study import run_study
from vbi_env.study.cli import main

distributed = pytest.importorskip("distributed")


@pytest.fixture(scope="module")
def cluster():
    import logging

    with distributed.LocalCluster(
        n_workers=2,
        threads_per_worker=1,
        processes=True,
        dashboard_address=":0",
        silence_logs=logging.ERROR,
    ) as c:
        yield c


def test_local_cluster_equals_in_process(cluster, tmp_path):
    cfg = small(fast=True, conventions=["iso", "paper-angular"])
    local = run_study(cfg, out=tmp_path / "local", progress=False, figures=False)
    remote = run_study(
        cfg,
        out=tmp_path / "dask",
        scheduler=cluster.scheduler_address,
        progress=False,
        figures=False,
    )
    pd.testing.assert_frame_equal(local.runs, remote.runs)
    pd.testing.assert_frame_equal(local.summary, remote.summary)
    for name in ("study.json", "runs.csv", "summary.csv", "report.md"):
        assert (tmp_path / "local" / name).read_bytes() == (tmp_path / "dask" / name).read_bytes()
    # resuming a partial study on the cluster computes only the missing chunks
    runs = tmp_path / "dask" / "runs.csv"
    runs.write_text("".join(runs.read_text().splitlines(keepends=True)[:8]))
    again = run_study(
        cfg,
        out=tmp_path / "dask",
        resume=True,
        scheduler=cluster.scheduler_address,
        progress=False,
        figures=False,
    )
    assert again.reused == 7 and again.computed == len(local.runs) - 7
    assert runs.read_bytes() == (tmp_path / "local" / "runs.csv").read_bytes()


def test_cli_workers_starts_a_local_cluster(tmp_path, capsys):
    toml = tmp_path / "small.toml"
    toml.write_text(SMALL_TOML)
    args = ["--config", str(toml), "--profiles", "3", "--no-figures", "--no-progress"]
    assert main([*args, "--workers", "2", "--out", str(tmp_path / "w")]) == 0
    assert "9 crossings (9 computed)" in capsys.readouterr().out
    assert main([*args, "--out", str(tmp_path / "local")]) == 0
    for name in ("study.json", "runs.csv", "summary.csv", "report.md"):
        assert (tmp_path / "w" / name).read_bytes() == (tmp_path / "local" / name).read_bytes()
