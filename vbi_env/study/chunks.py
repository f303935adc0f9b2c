"""The unit of work of a study: a chunk of crossings, planned from the config and computed.

Every crossing is a ``vbi/Crossing-v0`` episode; a *chunk* (up to ``chunk_size`` profiles of
one cell = convention x level x speed) is ONE rollout of the native vector env
(``gymnasium.make_vec(..., vectorization_mode="vector_entry_point")``, one batched core
simulator, sub-env i seeded with the crossing's seed). The chunks are a fixed function of the
config (:func:`plan_chunks`), so a chunk computes the same numbers wherever and whenever it
runs (in-process, resumed, on a Dask worker, replayed): bit for bit under the same BLAS thread
count at model build, else to :data:`~vbi_env.core.simulate.REPRODUCIBILITY_RTOL` (the
model's eigenproblem depends on it; docs/study.md). :func:`compute_chunk` takes a plain,
picklable description (:func:`chunk_spec`) and returns plain lists.
"""

from __future__ import annotations

import contextlib
import math
from collections import OrderedDict
from collections.abc import Iterator, Sequence
from dataclasses import dataclass
from typing import Any

import gymnasium as gym
import numpy as np
from gymnasium.vector import AutoresetMode

import vbi_env  # noqa: F401  (registers the env ids, in a fresh Dask worker too)
from vbi_env.config.canonical import canonical_json
from vbi_env.core import simulate
from vbi_env.core.simulate import blas_limit
from vbi_env.study.config import StudyConfig, coerce_config
from vbi_env.study.sections import Pair
from vbi_env.study.values import is_close, road_class_of

__all__ = [
    "DEFAULT_CHUNK_SIZE",
    "Chunk",
    "blas_threads",
    "chunk_rows",
    "chunk_spec",
    "clear_env_cache",
    "compute_chunk",
    "plan_chunks",
    "replay",
    "rollout",
    "simulated",
]

#: Crossings per rollout when the config does not say: a whole paper level, and where the
#: batched GEMM is already efficient (more only costs memory).
DEFAULT_CHUNK_SIZE = 100

_ENV_CACHE: OrderedDict[tuple[str, int], Any] = OrderedDict()
_ENV_CACHE_SIZE = 8


@contextlib.contextmanager
def blas_threads(n: int | None) -> Iterator[None]:
    """Run the block with ``n`` BLAS threads.

    The study's per-step GEMMs are small: one BLAS thread is as fast as two on an idle
    machine and several times faster on a busy, shared one (threads spin against other jobs).
    Through :func:`vbi_env.core.simulate.blas_limit` (threadpoolctl, a core dependency).

    Parameters
    ----------
    n : int or None
        BLAS threads inside the block; None or 0 leaves the library's setting.
    """
    with blas_limit(int(n) if n else None):
        yield


@dataclass(frozen=True)
class Chunk:
    """Crossings of one cell (convention x level x speed) computed in one vector-env rollout.

    Attributes
    ----------
    index : int
        Position of the chunk in :func:`plan_chunks` (canonical order).
    convention : str
        Road convention.
    level : int
        Index of the roughness level in the config.
    gd : float
        Roughness G_d(n0), the paper's S_r (m^3).
    speed_index : int
        Index of the speed in the config.
    speed : float
        Vehicle speed (m/s).
    profiles : tuple of int
        Profile indices j of the crossings.
    seeds : tuple of int
        The crossings' seeds.
    """

    index: int
    convention: str
    level: int
    gd: float
    speed_index: int
    speed: float
    profiles: tuple[int, ...]
    seeds: tuple[int, ...]

    @property
    def cell(self) -> tuple[str, int, int]:
        """(convention, level, speed index) of the chunk's cell."""
        return (self.convention, self.level, self.speed_index)

    def row_keys(self) -> list[tuple[str, int, int, int]]:
        """(convention, level, speed index, profile) of each crossing."""
        return [(*self.cell, j) for j in self.profiles]


