"""Compile the kernel variants ahead of their first use (``python -m vbi_env.warmup``).

The compiled Newmark kernel (:mod:`vbi_env.core.kernels`) is specialised on two compile-time
values, the number of lanes of a block (1 or :data:`~vbi_env.core.kernels.LANES`) and the
number of axles; everything else is a run-time value. Each (lanes, axles) variant compiles
once (tens of seconds of CPU on a 2-core machine), then loads from numba's on-disk cache in a
fraction of a second.
:func:`warm_up` compiles the variants of the given vehicles (by default those of the default
trucks, :data:`DEFAULT_VEHICLES`) by running a short batched crossing of each, so that a first
env step, a study and the test suite load them instead of compiling them.
"""

from __future__ import annotations

import logging
import multiprocessing
import time
from collections.abc import Iterable
from concurrent.futures import ProcessPoolExecutor
from dataclasses import dataclass

import numpy as np

from vbi_env import presets
from vbi_env.core import actuation, kernels
from vbi_env.core.simulate import simulate
from vbi_env.core.vehicle import build_vehicle

__all__ = ["DEFAULT_VEHICLES", "LANE_WIDTHS", "KernelVariant", "kernel_variants", "warm_up"]

log = logging.getLogger(__name__)

#: the vehicles whose variants :func:`warm_up` compiles by default: the paper's truck (the
#: study, the v0 envs) and the default rigid-body truck (the v1 envs)
DEFAULT_VEHICLES = (presets.DEFAULT_VEHICLE, presets.DEFAULT_RIGID_VEHICLE)

#: crossings per warm-up batch for each lane count: one crossing runs one-lane blocks, a
#: batch of LANES crossings one full block (kernels.plan)
_BATCH_OF_LANES = {1: 1, kernels.LANES: kernels.LANES}

#: the block widths (crossings) the kernel compiles a variant for
LANE_WIDTHS = tuple(sorted(_BATCH_OF_LANES))


@dataclass(frozen=True)
class KernelVariant:
    """One compiled specialisation of the kernel.

    Attributes
    ----------
    lanes : int
        Crossings advanced in lock-step by one block.
    n_axles : int
        Axles of the vehicle.
    vehicle : str
        The library vehicle that stands for this axle count in the warm-up.
    """

    lanes: int
    n_axles: int
    vehicle: str


def kernel_variants(
    vehicles: Iterable[str] | None = None, lanes: Iterable[int] | None = None
) -> list[KernelVariant]:
    """Return the kernel variants that the given vehicle presets need.

    Parameters
    ----------
    vehicles : iterable of str, optional
        Vehicle preset names (default: :data:`DEFAULT_VEHICLES`; every library vehicle is
        ``vbi_env.presets.VEHICLE_PRESETS``).
    lanes : iterable of int, optional
        The block widths to include: 1 (a single env, a small batch) and/or
        :data:`~vbi_env.core.kernels.LANES` (a wide batch); default both.

    Returns
    -------
    list of KernelVariant
        One per (lanes, axle count).

    Raises
    ------
    ValueError
        If a lane count is not one the kernel compiles.
    """
    widths = list(LANE_WIDTHS) if lanes is None else sorted(set(lanes))
    for width in widths:
        if width not in LANE_WIDTHS:
            raise ValueError(
                f"lanes = {width!r} is not allowed: the kernel's blocks are "
                f"{list(LANE_WIDTHS)} crossings wide"
            )
    names = list(DEFAULT_VEHICLES) if vehicles is None else list(vehicles)
    by_axles: dict[int, str] = {}
    for name in names:
        by_axles.setdefault(build_vehicle(name).n_axles, name)
    return [
        KernelVariant(lanes, n, name) for n, name in sorted(by_axles.items()) for lanes in widths
    ]


def _compile(variant: KernelVariant) -> float:
    """Run one short crossing batch of ``variant`` on the compiled backend; return its seconds."""
    start = time.perf_counter()
    simulate(
        vehicle=variant.vehicle,
        road="A",
        speed=20.0,
        seeds=range(_BATCH_OF_LANES[variant.lanes]),
        record=(),
        backend="numba",
    )
    return time.perf_counter() - start


def _compile_planner() -> float:
    """Run the v1 envs' compiled sub-interval planner once (:mod:`vbi_env.core.actuation`)."""
    start = time.perf_counter()
    one, zero = np.ones(1), np.zeros(1)
    never = np.array([1 << 40], dtype=np.int64)
    actuation.plan_sub_intervals(
        1, 2, 1e-3, np.ones(1, dtype=bool), zero.copy(), one.copy(), np.zeros(1, np.int64),
        never.copy(), never.copy(), 10.0, 1, int(never[0]), 0.5, 30.0, True, zero,
        zero.copy(), zero.copy(), zero.copy(), zero.copy(), 1e4 * one, zero, zero, zero, 0.1 * one,
        0.1 * one, 5.0 * one, np.zeros((1, 1)), np.zeros((1, 1), np.int64), np.zeros((1, 2)),
        np.zeros((1, 2)),
    )  # fmt: skip
    return time.perf_counter() - start


def warm_up(
    vehicles: Iterable[str] | None = None, jobs: int = 1, lanes: Iterable[int] | None = None
) -> list[tuple[KernelVariant, float]]:
    """Compile (or load) every kernel variant of ``vehicles`` now.

    Runs, for each variant, one short crossing batch of the default bridge on the compiled
    backend. Without numba (the ``[fast]`` extra) it does nothing.

    Parameters
    ----------
    vehicles : iterable of str, optional
        Vehicle preset names (default: :data:`DEFAULT_VEHICLES`).
    jobs : int
        Processes compiling variants side by side (>= 1). With more than one, each variant
        compiles in a worker process and writes numba's cache; this process then loads every
        variant once more, which recompiles any whose cache entry a concurrent writer lost
        (numba updates a function's cache index by read-modify-write).
    lanes : iterable of int, optional
        Only these block widths (:func:`kernel_variants`); default 1 and
        :data:`~vbi_env.core.kernels.LANES`.

    Returns
    -------
    list of (KernelVariant, float)
        Each variant and the seconds its first call took (compilation, or loading from the
        cache; in a worker process where ``jobs > 1``).
    """
    if int(jobs) != jobs or jobs < 1:
        raise ValueError(f"jobs = {jobs!r} is not allowed: must be an integer >= 1")
    variants = kernel_variants(vehicles, lanes)
    if not kernels.AVAILABLE:
        log.info("numba is not installed: nothing to compile")
        return []
    log.info("sub-interval planner ready in %.1f s", _compile_planner())
    if jobs > 1 and len(variants) > 1:
        context = multiprocessing.get_context("spawn")
        with ProcessPoolExecutor(min(int(jobs), len(variants)), mp_context=context) as pool:
            seconds = list(pool.map(_compile, variants))
        for variant, took in zip(variants, seconds, strict=True):
            _log_ready(variant, took)
        for variant in variants:  # loads from the cache (recompiles a variant lost in a race)
            _compile(variant)
        return list(zip(variants, seconds, strict=True))
    done = []
    for variant in variants:
        took = _compile(variant)
        _log_ready(variant, took)
        done.append((variant, took))
    return done


def _log_ready(variant: KernelVariant, seconds: float) -> None:
    log.info(
        "kernel for %d lane(s) x %d axle(s) ready in %.1f s",
        variant.lanes,
        variant.n_axles,
        seconds,
    )
