"""The compiled lock-step Newmark kernel: its dispatch, and its names under one import path.

An optional compiled kernel (numba) of the Newmark step for per-crossing kinematics: the same
scheme as :func:`vbi_env.core.integrators.newmark_chunk`, for batches whose crossings each
have their own kinematics (a single RL env, a vector env), where numpy's per-call overhead on
tiny arrays dominates. Results agree with the numpy path to rounding (tests). Used when numba
is installed (``pip install vbi-env[fast]``) and ``solver.backend`` is ``"auto"`` or
``"numba"``; linear contact and the equilibrium start only (other options take the numpy
path). Three modules, one job each:

- :mod:`vbi_env.core.kernel_pack`: the per-model constants, packed in the order of the
  kernel's parameters (:func:`model_arrays`);
- :mod:`vbi_env.core.kernel_numerics`: the compiled numerics (the passes of one step and
  :func:`_lanes`, the lock-step loop over blocks of crossings; the workspace layouts);
- this module: the dispatch. :func:`plan` cuts a batch into blocks of lanes, :func:`split`
  shares them between threads (:data:`THREADS`, :func:`set_threads`), :func:`newmark_kernel`
  runs them, and the first use of a compiled variant is announced when it compiles
  (:func:`_first_use`; numba's on-disk cache, :func:`_cache_dir`).

The names of the other two modules that callers use (``model_arrays``, ``AVAILABLE``,
``_lanes`` and the passes, the workspace rows) are importable from here too; the dispatch
calls ``_lanes`` through this module's name, so that replacing ``kernels._lanes`` (the tests'
interpreted twin) reroutes every call.
"""

from __future__ import annotations

import logging
import os
import threading
import time
from concurrent.futures import ThreadPoolExecutor

import numpy as np

from vbi_env.core.kernel_numerics import (  # noqa: F401 - the kernel's names, re-exported
    _FASTMATH,
    A_AEFF,
    A_TIME,
    A_V,
    A_X,
    AVAILABLE,
    M_FB,
    M_PROJ,
    M_Q,
    M_QD,
    M_QE,
    M_SH,
    M_WQ,
    M_WQD,
    ROW_PAD,
    _a_rows,
    _body_forces,
    _deck_x,
    _dense_width,
    _dense_width_of,
    _finish_outputs,
    _horner,
    _i_rows,
    _kinematics,
    _lanes,
    _locate,
    _m_cf,
    _predict_contact,
    _quintic,
    _road,
    _road_exact,
    _start,
    _start_dense,
    _static_shapes,
    _track_elements,
    _update_outputs,
    _vehicle_solve,
    _vehicle_solve_dense,
    numba,
)
from vbi_env.core.kernel_pack import (  # noqa: F401 - the packing, re-exported
    _dense_vehicle,
    _element_polynomials,
    _padded_block,
    _vehicle_blocks,
    model_arrays,
)

__all__ = [
    "AVAILABLE",
    "LANES",
    "NARROW_COST",
    "SCALAR_BELOW",
    "THREADS",
    "THREAD_WORK",
    "model_arrays",
    "newmark_kernel",
    "plan",
    "set_threads",
    "split",
]

#: crossings advanced in lock-step by one block
LANES = 32
#: a remainder of fewer crossings than this runs as one-lane blocks instead of a padded block
SCALAR_BELOW = 8
#: the cost of a crossing in a one-lane block, in lanes of a wide block (~850 vs ~200 ns)
NARROW_COST = 4.0
#: a second thread takes part from this much work (lanes x steps; ~180 ns each): ~5 ms. A
#: sleeping thread starts ~0.1 ms late and short concurrent bursts run slower on a 2-core VM:
#: SpeedControl-v0 vector envs (scripts/bench_env.py, one thread vs two) lost with two at
#: 64 x 50 (3 200: 1.3 vs 1.5 ms per step) and 256 x 50 (12 800: 58 vs 50 k env-steps/s),
#: broke even at 128 x 200 (25 600) and won at 256 x 200 (51 200: 20-21 k vs 15-17 k)
THREAD_WORK = 25000.0
#: threads sharing the blocks of a call (Python threads on the GIL-free kernel; no spinning
#: thread pool): ``VBI_ENV_KERNEL_THREADS``, default min(2, CPUs); 1 disables
THREADS = max(1, int(os.environ.get("VBI_ENV_KERNEL_THREADS", min(2, os.cpu_count() or 1))))

