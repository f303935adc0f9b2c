"""Scale-out of a study on Dask (``vbi-env[dist]``); dask is imported only here, lazily.

Each chunk of crossings is one Dask task: the runner passes the function that computes it
(:func:`vbi_env.study.chunks.compute_chunk`, one vector-env rollout), so this module knows
nothing of chunks. ``workers=N`` starts a :class:`~distributed.LocalCluster` of N worker
processes with one thread each; ``scheduler=ADDRESS`` connects to an existing cluster (its
workers need vbi_env installed). Results come back to the calling process, which appends them
to ``runs.csv`` as they complete. The chunks are the same as in-process; their numbers agree
with an in-process run to :data:`vbi_env.core.simulate.REPRODUCIBILITY_RTOL` (1e-7 relative;
measured up to 1e-8 in a DAF), not always bit for bit: a worker process starts with one BLAS
thread (Dask sets ``OPENBLAS_NUM_THREADS=1`` and the like), and the model's eigenproblem
rounds differently under another thread count (``tests/test_thread_independence.py``).

A worker that dies while it computes a chunk loses nothing written: the scheduler runs the
chunk again on another worker, and the runner keeps each crossing once (a row it already holds
is never appended again), so ``runs.csv`` ends with every crossing exactly once
(``tests/study/test_study_faults.py`` kills one mid-study).
"""

from __future__ import annotations

import logging
import uuid
from collections.abc import Callable, Sequence
from typing import Any

from vbi_env.config import ConfigError

__all__ = ["check_where", "run_chunks"]


def check_where(workers: Any, scheduler: Any) -> None:
    """Refuse ``workers`` and ``scheduler`` together, and a worker count that is not >= 1.

    Raises
    ------
    ConfigError
        Naming the values, before anything runs.
    """
    if workers is not None and scheduler is not None:
        raise ConfigError(
            f"workers = {workers!r} and scheduler = {scheduler!r} are not allowed together: "
            "give one (a local cluster of N workers, or the address of an existing one)"
        )
    if workers is not None and (
        isinstance(workers, bool) or not isinstance(workers, int) or workers < 1
    ):
        raise ConfigError(f"workers = {workers!r} is not allowed: must be an integer >= 1")


def _import_distributed():
    try:
        import distributed
    except ImportError:  # pragma: no cover - depends on the installation
        raise ConfigError(
            "workers/scheduler need Dask: pip install 'vbi-env[dist]' (dask[distributed])"
        ) from None
    return distributed


def run_chunks(
    specs: Sequence[dict[str, Any]],
    compute: Callable[[dict[str, Any]], dict[str, Any]],
    on_result: Callable[[dict[str, Any]], Any],
    workers: int | None = None,
    scheduler: str | None = None,
) -> None:
    """Compute ``specs`` on Dask, calling ``on_result`` (in this process) as each completes.

    An interruption (KeyboardInterrupt) cancels the outstanding tasks and closes a local
    cluster; results already passed to ``on_result`` are kept by the caller.

    Parameters
    ----------
    specs : sequence of dict
        The chunks to compute, each with its index under ``"chunk"``.
    compute : callable
        A picklable module-level function, ``compute(spec) -> result``, run on the workers.
    on_result : callable
        Called with each result, in the order they complete.
    workers : int or None
        Start a local cluster of that many single-threaded worker processes.
    scheduler : str or None
        The address of an existing cluster (instead of ``workers``).
    """
    distributed = _import_distributed()

    cluster = None
    if scheduler is not None:
        try:
            client = distributed.Client(scheduler, timeout="20s")
        except (OSError, TimeoutError, ValueError) as err:
            raise ConfigError(
                f"scheduler = {scheduler!r} is not allowed: cannot connect ({err})"
            ) from None
    else:
        cluster = distributed.LocalCluster(
            n_workers=int(workers or 1),
            threads_per_worker=1,
            processes=True,
            dashboard_address=":0",  # a free port for the HTTP endpoints (no clash)
            silence_logs=logging.ERROR,
        )
        client = distributed.Client(cluster)
    token = uuid.uuid4().hex[:8]  # unique keys: a shared scheduler must not reuse results
    futures = []
    try:
        futures = [
            client.submit(compute, spec, key=f"vbi-study-{token}-chunk-{spec['chunk']}")
            for spec in specs
        ]
        for future in distributed.as_completed(futures):
            on_result(future.result())
    finally:
        for future in futures:
            if not future.done():
                future.cancel()
        client.close()
        if cluster is not None:
            cluster.close()