def plan_chunks(config: StudyConfig) -> list[Chunk]:
    """Plan the study's chunks in canonical order, a fixed function of the config.

    Parameters
    ----------
    config : StudyConfig
        The study.

    Returns
    -------
    list of Chunk
        Each cell's profiles in runs of ``chunk_size`` (default: up to
        :data:`DEFAULT_CHUNK_SIZE`), cells in the config's order.
    """
    size = config.chunk_size or min(config.profiles, DEFAULT_CHUNK_SIZE)
    seeds = config.seeds
    out: list[Chunk] = []
    for conv, li, gd, si, v in config.cells:
        for start in range(0, config.profiles, size):
            js = tuple(range(start, min(start + size, config.profiles)))
            out.append(Chunk(len(out), conv, li, gd, si, v, js, tuple(seeds[j] for j in js)))
    return out


def _vector_env(env_kwargs: dict[str, Any], n: int):
    """Return a (cached) native vector env of ``vbi/Crossing-v0`` with autoreset disabled."""
    key = (canonical_json(env_kwargs, non_finite="literal"), n)
    env = _ENV_CACHE.get(key)
    if env is None:
        env = gym.make_vec(
            "vbi/Crossing-v0",
            num_envs=n,
            vectorization_mode="vector_entry_point",
            autoreset_mode=AutoresetMode.DISABLED,
            **env_kwargs,
        )
        _ENV_CACHE[key] = env
        while len(_ENV_CACHE) > _ENV_CACHE_SIZE:
            _ENV_CACHE.popitem(last=False)[1].close()
    else:
        _ENV_CACHE.move_to_end(key)
    return env


def clear_env_cache() -> None:
    """Close and forget the cached vector envs (the next chunk builds its env again)."""
    while _ENV_CACHE:
        _ENV_CACHE.popitem(last=False)[1].close()


def rollout(env_kwargs: dict[str, Any], seeds: Sequence[int]) -> dict[str, np.ndarray]:
    """Run the crossings ``seeds`` as one vector-env rollout; their final ``info`` values.

    Parameters
    ----------
    env_kwargs : dict
        Keyword arguments of ``vbi/Crossing-v0``.
    seeds : sequence of int
        One seed per crossing (sub-env i is reset with ``seeds[i]``).

    Returns
    -------
    dict of str to numpy.ndarray
        Arrays (n,): ``daf`` (-), ``max_dynamic_deflection`` and ``max_static_deflection``
        (m), ``lift_off``, ``min_contact_force`` (N), ``max_body_acceleration`` (m/s^2),
        ``failed`` (the crossing was truncated by a numerical error); arrays (n, n_mon) of
        every monitored point: ``dynamic_deflection``, ``static_deflection`` (m),
        ``dynamic_moment``, ``static_moment`` (N m), R_D and R_S of each response (read from
        the simulator's running extremes when the crossing ends; the numpy backend tracks
        the moments too).
    """
    n = len(seeds)
    env = _vector_env(env_kwargs, n)
    task = env.unwrapped.task
    n_mon = task.model.n_monitor
    env.reset(seed=[int(s) for s in seeds])
    limit = env.unwrapped.decisions_per_episode + 2
    actions = np.zeros(n, dtype=np.int64)
    done = np.zeros(n, dtype=bool)
    out = {
        "daf": np.full(n, np.nan),
        "max_dynamic_deflection": np.full(n, np.nan),
        "max_static_deflection": np.full(n, np.nan),
        "lift_off": np.zeros(n, dtype=bool),
        "min_contact_force": np.full(n, np.nan),
        "max_body_acceleration": np.full(n, np.nan),
        "failed": np.zeros(n, dtype=bool),
        **{name: np.full((n, n_mon), np.nan) for name in _EXTREMES},
    }
    for _ in range(limit):
        _, _, terminated, truncated, info = env.step(actions)
        new = (terminated | truncated) & ~done
        if new.any():
            for key in ("daf", "max_dynamic_deflection", "max_static_deflection", "lift_off"):
                out[key][new] = info[key][new]
            out["min_contact_force"][new] = info["min_contact_force"][new].min(axis=1)
            out["max_body_acceleration"][new] = info["max_body_acceleration"][new].max(axis=1)
            out["failed"][new] = truncated[new]
            running = task.sim.running
            for name in _EXTREMES:
                out[name][new] = getattr(running, name)[new]
            done |= new
        if done.all():
            return out
    raise RuntimeError(f"crossings {list(seeds)!r} did not end within {limit} env steps")


