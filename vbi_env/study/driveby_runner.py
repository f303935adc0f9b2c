"""Running a drive-by data set: the chunks to compute, where they run, the files at the end.

:func:`run_driveby` plans the chunks (:func:`~vbi_env.study.driveby_chunks.plan_driveby_chunks`,
a fixed function of the config), asks the store (:mod:`vbi_env.study.driveby_store`) which
chunk files the folder already holds (with ``resume``), computes the others (in this process,
or on Dask through :func:`~vbi_env.study.distributed.run_chunks`, the study's machinery) and
writes each chunk's file as soon as it is computed. At the end it runs the baseline analysis
(:mod:`vbi_env.study.driveby_analysis`) over every chunk, one in memory at a time, and writes
``labels.csv``, ``scenarios.csv``, ``baseline.csv`` and the figure
(:mod:`vbi_env.study.driveby_figure`).
"""

from __future__ import annotations

import contextlib
import os
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from vbi_env.study.distributed import check_where, run_chunks
from vbi_env.study.driveby_analysis import (
    BASELINE_COLUMNS,
    add_shifts,
    baseline_rows,
    baseline_summary,
)
from vbi_env.study.driveby_chunks import (
    DrivebyChunk,
    compute_driveby_chunk,
    driveby_chunk_spec,
    plan_driveby_chunks,
)
from vbi_env.study.driveby_config import DrivebyConfig, coerce_driveby
from vbi_env.study.driveby_figure import make_driveby_figure
from vbi_env.study.driveby_store import (
    CHUNK_DIR,
    LABEL_COLUMNS,
    MANIFEST,
    DrivebyStore,
    load_chunk,
    stored_driveby_config,
)

__all__ = ["DrivebyResult", "run_driveby"]


@dataclass
class DrivebyResult:
    """What :func:`run_driveby` did.

    Attributes
    ----------
    config : DrivebyConfig
        The data set.
    out : pathlib.Path or None
        Its folder (None: nothing written, the arrays are in ``chunks``).
    files : list of pathlib.Path
        The files written.
    computed, reused : list of int
        Indices of the chunks computed by this call, and found complete in ``out``.
    baseline : list of dict
        The baseline rows (:data:`~vbi_env.study.driveby_analysis.BASELINE_COLUMNS`).
    summary : list of dict
        :func:`~vbi_env.study.driveby_analysis.baseline_summary` of them.
    chunks : dict
        Chunk index -> arrays, when ``out`` is None.
    elapsed : float
        Wall time (s).
    """

    config: DrivebyConfig
    out: Path | None
    files: list[Path] = field(default_factory=list)
    computed: list[int] = field(default_factory=list)
    reused: list[int] = field(default_factory=list)
    baseline: list[dict[str, Any]] = field(default_factory=list)
    summary: list[dict[str, Any]] = field(default_factory=list)
    chunks: dict[int, dict[str, Any]] = field(default_factory=dict)
    elapsed: float = 0.0

    @property
    def n_crossings(self) -> int:
        """Crossings of the data set."""
        return self.config.n_crossings

    def table(self, channel: str = "body") -> str:
        """Return the baseline's error table of one channel, as ``vbi-study`` prints it."""
        lines = [
            f"{self.config.describe()}",
            f"first-frequency estimate from the {channel} channel (peak of the Welch PSD within "
            "+-25 % of the FE f1; mean over the chunk's crossings):",
            f"{'vehicle':<16}{'road':<8}{'speed':>7}{'res. Hz':>9}{'found':>7}{'mean|err|':>11}"
            f"{'max|err|':>10}{'within':>8}",
        ]
        for s in self.summary:
            if s["channel"] != channel:
                continue
            lines.append(
                f"{s['vehicle']:<16}{s['road_class']:<8}{s['speed']:>7.3g}{s['resolution']:>9.3f}"
                f"{s['found']:>7.0%}{s['mean_abs_error']:>11.3f}{s['max_abs_error']:>10.3f}"
                f"{s['within']:>8.0%}"
            )
        return "\n".join(lines)


def run_driveby(
    config: Any = None,
    out: str | os.PathLike | None = None,
    resume: bool = False,
    workers: int | None = None,
    scheduler: str | None = None,
    progress: bool = True,
    figures: bool = True,
    threads: int | None = 1,
) -> DrivebyResult:
    """Compute a drive-by data set: labelled crossings with the drive-by records, and its baseline.

    Parameters
    ----------
    config : DrivebyConfig, str, dict or None
        A :class:`DrivebyConfig`, a drive-by preset name (``"driveby"``, ``"driveby-quick"``,
        ``"driveby-span"``, ``"driveby-span-quick"``) or a table of keys; None: ``"driveby"``
        (or, with ``resume``, the config stored in ``out``).
    out : str, path or None
        Folder for driveby.json, chunks/, labels.csv, scenarios.csv, baseline.csv and the
        figure (None: nothing written; the arrays are returned in ``chunks``).
    resume : bool
        Keep the chunk files already in ``out`` (refused if it holds another data set).
    workers : int or None
        Compute the chunks on a local Dask cluster of that many single-threaded processes.
    scheduler : str or None
        Compute them on an existing Dask cluster (its address).
    progress : bool
        Show a tqdm bar (on a terminal).
    figures : bool
        Write ``fig_driveby_f1.png``.
    threads : int or None
        BLAS threads per process while crossings run (None: the library's setting).

    Returns
    -------
    DrivebyResult
        The files, the chunks computed and reused, the baseline.

    Raises
    ------
    ConfigError
        Bad input (a :class:`~vbi_env.study.store.StudyError` for an unusable ``out``),
        before anything is computed.
    """
    t0 = time.perf_counter()
    check_where(workers, scheduler)
    out_path = None if out is None else Path(out)
    if config is None and resume and out_path is not None and (out_path / MANIFEST).exists():
        config = stored_driveby_config(out_path)
    cfg = coerce_driveby(config)
    result = DrivebyResult(cfg, out_path)
    store = None if out_path is None else DrivebyStore(out_path, cfg)
    with contextlib.nullcontext() if store is None else store.locked():
        _run(result, store, resume, workers, scheduler, progress, figures, threads)
    result.elapsed = time.perf_counter() - t0
    return result


