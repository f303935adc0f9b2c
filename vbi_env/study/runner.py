"""Running a study: the chunks to compute, where they run, and the files at the end.

:func:`run_study` plans the study's chunks (:func:`~vbi_env.study.chunks.plan_chunks`, a
fixed function of the config), asks the results store (:mod:`vbi_env.study.store`) which
crossings an output folder already holds, computes the chunks with missing rows (in this
process, or on Dask through :func:`~vbi_env.study.distributed.run_chunks`), appends each
finished chunk's missing rows to the journal as it completes, then writes the canonical
``runs.csv``, ``summary.csv`` (:mod:`vbi_env.study.summary`), the figures
(:mod:`vbi_env.study.figures`) and ``report.md`` (:mod:`vbi_env.study.report`). An
interrupted-and-resumed study ends with files identical to an uninterrupted one.
:func:`load_study` reads a study back from its folder.
"""

from __future__ import annotations

import contextlib
import os
import time
from pathlib import Path
from typing import Any

from vbi_env.study.chunks import chunk_rows, chunk_spec, compute_chunk, plan_chunks
from vbi_env.study.config import StudyConfig, coerce_config
from vbi_env.study.distributed import check_where, run_chunks
from vbi_env.study.figures import make_figures
from vbi_env.study.figures_extra import make_extra_figures
from vbi_env.study.platoon_report import platoon_result, write_platoon_files
from vbi_env.study.presets import PAPER_SITE_ROAD
from vbi_env.study.report import write_report
from vbi_env.study.result import StudyResult, make_result
from vbi_env.study.store import ResultsStore, stored_config
from vbi_env.study.summary import code_exceedance, order_key, summarise
from vbi_env.study.traffic_report import traffic_result, write_traffic_files

__all__ = ["load_study", "run_study"]


def run_study(
    config: Any = None,
    out: str | os.PathLike | None = None,
    resume: bool = False,
    workers: int | None = None,
    scheduler: str | None = None,
    progress: bool = True,
    figures: bool = True,
    threads: int | None = 1,
) -> StudyResult:
    """Run a Monte Carlo impact-factor study through ``vbi/Crossing-v0`` vector rollouts.

    Parameters
    ----------
    config : StudyConfig, str, path, dict or None
        A :class:`StudyConfig`, a preset name (``"paper-table3"``), a ``.toml`` path or a
        ``{"study": ..., "env": ...}`` dict; None: ``"paper-table3"`` (or, with ``resume``,
        the config stored in ``out``).
    out : str, path or None
        Folder for study.json, runs.csv, summary.csv, codes.csv, figures and report.md (None:
        nothing is written).
    resume : bool
        Continue the study in ``out`` (refused if ``out`` holds a different study).
    workers : int or None
        Run the chunks on a local Dask cluster of that many single-threaded worker processes.
    scheduler : str or None
        Run the chunks on an existing Dask cluster (its address).
    progress : bool
        Show a tqdm bar (on a terminal).
    figures : bool
        Write the PNG figures (report.md is always written with ``out``).
    threads : int or None
        BLAS threads per process during rollouts (1 by default, see
        :func:`~vbi_env.study.chunks.blas_threads`; None: the library's).

    Returns
    -------
    StudyResult
        The runs, summary and codes (pandas DataFrames), the files written and bookkeeping.

    Raises
    ------
    ConfigError
        Bad input (a :class:`~vbi_env.study.store.StudyError` for an unusable ``out``),
        before anything is written.
    """
    t0 = time.perf_counter()
    check_where(workers, scheduler)
    out_path = None if out is None else Path(out)
    if config is None and resume and out_path is not None and (out_path / "study.json").exists():
        config = stored_config(out_path)
    cfg = coerce_config(config)
    if cfg.platoons or cfg.meeting:
        args = (resume, workers, scheduler, progress, figures, threads)
        result = _run_parts(cfg, out_path, *args)
        result.elapsed = time.perf_counter() - t0
        return result
    store = None if out_path is None else ResultsStore(out_path, cfg)
    with contextlib.nullcontext() if store is None else store.locked():
        result = _run(cfg, store, resume, workers, scheduler, progress, figures, threads)
    result.elapsed = time.perf_counter() - t0
    return result


