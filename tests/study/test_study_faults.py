"""Scale-out that survives faults: a worker killed mid-study, and a cluster of CLI processes.

- A Dask worker process is killed (SIGKILL) while it computes a chunk: the scheduler runs the
  chunk again elsewhere, and ``runs.csv`` holds every crossing exactly once, with the numbers
  of the in-process study.
- ``dask scheduler`` and ``dask worker`` started as separate processes, as a user of a cluster
  would, and ``vbi-study --scheduler`` (its ``main``) run against them: the same files as
  in-process.
"""

from __future__ import annotations

import csv
import functools
import json
import os
import signal
import subprocess
import sys
import threading
import time
from pathlib import Path

import pandas as pd
import pytest
import study_support
from study_support import SMALL_TOML, cli_env, compute_or_stall, small

from vbi_env.core.simulate import REPRODUCIBILITY_RTOL
from vbi_env.study import run_study
from vbi_env.study import runner as study_runner
from vbi_env.study.chunks import plan_chunks
from vbi_env.study.cli import main

distributed = pytest.importorskip("distributed")

#: The chunk whose first attempt is stalled and its worker killed (6 chunks in the study).
STALLED_CHUNK = 2


def _keys(runs_csv: Path) -> list[tuple]:
    with open(runs_csv, newline="") as fh:
        return [(r["convention"], r["level"], r["speed"], r["profile"]) for r in csv.DictReader(fh)]


def _same_results(a: Path, b: Path) -> None:
    """runs.csv, summary.csv and codes.csv of two folders: same rows, numbers to the
    reproducibility tolerance (a worker process may round the model's eigenproblem
    differently, vbi_env/study/distributed.py; bit for bit on the test machines)."""
    for name in ("runs.csv", "summary.csv", "codes.csv"):
        pd.testing.assert_frame_equal(
            pd.read_csv(a / name), pd.read_csv(b / name), rtol=REPRODUCIBILITY_RTOL, atol=0.0
        )


def _wait_for(path: Path, timeout: float, whole_line: bool = False) -> None:
    """Wait until ``path`` exists (``whole_line``: and holds a whole line: its writer may
    still be writing it)."""
    end = time.monotonic() + timeout
    while not (path.exists() and (not whole_line or path.read_text().endswith("\n"))):
        if time.monotonic() > end:
            raise TimeoutError(f"{path} did not appear within {timeout} s")
        time.sleep(0.02)


def test_killed_worker_leaves_every_crossing_exactly_once(tmp_path, monkeypatch):
    import cloudpickle

    cfg = small(fast=True)
    assert len(plan_chunks(cfg)) > STALLED_CHUNK
    local = run_study(cfg, out=tmp_path / "local", progress=False, figures=False)
    cloudpickle.register_pickle_by_value(study_support)  # the workers cannot import it
    monkeypatch.setattr(
        study_runner,
        "compute_chunk",
        functools.partial(compute_or_stall, str(tmp_path), STALLED_CHUNK),
    )
    marker = tmp_path / "stalled"
    killed: list[int] = []

    def kill_the_stalled_worker() -> None:
        _wait_for(marker, 60.0, whole_line=True)  # written before the stall's sleep starts
        pid = int(marker.read_text())
        os.kill(pid, signal.SIGKILL)
        killed.append(pid)

    import logging

    with distributed.LocalCluster(
        n_workers=2,
        threads_per_worker=1,
        processes=True,
        dashboard_address=":0",
        silence_logs=logging.CRITICAL,
    ) as cluster:
        pids = {w.pid for w in cluster.workers.values() if getattr(w, "pid", None)}
        killer = threading.Thread(target=kill_the_stalled_worker, daemon=True)
        killer.start()
        res = run_study(
            cfg,
            out=tmp_path / "dask",
            scheduler=cluster.scheduler_address,
            progress=False,
            figures=False,
        )
        killer.join(5.0)
    assert killed and (not pids or killed[0] in pids)  # a worker process of the cluster
    keys = _keys(tmp_path / "dask" / "runs.csv")
    assert len(keys) == len(set(keys)) == cfg.n_crossings  # no loss, no duplicate
    assert res.computed == cfg.n_crossings
    _same_results(tmp_path / "dask", tmp_path / "local")
    assert len(local.runs) == cfg.n_crossings


def _start(args: list[str], log: Path) -> subprocess.Popen:
    with open(log, "wb") as out:
        return subprocess.Popen(args, stdout=out, stderr=subprocess.STDOUT, env=cli_env())


def test_cli_study_on_a_cluster_of_separate_processes(tmp_path, capsys):
    dask = Path(sys.executable).with_name("dask")
    if not dask.exists():
        pytest.skip("the dask command line is not installed beside python")
    toml = tmp_path / "small.toml"
    toml.write_text(SMALL_TOML)
    address_file = tmp_path / "scheduler.json"
    args = ["--config", str(toml), "--profiles", "2", "--no-progress", "--no-figures"]
    procs = []
    try:
        scheduler = [str(dask), "scheduler", "--host", "127.0.0.1", "--port", "0"]
        scheduler += ["--no-dashboard", "--scheduler-file", str(address_file)]
        procs.append(_start(scheduler, tmp_path / "scheduler.log"))
        _wait_for(address_file, 45.0)
        worker = [str(dask), "worker", "--scheduler-file", str(address_file), "--nthreads", "1"]
        worker += ["--no-nanny", "--no-dashboard", "--death-timeout", "60"]
        procs.append(_start(worker, tmp_path / "worker.log"))
        address = json.loads(address_file.read_text())["address"]
        code = main([*args, "--scheduler", address, "--out", str(tmp_path / "remote")])
        assert code == 0, capsys.readouterr().err
        assert "6 crossings (6 computed)" in capsys.readouterr().out
    finally:
        for p in reversed(procs):  # the processes this test started, by their handles
            p.kill()
            p.wait(30)
    assert main([*args, "--out", str(tmp_path / "local")]) == 0
    assert (tmp_path / "remote" / "study.json").read_bytes() == (
        tmp_path / "local" / "study.json"
    ).read_bytes()
    _same_results(tmp_path / "remote", tmp_path / "local")


@pytest.mark.parametrize("name", ["study.json", "driveby.json"])
def test_an_unreadable_manifest_is_refused_naming_it(tmp_path, name):
    from vbi_env.study.store import StudyError, read_manifest

    path = tmp_path / name
    path.write_text("{not json")
    with pytest.raises(StudyError, match=f"its {name} is unreadable"):
        read_manifest(path, tmp_path)
    path.write_text('{"no": "hash"}')
    with pytest.raises(StudyError, match=f"its {name} is unreadable"):
        read_manifest(path, tmp_path)
    path.write_text('{"hash": "abc"}')
    assert read_manifest(path, tmp_path)["hash"] == "abc"