#: a kernel call that has not returned after this long (s) on the first use of its variant is
#: compiling it: one log line says so (:func:`_first_use`)
COMPILE_NOTICE_AFTER = 1.0

log = logging.getLogger(__name__)


_LANE_TUPLES: dict[int, tuple] = {}


def _lanes_of(width: int) -> tuple:
    """Return the lane-count token of the compiled kernel for blocks of ``width`` crossings."""
    t = _LANE_TUPLES.get(width)
    if t is None:
        t = _LANE_TUPLES[width] = (0,) * width
    return t


def plan(batch: int) -> list[tuple[int, int, int]]:
    """Return how a batch is cut into blocks of lanes.

    Entries (start, stop, lanes) run positions start:stop in blocks of ``lanes`` crossings.
    Wide entries are one lock-step block of :data:`LANES` crossings
    each (the last padded when it holds at least :data:`SCALAR_BELOW`); a smaller remainder
    runs in one-lane blocks, which compile to straight scalar code.
    """
    wide = LANES
    n_wide = batch // wide * wide
    rest = batch - n_wide
    if rest >= SCALAR_BELOW:
        n_wide = batch
    out = [(lo, min(lo + wide, n_wide), wide) for lo in range(0, n_wide, wide)]
    if n_wide < batch:
        out.append((n_wide, batch, 1))
    return out


_POOL: ThreadPoolExecutor | None = None


def _pool() -> ThreadPoolExecutor:
    global _POOL
    if _POOL is None:
        _POOL = ThreadPoolExecutor(max_workers=THREADS - 1, thread_name_prefix="vbi-kernel")
    return _POOL


def set_threads(n: int) -> None:
    """Use at most ``n`` >= 1 threads per kernel call from now on (:data:`THREADS`)."""
    global THREADS, _POOL
    n = int(n)
    if n < 1:
        raise ValueError(f"n = {n!r} is not allowed: must be >= 1 thread")
    if n != THREADS and _POOL is not None:
        _POOL.shutdown(wait=True)
        _POOL = None
    THREADS = n


def _forget_pool() -> None:
    """Forget the pool in a forked child: it has none of the parent's threads.

    The child starts its own pool when needed.
    """
    global _POOL
    _POOL = None


if hasattr(os, "register_at_fork"):
    os.register_at_fork(after_in_child=_forget_pool)


def _joined(blocks: list[tuple[int, int, int]]) -> list[tuple[int, int, int]]:
    """Join adjacent entries of :func:`plan` of the same width into one entry.

    :func:`_lanes` cuts them into the same blocks again, in one call from Python instead of
    several.
    """
    out: list[tuple[int, int, int]] = []
    for lo, hi, width in blocks:
        if out and out[-1][2] == width and out[-1][1] == lo and (lo - out[-1][0]) % width == 0:
            out[-1] = (out[-1][0], hi, width)
        else:
            out.append((lo, hi, width))
    return out


def split(blocks: list[tuple[int, int, int]]) -> tuple[list, list]:
    """Split the entries of :func:`plan` into two contiguous groups of about equal work.

    A crossing of a one-lane block costs about :data:`NARROW_COST` lanes of a wide block.
    """

    def cost(lo, hi, width):
        return float(width) if width > 1 else NARROW_COST * (hi - lo)

    total = sum(cost(*b) for b in blocks)
    first: list = []
    done = 0.0
    for k, (lo, hi, width) in enumerate(blocks):
        c = cost(lo, hi, width)
        if done + c <= total / 2:
            first.append((lo, hi, width))
            done += c
            continue
        if width == 1:  # cut the one-lane entry at the balancing crossing
            cut = lo + round((total / 2 - done) / NARROW_COST)
            if cut > lo:
                first.append((lo, cut, 1))
            rest = [(cut, hi, 1)] if cut < hi else []
            return first, rest + blocks[k + 1 :]
        if total / 2 - done > done + c - total / 2:  # closer to balanced with it
            first.append((lo, hi, width))
            k += 1
        return first, blocks[k:]
    return first, []


def _read_only(a):
    """Return an array as a read-only view (anything else unchanged)."""
    if isinstance(a, np.ndarray) and a.flags.writeable:
        a = a.view()
        a.flags.writeable = False
    return a