#: Running extremes of every monitored point kept per crossing (RunningMaxima fields).
_EXTREMES = ("dynamic_deflection", "static_deflection", "dynamic_moment", "static_moment")


def simulated(kwargs: dict[str, Any], seeds: Sequence[int]) -> dict[str, np.ndarray]:
    """Run the crossings ``seeds`` in one :func:`vbi_env.simulate` call (a traffic study's).

    Parameters
    ----------
    kwargs : dict
        Keyword arguments of ``simulate`` (``traffic``, ``road``, ``monitor``, solver keys),
        without ``seeds``.
    seeds : sequence of int
        One road seed per crossing.

    Returns
    -------
    dict of str to numpy.ndarray
        The arrays of :func:`rollout`, from the :class:`~vbi_env.core.CrossingResult`;
        ``max_body_acceleration`` is nan (``simulate`` keeps no running maximum of it) and
        ``failed`` False (a non-finite state stops the call).
    """
    r = simulate(**kwargs, seeds=[int(s) for s in seeds], record=(), blas_threads=None)
    n = len(r)
    return {
        "daf": r.daf,
        "max_dynamic_deflection": r.max_dynamic_deflection[:, 0],
        "max_static_deflection": r.max_static_deflection[:, 0],
        "lift_off": r.lift_off,
        "min_contact_force": r.min_contact_force.min(axis=1),
        "max_body_acceleration": np.full(n, np.nan),
        "failed": np.zeros(n, dtype=bool),
        "dynamic_deflection": r.max_dynamic_deflection,
        "static_deflection": r.max_static_deflection,
        "dynamic_moment": r.max_dynamic_moment,
        "static_moment": r.max_static_moment,
    }


def chunk_spec(config: StudyConfig, chunk: Chunk, threads: int | None = 1) -> dict[str, Any]:
    """Describe a chunk plainly (picklable) for :func:`compute_chunk`.

    Parameters
    ----------
    config : StudyConfig
        The study.
    chunk : Chunk
        One of ``plan_chunks(config)``.
    threads : int or None
        BLAS threads during the rollout (see :func:`blas_threads`).

    Returns
    -------
    dict
        ``chunk`` (index), ``env_kwargs`` (a traffic study: ``simulate``, the keywords of
        :func:`vbi_env.simulate`), ``seeds``, ``threads``.
    """
    cell = (chunk.convention, chunk.gd, chunk.speed)
    kwargs = config.core_kwargs(*cell) if config.traffic else config.env_kwargs(*cell)
    return {
        "chunk": chunk.index,
        "simulate" if config.traffic else "env_kwargs": kwargs,
        "seeds": list(chunk.seeds),
        "threads": threads,
    }


def compute_chunk(spec: dict[str, Any]) -> dict[str, Any]:
    """Run one chunk, in this process or on a Dask worker.

    Parameters
    ----------
    spec : dict
        A :func:`chunk_spec`.

    Returns
    -------
    dict
        ``{"chunk": index, <name>: list}`` with the lists of :func:`rollout`.
    """
    with blas_threads(spec.get("threads", 1)):
        if "simulate" in spec:
            res = simulated(spec["simulate"], spec["seeds"])
        else:
            res = rollout(spec["env_kwargs"], spec["seeds"])
    return {"chunk": spec["chunk"], **{k: v.tolist() for k, v in res.items()}}