def _run(
    result: DrivebyResult,
    store: DrivebyStore | None,
    resume: bool,
    workers: int | None,
    scheduler: str | None,
    progress: bool,
    figures: bool,
    threads: int | None,
) -> None:
    """Compute the missing chunks, write each as it completes, then the baseline and files."""
    cfg = result.config
    chunks = plan_driveby_chunks(cfg) if store is None else store.chunks
    done = set() if store is None else store.check(resume)
    if store is not None:
        store.start()
    todo = [c for c in chunks if c.index not in done]
    by_index = {c.index: c for c in chunks}
    rows: dict[int, list[dict[str, Any]]] = {}
    labels: dict[int, list[dict[str, Any]]] = {}
    scenarios: dict[int, dict[str, Any]] = {}

    def digest(chunk: DrivebyChunk, arrays: dict[str, Any]) -> None:
        rows[chunk.index] = baseline_rows(arrays, chunk.index)
        labels[chunk.index] = _label_rows(chunk, arrays)
        scenarios.setdefault(chunk.cell.scenario.index, _scenario_row(chunk, arrays))

    def accept(res: dict[str, Any]) -> None:
        chunk = by_index[res["chunk"]]
        if chunk.index in rows:  # a chunk computed twice (a Dask retry) counts once
            return
        if store is not None:
            result.files.append(store.write_chunk(chunk, res["arrays"]))
        else:
            result.chunks[chunk.index] = res["arrays"]
        result.computed.append(chunk.index)
        digest(chunk, res["arrays"])
        bar.update(len(chunk.seeds))

    specs = [driveby_chunk_spec(cfg, c, threads) for c in todo]
    bar = _progress_bar(sum(len(c.seeds) for c in todo), cfg.name, progress)
    try:
        if specs and workers is None and scheduler is None:
            for spec in specs:
                accept(compute_driveby_chunk(spec))
        elif specs:
            run_chunks(specs, compute_driveby_chunk, accept, workers, scheduler)
    finally:
        bar.close()
    for index in sorted(done):
        chunk = by_index[index]
        digest(chunk, load_chunk(store.path(chunk)))
        result.reused.append(index)
    result.baseline = add_shifts([r for i in sorted(rows) for r in rows[i]])
    result.summary = baseline_summary(result.baseline)
    if store is not None:
        result.files += store.finish(
            [r for i in sorted(labels) for r in labels[i]],
            [scenarios[i] for i in sorted(scenarios)],
            result.baseline,
            BASELINE_COLUMNS,
        )
        if figures:
            fig = make_driveby_figure(result.baseline, store.out)
            if fig is not None:
                result.files.append(fig)


def _label_rows(chunk: DrivebyChunk, arrays: dict[str, Any]) -> list[dict[str, Any]]:
    """labels.csv rows of a chunk."""
    # the columns stored per crossing in the chunk (LABEL_COLUMNS: file, row, these, f1)
    keys = LABEL_COLUMNS[2:-1]
    out = []
    for i in range(len(arrays["seed"])):
        row: dict[str, Any] = {"file": f"{CHUNK_DIR}/{chunk.file_name}", "row": i}
        row.update({k: arrays[k][i].item() for k in keys})
        row["f1"] = float(arrays["bridge_frequencies"][i, 0])
        out.append(row)
    return out


def _scenario_row(chunk: DrivebyChunk, arrays: dict[str, Any]) -> dict[str, Any]:
    """scenarios.csv row of a chunk's scenario: its zone and FE frequencies (Hz)."""
    s = chunk.cell.scenario
    row: dict[str, Any] = {
        "scenario": s.index,
        "label": s.label(),
        "severity": s.severity,
        "damage_fraction": s.fraction,
        "damage_position": s.position,
        "damage_length": s.length,
        "mass_change": s.mass_change,
    }
    for k, f in enumerate(np.asarray(arrays["bridge_frequencies"][0]), start=1):
        row[f"f{k}"] = float(f)
    return row


class _NoBar:
    def update(self, n: int) -> None:
        pass

    def close(self) -> None:
        pass


def _progress_bar(total: int, name: str, progress: bool) -> Any:
    if not progress or total == 0:
        return _NoBar()
    from tqdm.auto import tqdm  # optional dependency ([study] extra)

    return tqdm(total=total, unit="crossing", desc=name, disable=None, leave=False)