_USED: set[tuple[int, int]] = set()
_USED_LOCK = threading.Lock()


def _cache_dir() -> str:
    """Where numba caches the compiled kernel (``NUMBA_CACHE_DIR`` or beside this file)."""
    return os.environ.get("NUMBA_CACHE_DIR") or os.path.join(
        os.path.dirname(__file__), "__pycache__"
    )


def _first_use(width: int, n_axles: int, call) -> None:
    """Run ``call()``; on the first use of the (lanes, axles) variant, say so if it compiles.

    The first call of a variant in a process either loads it from numba's on-disk cache (well
    under a second) or compiles it (seconds): when the call is still running after
    :data:`COMPILE_NOTICE_AFTER` s, one INFO line of the ``vbi_env.core.kernels`` logger says
    what is being compiled and that it happens once per variant
    (``python -m vbi_env.warmup`` compiles the common ones ahead).
    """
    key = (width, n_axles)
    if key in _USED:
        call()
        return
    notice = threading.Timer(
        COMPILE_NOTICE_AFTER,
        log.info,
        (
            "compiling the Newmark kernel for %d lane(s) x %d axle(s): once per variant, then "
            "loaded from numba's cache in %s",
            width,
            n_axles,
            _cache_dir(),
        ),
    )
    notice.daemon = True
    start = time.perf_counter()
    notice.start()
    try:
        call()
    finally:
        notice.cancel()
        with _USED_LOCK:
            _USED.add(key)
    log.debug("kernel variant %s ready in %.2f s", key, time.perf_counter() - start)


def newmark_kernel(rows, kinematics, model, road, state, chunk, threads: int | None = None) -> None:
    """Advance the crossings ``rows`` by m steps, in place.

    ``kinematics`` = (controlled, x_start, v_start, accel, step0, dt, seg_steps, direction):
    ``x_start``, ``v_start``, ``accel`` (n_seg, B), ``step0`` (B,), ``seg_steps`` (n_seg,) the
    steps of each segment of piecewise-constant acceleration (one segment: a plain chunk of m
    steps); ``model`` = :func:`model_arrays`; ``road`` = (values, x0, spacing, smooth,
    amplitudes, phases, wavenumbers) of the :class:`~vbi_env.core.road.RoadTable`;
    ``state`` = (w_prev, T, s_out, mon_out), arrays (B, ...) of which the rows ``rows`` are
    updated: the carried predictor and forces, the final states and the last monitored
    outputs (B, >= c) with c = 2 nm (deflection | moment), or nm for
    ``model_arrays(..., moments=False)``; ``chunk`` = (chunk_max, chunk_static, chunk_min,
    finite), arrays (len(rows), ...) written for each position in ``rows``: max |Y| then
    max |body acceleration| (c + n), max |static deflection / moment| (c) and min tyre
    compression (n) over the chunk, and whether the final state and forces are finite.
    ``threads``: at most this many threads (default :data:`THREADS`) share the work when
    there is enough of it (:data:`THREAD_WORK`).
    """
    # the road's arrays as read-only views: a profile's own arrays are read-only, a table's
    # may not be, and numba compiles a variant per flag
    road = tuple(_read_only(a) for a in road)
    head = (*kinematics, *model, *road, *state)

    n_axles = state[1].shape[1]  # T: (B, n) tyre forces

    def run(blocks):
        for lo, hi, width in _joined(blocks):  # one compiled call per run of equal blocks
            _first_use(
                width,
                n_axles,
                lambda lo=lo, hi=hi, width=width: _lanes(
                    _lanes_of(width), rows[lo:hi], *head, *(c[lo:hi] for c in chunk)
                ),
            )

    blocks = plan(rows.shape[0])
    threads = THREADS if threads is None else max(1, int(threads))
    steps = int(np.sum(kinematics[6]))
    work = sum(w if w > 1 else NARROW_COST * (hi - lo) for lo, hi, w in blocks) * steps
    if threads < 2 or work < THREAD_WORK:
        run(blocks)
        return
    # two threads on disjoint rows (the compiled kernel releases the GIL)
    mine, theirs = split(blocks)
    if not mine or not theirs:
        run(blocks)
        return
    job = _pool().submit(run, theirs)
    try:
        run(mine)
    finally:
        job.result()