def chunk_rows(
    chunk: Chunk, result: dict[str, Any], pairs: Sequence[Pair] = ()
) -> list[dict[str, Any]]:
    """Build the runs.csv rows of a computed chunk.

    Parameters
    ----------
    chunk : Chunk
        The chunk.
    result : dict
        Its :func:`compute_chunk` result.
    pairs : sequence of Pair
        The study's responses at its sections (``StudyConfig.pairs``): each adds its 1+IM,
        R_D and R_S columns (:attr:`Pair.columns`), except the primary deflection (the row's
        own ``daf``).

    Returns
    -------
    list of dict
        One row per crossing, keyed by the columns of ``runs.csv`` (SI units).
    """
    rows = []
    label = road_class_of(chunk.gd)
    for i, (j, s) in enumerate(zip(chunk.profiles, chunk.seeds, strict=True)):
        daf = float(result["daf"][i])
        rows.append(
            {
                "convention": chunk.convention,
                "level": chunk.level,
                "road_class": label,
                "gd": float(chunk.gd),
                "speed": float(chunk.speed),
                "profile": j,
                "seed": s,
                "chunk": chunk.index,
                "daf": daf,
                "im": daf - 1.0,
                "max_dynamic_deflection": float(result["max_dynamic_deflection"][i]),
                "max_static_deflection": float(result["max_static_deflection"][i]),
                "lift_off": bool(result["lift_off"][i]),
                "min_contact_force": float(result["min_contact_force"][i]),
                "max_body_acceleration": float(result["max_body_acceleration"][i]),
                "status": "numerical-error" if result["failed"][i] else "ok",
            }
        )
        for p in pairs:
            if p.primary:
                continue
            kind = "deflection" if p.response == "deflection" else "moment"
            dyn = float(result[f"dynamic_{kind}"][i][p.monitor])
            st = float(result[f"static_{kind}"][i][p.monitor])
            rows[-1].update(
                dict(zip(p.columns, (dyn / st if st > 0 else math.nan, dyn, st), strict=True))
            )
    return rows


def replay(config: Any, row: dict[str, Any], exact: bool = True) -> dict[str, Any]:
    """Recompute one crossing of a study from its runs.csv row.

    Parameters
    ----------
    config : StudyConfig, str, path or dict
        The study (anything :func:`~vbi_env.study.config.coerce_config` accepts).
    row : dict
        A row of ``runs.csv`` (its convention, gd, speed, seed and chunk are used).
    exact : bool
        True reruns the row's whole chunk (the same vector-env batch), which reproduces every
        number bit for bit; False runs the crossing alone through
        ``vbi_env.simulate(seeds=[seed])`` (equal to rounding, ~1e-15: the batched GEMM's
        summation order depends on the batch size).

    Returns
    -------
    dict
        The crossing's final values: the whole row (``exact``), or ``daf``,
        ``max_dynamic_deflection`` and ``max_static_deflection`` (m) and ``lift_off``.
    """
    cfg = coerce_config(config)
    conv, gd, speed = str(row["convention"]), float(row["gd"]), float(row["speed"])
    if exact:
        chunk = plan_chunks(cfg)[int(row["chunk"])]
        if (chunk.convention, chunk.speed) != (conv, speed) or not is_close(chunk.gd, gd):
            raise ValueError(f"row = {row!r} is not allowed: it is not in chunk {chunk.index}")
        res = compute_chunk(chunk_spec(cfg, chunk))
        i = chunk.seeds.index(int(row["seed"]))
        return {k: v for k, v in chunk_rows(chunk, res, cfg.pairs)[i].items()}
    sim = simulate(**cfg.core_kwargs(conv, gd, speed), seeds=[int(row["seed"])], record=())
    return {
        "daf": float(sim.daf[0]),
        "max_dynamic_deflection": float(sim.max_dynamic_deflection[0, 0]),
        "max_static_deflection": float(sim.max_static_deflection[0, 0]),
        "lift_off": bool(sim.lift_off[0]),
    }