def _run_parts(cfg, out_path, resume, workers, scheduler, progress, figures, threads):
    """Run a study of platoons or a meeting study: one study per part in ``out/<label>``.

    A part is a platoon (the study with it as ``env.vehicle``) or a meeting's case at one speed
    (a traffic study); each is a complete study of its own (resumable alone). ``out`` gets the
    parts side by side: ``platoons.csv`` (:mod:`~vbi_env.study.platoon_report`) or
    ``meeting.csv`` (:mod:`~vbi_env.study.traffic_report`), ``report.md`` and a figure.
    """
    if cfg.meeting:
        parts = [(case.label, case, sub) for case, sub in cfg.traffic_studies()]
        combine, write = traffic_result, write_traffic_files
    else:
        studies = zip(cfg.platoon_studies(), cfg.platoons, strict=True)
        parts = [(label, dict(table), sub) for (label, sub), table in studies]
        combine, write = platoon_result, write_platoon_files
    done = []
    for label, what, sub in parts:
        store = None if out_path is None else ResultsStore(out_path / label, sub)
        with contextlib.nullcontext() if store is None else store.locked():
            r = _run(sub, store, resume, workers, scheduler, progress, figures, threads)
        done.append((label, what, r))
    result = combine(cfg, done, out=out_path)
    if out_path is not None:
        result.files = [f for _, _, r in done for f in r.files]
        result.files += write(result, out_path, figures)
    return result


def _run(cfg, store, resume, workers, scheduler, progress, figures, threads) -> StudyResult:
    finished = {} if store is None else store.check(resume)
    chunks = plan_chunks(cfg)
    todo = [c for c in chunks if any(k not in finished for k in c.row_keys())]
    if store is not None:
        store.start(finished)
    rows: dict[tuple, dict[str, Any]] = dict(finished)
    pending = sum(sum(k not in finished for k in c.row_keys()) for c in todo)
    by_index = {c.index: c for c in todo}
    pairs = cfg.pairs  # every response at every section, from the same crossings

    def accept(result: dict[str, Any]) -> int:
        """Keep a computed chunk's missing rows (appended durably to runs.csv first)."""
        chunk = by_index[result["chunk"]]
        keyed = zip(chunk.row_keys(), chunk_rows(chunk, result, pairs), strict=True)
        new = {k: r for k, r in keyed if k not in rows}  # a chunk computed twice counts once
        if store is not None and new:
            store.append(list(new.values()))
        rows.update(new)
        return len(new)

    specs = [chunk_spec(cfg, c, threads) for c in todo]
    bar = _progress_bar(pending, cfg, progress)
    try:
        if specs and workers is None and scheduler is None:
            for spec in specs:
                bar.update(accept(compute_chunk(spec)))
        elif specs:
            run_chunks(
                specs, compute_chunk, lambda res: bar.update(accept(res)), workers, scheduler
            )
    finally:
        bar.close()
    ordered = sorted(rows.values(), key=order_key(cfg))
    summary = summarise(cfg, ordered)
    codes = code_exceedance(cfg, ordered)
    result = make_result(
        cfg,
        ordered,
        summary,
        codes=codes,
        out=None if store is None else store.out,
        computed=pending,
        reused=len(finished),
    )
    if store is not None:
        result.files = store.finish(ordered, summary, codes)
        if figures and not cfg.traffic:  # Figs. 5 and 7 draw the env's one vehicle
            result.files += make_figures(result, store.out, rough=PAPER_SITE_ROAD)
        if figures:
            result.files += make_extra_figures(result, store.out)
        result.files.append(write_report(result, store.out))
    return result


class _NoBar:
    def update(self, n: int) -> None:
        pass

    def close(self) -> None:
        pass


def _progress_bar(total: int, config: StudyConfig, progress: bool):
    if not progress or total == 0:
        return _NoBar()
    from tqdm.auto import tqdm  # optional dependency ([study] extra)

    # disable=None: shown on a terminal, silent when stderr is not a TTY (logs, CI)
    return tqdm(total=total, unit="crossing", desc=config.name, disable=None, leave=False)


def load_study(out: str | os.PathLike) -> StudyResult:
    """Read a finished (or partial) study back from its folder.

    Parameters
    ----------
    out : str or path
        The study's output folder.

    Returns
    -------
    StudyResult
        The runs as stored, the summary and codes recomputed from them.
    """
    out_path = Path(out)
    cfg = stored_config(out_path)
    rows = sorted(ResultsStore(out_path, cfg).read_finished().values(), key=order_key(cfg))
    return make_result(
        cfg,
        rows,
        summarise(cfg, rows),
        codes=code_exceedance(cfg, rows),
        out=out_path,
        reused=len(rows),
    )
