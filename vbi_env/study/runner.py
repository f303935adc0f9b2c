"""Running a study: chunks of crossings, vector-env rollouts, append-only results, resume.

Every crossing is a ``vbi/Crossing-v0`` episode; a *chunk* (up to ``chunk_size`` profiles of
one cell = convention x level x speed) is ONE rollout of the native vector env
(``gymnasium.make_vec(..., vectorization_mode="vector_entry_point")``, one batched core
simulator, sub-env i seeded with the crossing's seed). The chunks are a fixed function of the
config, so a chunk computes the same numbers bit for bit wherever and whenever it runs
(in-process, resumed, on a Dask worker).

Durability (``out`` given): ``study.json`` (config and hash) is written first; each finished
chunk's rows are appended to ``runs.csv`` in one write, flushed and fsync'ed. A resumed study
drops a truncated last line, keeps every complete row and computes only the chunks with
missing rows (appending only the missing rows). At the end ``runs.csv`` is rewritten in the
canonical order (convention, level, speed, profile as in the config) and ``summary.csv``,
``report.md`` and the figures are written; an interrupted-and-resumed study ends with files
identical to an uninterrupted one.
"""

from __future__ import annotations

import contextlib
import csv
import json
import math
import os
import time
from collections import OrderedDict
from collections.abc import Callable, Iterator, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from vbi_env.config import ConfigError
from vbi_env.study.config import (
    FORMAT_VERSION,
    StudyConfig,
    _canonical_json,
    coerce_config,
    is_close,
    road_class_of,
)

__all__ = [
    "RUN_COLUMNS",
    "SUMMARY_COLUMNS",
    "Chunk",
    "StudyError",
    "StudyResult",
    "blas_threads",
    "compute_chunk",
    "load_study",
    "plan_chunks",
    "replay",
    "run_study",
    "summarise",
]

#: Columns of ``runs.csv`` (one row per crossing; SI units).
RUN_COLUMNS: tuple[str, ...] = (
    "convention",  # road convention
    "level",  # index of the roughness level in the config (0-based)
    "road_class",  # "smooth" or the ISO 8608 class of gd
    "gd",  # G_d(n0) / the paper's S_r (m^3)
    "speed",  # m/s
    "profile",  # profile index j (0-based) in the cell
    "seed",  # the crossing's seed (seed + j): replay with the env or simulate(seeds=[seed])
    "chunk",  # index of the chunk (vector-env rollout) that computed it
    "daf",  # 1 + IM = R_D / R_S at the primary monitored point
    "im",  # daf - 1
    "max_dynamic_deflection",  # R_D (m)
    "max_static_deflection",  # R_S (m)
    "lift_off",  # a tyre force went tensile
    "min_contact_force",  # smallest tyre compression over all axles (N)
    "max_body_acceleration",  # largest |body acceleration| over all axles (m/s^2)
    "status",  # "ok" or "numerical-error"
)
#: Columns of ``summary.csv`` (one row per convention x level x speed).
SUMMARY_COLUMNS: tuple[str, ...] = (
    "convention",
    "level",
    "road_class",
    "gd",
    "speed",
    "n",
    "mean",
    "max",
    "min",
    "std",
    "median",
    "p05",
    "p95",
    "lift_off",
    "failed",
    "paper_mean",
    "paper_max",
    "paper_min",
    "paper_std",
)
_HEADER = ",".join(RUN_COLUMNS) + "\n"
_FLOAT_RUN = {
    "gd",
    "speed",
    "daf",
    "im",
    "max_dynamic_deflection",
    "max_static_deflection",
    "min_contact_force",
    "max_body_acceleration",
}
_INT_RUN = {"level", "profile", "seed", "chunk"}


class StudyError(ConfigError):
    """A study cannot start or continue with the given output folder (exit status 2)."""


# ---------------------------------------------------------------------------------------------
# BLAS threads
# ---------------------------------------------------------------------------------------------


@contextlib.contextmanager
def blas_threads(n: int | None) -> Iterator[None]:
    """Run the block with ``n`` BLAS threads (None or 0: leave the library's setting).

    The study's per-step GEMMs are small: one BLAS thread is as fast as two on an idle
    machine and several times faster on a busy, shared one (threads spin against other jobs).
    Uses threadpoolctl (a dependency of the ``[study]`` extra).
    """
    if not n:
        yield
        return
    from threadpoolctl import threadpool_limits

    with threadpool_limits(limits=int(n), user_api="blas"):
        yield


# ---------------------------------------------------------------------------------------------
# chunks and their rollouts
# ---------------------------------------------------------------------------------------------


@dataclass(frozen=True)
class Chunk:
    """Crossings of one cell computed in one vector-env rollout."""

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
        return (self.convention, self.level, self.speed_index)

    def row_keys(self) -> list[tuple[str, int, int, int]]:
        """(convention, level, speed index, profile) of each crossing."""
        return [(*self.cell, j) for j in self.profiles]


def plan_chunks(config: StudyConfig) -> list[Chunk]:
    """The study's chunks in canonical order (a fixed function of the config): each cell's
    profiles in runs of ``chunk_size`` (default: up to :data:`DEFAULT_CHUNK_SIZE`)."""
    size = config.chunk_size or min(config.profiles, DEFAULT_CHUNK_SIZE)
    seeds = config.seeds
    out: list[Chunk] = []
    for conv, li, gd, si, v in config.cells:
        for start in range(0, config.profiles, size):
            js = tuple(range(start, min(start + size, config.profiles)))
            out.append(Chunk(len(out), conv, li, gd, si, v, js, tuple(seeds[j] for j in js)))
    return out


#: Crossings per rollout when the config does not say: a whole paper level, and where the
#: batched GEMM is already efficient (more only costs memory).
DEFAULT_CHUNK_SIZE = 100

_ENV_CACHE: OrderedDict[tuple[str, int], Any] = OrderedDict()
_ENV_CACHE_SIZE = 8


def _vector_env(env_kwargs: dict[str, Any], n: int):
    """A (cached) native vector env of ``vbi/Crossing-v0`` with autoreset disabled."""
    import gymnasium as gym
    from gymnasium.vector import AutoresetMode

    import vbi_env  # noqa: F401  (registers the ids in a fresh worker)

    key = (_canonical_json(env_kwargs), n)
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


def rollout(env_kwargs: dict[str, Any], seeds: Sequence[int]) -> dict[str, np.ndarray]:
    """Run the crossings ``seeds`` as one vector-env rollout; their final ``info`` values.

    Returns arrays (n,): ``daf``, ``max_dynamic_deflection``, ``max_static_deflection`` (m),
    ``lift_off``, ``min_contact_force`` (N), ``max_body_acceleration`` (m/s^2), ``failed``.
    """
    n = len(seeds)
    env = _vector_env(env_kwargs, n)
    env.reset(seed=[int(s) for s in seeds])
    task = env.unwrapped.task if hasattr(env, "unwrapped") else env.task
    limit = math.ceil(task.crossing_steps / task.steps_per_decision) + 2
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
            done |= new
        if done.all():
            return out
    raise RuntimeError(f"crossings {list(seeds)!r} did not end within {limit} env steps")


def chunk_spec(config: StudyConfig, chunk: Chunk, threads: int | None = 1) -> dict[str, Any]:
    """The plain, picklable description of a chunk that :func:`compute_chunk` runs."""
    return {
        "chunk": chunk.index,
        "env_kwargs": config.env_kwargs(chunk.convention, chunk.gd, chunk.speed),
        "seeds": list(chunk.seeds),
        "threads": threads,
    }


def compute_chunk(spec: dict[str, Any]) -> dict[str, Any]:
    """Run one chunk (in this process or on a Dask worker): ``{"chunk": i, <arrays>}``."""
    with blas_threads(spec.get("threads", 1)):
        res = rollout(spec["env_kwargs"], spec["seeds"])
    return {"chunk": spec["chunk"], **{k: v.tolist() for k, v in res.items()}}


def chunk_rows(chunk: Chunk, result: dict[str, Any]) -> list[dict[str, Any]]:
    """The runs.csv rows of a computed chunk."""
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
    return rows


# ---------------------------------------------------------------------------------------------
# CSV text (deterministic: shortest round-trip float repr)
# ---------------------------------------------------------------------------------------------


def _fmt(value: Any) -> str:
    if isinstance(value, bool | np.bool_):
        return "True" if value else "False"
    if isinstance(value, float | np.floating):
        v = float(value)
        return "" if math.isnan(v) else repr(v)
    return str(value)


def format_rows(rows: Sequence[dict[str, Any]], columns: Sequence[str] = RUN_COLUMNS) -> str:
    return "".join(",".join(_fmt(r[c]) for c in columns) + "\n" for r in rows)


def _parse_run_line(fields: list[str]) -> dict[str, Any]:
    if len(fields) != len(RUN_COLUMNS):
        raise ValueError(f"{len(fields)} fields, expected {len(RUN_COLUMNS)}")
    row: dict[str, Any] = {}
    for name, text in zip(RUN_COLUMNS, fields, strict=True):
        if name in _FLOAT_RUN:
            row[name] = float(text) if text else math.nan
        elif name in _INT_RUN:
            row[name] = int(text)
        elif name == "lift_off":
            if text not in ("True", "False"):
                raise ValueError(f"lift_off = {text!r}")
            row[name] = text == "True"
        else:
            row[name] = text
    return row


def _durable_append(path: Path, text: str) -> None:
    """Append ``text`` in one write, then flush and fsync (a SIGKILL loses nothing written)."""
    data = text.encode()
    fd = os.open(path, os.O_WRONLY | os.O_APPEND | os.O_CREAT, 0o644)
    try:
        view = memoryview(data)
        while view:
            k = os.write(fd, view)
            view = view[k:]
        os.fsync(fd)
    finally:
        os.close(fd)


def _atomic_write(path: Path, text: str) -> None:
    """Write a file atomically (temporary file, fsync, rename)."""
    tmp = path.with_name(f".{path.name}.tmp")
    with open(tmp, "w", encoding="utf-8", newline="") as fh:
        fh.write(text)
        fh.flush()
        os.fsync(fh.fileno())
    os.replace(tmp, path)


# ---------------------------------------------------------------------------------------------
# the output folder
# ---------------------------------------------------------------------------------------------


def _flatten(data: Any, prefix: str = "") -> dict[str, Any]:
    if isinstance(data, dict):
        out: dict[str, Any] = {}
        for k, v in data.items():
            out.update(_flatten(v, f"{prefix}.{k}" if prefix else str(k)))
        return out
    return {prefix: data}


def _differences(a: dict[str, Any], b: dict[str, Any], limit: int = 6) -> str:
    fa, fb = _flatten(a), _flatten(b)
    keys = sorted(k for k in set(fa) | set(fb) if fa.get(k, "(unset)") != fb.get(k, "(unset)"))
    parts = [f"{k}: {fa.get(k, '(unset)')!r} there, {fb.get(k, '(unset)')!r} now" for k in keys]
    more = f" (+{len(parts) - limit} more)" if len(parts) > limit else ""
    return "; ".join(parts[:limit]) + more


class _Store:
    """The output folder of a study: study.json, runs.csv (journal, then sorted), summary."""

    def __init__(self, out: Path, config: StudyConfig):
        self.out = out
        self.config = config
        self.study_json = out / "study.json"
        self.runs_csv = out / "runs.csv"
        self.summary_csv = out / "summary.csv"

    @contextlib.contextmanager
    def locked(self) -> Iterator[None]:
        """Hold ``out/.vbi-study.lock`` (the pid) while the study runs: a second vbi-study on
        the same folder is refused; a lock left by a killed run (dead pid) is taken over."""
        out = self.out
        if out.exists() and not out.is_dir():
            raise StudyError(f"out = {str(out)!r} is not allowed: it exists and is not a folder")
        out.mkdir(parents=True, exist_ok=True)
        path = out / ".vbi-study.lock"
        for _ in range(3):
            try:
                fd = os.open(path, os.O_CREAT | os.O_EXCL | os.O_WRONLY, 0o644)
            except FileExistsError:
                try:
                    pid = int(path.read_text().split()[0])
                except (OSError, ValueError, IndexError):
                    pid = None
                if pid is not None and pid != os.getpid() and _alive(pid):
                    raise StudyError(
                        f"out = {str(out)!r} is not allowed: another vbi-study (pid {pid}) is "
                        f"running there; wait for it (or delete {path.name} if it is stale)"
                    ) from None
                path.unlink(missing_ok=True)
                continue
            with os.fdopen(fd, "w") as fh:
                fh.write(f"{os.getpid()}\n")
            break
        else:  # pragma: no cover - a race with another process
            raise StudyError(f"out = {str(out)!r} is not allowed: cannot lock it")
        try:
            yield
        finally:
            path.unlink(missing_ok=True)

    def meta(self) -> dict[str, Any]:
        from vbi_env import __version__

        return {
            "tool": "vbi-study",
            "vbi_env_version": __version__,
            "format": FORMAT_VERSION,
            "hash": self.config.hash,
            "n_crossings": self.config.n_crossings,
            "columns": list(RUN_COLUMNS),
            "config": self.config.to_dict(),
            "fingerprint": self.config.fingerprint(),
        }

    def check(self, resume: bool) -> dict[tuple, dict[str, Any]]:
        """Refuse a folder with another study's results; return the finished rows to keep
        (``resume``; empty for a new study or a rerun of this one). Writes nothing."""
        out = self.out
        has_meta = self.study_json.exists()
        has_results = self.runs_csv.exists() or self.summary_csv.exists()
        if not has_meta:
            if has_results:
                raise StudyError(
                    f"out = {str(out)!r} is not allowed: it holds runs.csv/summary.csv without "
                    "study.json (not a vbi-study folder, or damaged); choose another --out"
                )
            return {}
        try:
            meta = json.loads(self.study_json.read_text())
            old_hash = meta["hash"]
        except (OSError, ValueError, KeyError, TypeError) as err:
            raise StudyError(
                f"out = {str(out)!r} is not allowed: its study.json is unreadable ({err}); "
                "choose another --out"
            ) from None
        if old_hash != self.config.hash:
            diff = _differences(meta.get("fingerprint", {}), self.config.fingerprint())
            raise StudyError(
                f"out = {str(out)!r} is not allowed: it holds the results of a different study "
                f"(hash {old_hash}, this one {self.config.hash}; {diff}); choose another --out "
                "or rerun with the same config"
            )
        if not resume:
            # the same study again: recomputed from scratch (same seeds, same numbers)
            return {}
        return self._read_finished()

    def _read_finished(self) -> dict[tuple, dict[str, Any]]:
        if not self.runs_csv.exists():
            return {}
        raw = self.runs_csv.read_bytes().decode("utf-8", errors="replace")
        if not raw:
            return {}
        lines = raw.split("\n")
        # a final line without its newline was cut by the interruption: drop it
        complete, tail = lines[:-1], lines[-1]
        if not complete:
            return {}
        if complete[0] + "\n" != _HEADER:
            raise StudyError(
                f"out = {str(self.out)!r} is not allowed: runs.csv has an unexpected header "
                f"{complete[0]!r}; choose another --out"
            )
        plan = {k: c for c in plan_chunks(self.config) for k in c.row_keys()}
        speeds = {float(v): j for j, v in enumerate(self.config.speeds)}
        rows: dict[tuple, dict[str, Any]] = {}
        for n, line in enumerate(complete[1:], start=2):
            if not line:
                continue
            try:
                row = _parse_run_line(next(csv.reader([line])))
                key = (row["convention"], row["level"], speeds[row["speed"]], row["profile"])
                chunk = plan[key]
                if not (
                    is_close(row["gd"], chunk.gd)
                    and row["seed"] == chunk.seeds[0] + (row["profile"] - chunk.profiles[0])
                ):
                    raise ValueError("gd/seed do not match the study")
            except (ValueError, KeyError, StopIteration) as err:
                raise StudyError(
                    f"out = {str(self.out)!r} is not allowed: runs.csv line {n} ({line[:60]!r}) "
                    f"does not belong to this study ({err}); choose another --out"
                ) from None
            rows.setdefault(key, row)
        del tail
        return rows

    def start(self, finished: dict[tuple, dict[str, Any]]) -> None:
        """Create the folder, write study.json and a clean runs.csv (header + finished rows)."""
        self.out.mkdir(parents=True, exist_ok=True)
        _atomic_write(self.study_json, json.dumps(self.meta(), indent=2, allow_nan=True) + "\n")
        ordered = sorted(finished.values(), key=_order_key(self.config))
        _atomic_write(self.runs_csv, _HEADER + format_rows(ordered))

    def append(self, rows: Sequence[dict[str, Any]]) -> None:
        _durable_append(self.runs_csv, format_rows(rows))

    def finish(self, rows: Sequence[dict[str, Any]], summary_text: str) -> None:
        _atomic_write(self.runs_csv, _HEADER + format_rows(rows))
        _atomic_write(self.summary_csv, summary_text)


def _alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:
        return True
    return True


def _order_key(config: StudyConfig) -> Callable[[dict[str, Any]], tuple]:
    conv = {c: i for i, c in enumerate(config.conventions)}
    speeds = {float(v): j for j, v in enumerate(config.speeds)}
    return lambda r: (conv[r["convention"]], r["level"], speeds[r["speed"]], r["profile"])


# ---------------------------------------------------------------------------------------------
# summary
# ---------------------------------------------------------------------------------------------


def _paper_rows(config: StudyConfig) -> list[dict[str, Any]]:
    if not config.paper_reference:
        return []
    from vbi_env.study_data import reference_table

    table = reference_table("paper_table3")
    return [
        {k: (None if _isnan(v) else float(v)) for k, v in rec.items() if k != "road"}
        for rec in table.to_dict("records")
    ]


def _isnan(v: Any) -> bool:
    return isinstance(v, float) and math.isnan(v)


def summarise(config: StudyConfig, rows: Sequence[dict[str, Any]]) -> list[dict[str, Any]]:
    """One summary row per cell (convention, level, speed): statistics of 1+IM over the
    crossings that ended normally (mean and std, ddof = 1, from exactly rounded sums) beside
    the paper's Table 3 where it has the same S_r at 10 m/s (``paper_*``; NaN elsewhere)."""
    order = _order_key(config)
    paper = _paper_rows(config)
    groups: dict[tuple, list[dict[str, Any]]] = {}
    for r in sorted(rows, key=order):
        groups.setdefault((r["convention"], r["level"], r["speed"]), []).append(r)
    out = []
    for conv, li, gd, _, v in config.cells:
        g = groups.get((conv, li, float(v)), [])
        ok = np.array([r["daf"] for r in g if r["status"] == "ok"], dtype=float)
        n = len(ok)
        mean = math.fsum(ok) / n if n else math.nan  # exactly rounded sum: min <= mean <= max
        rec: dict[str, Any] = {
            "convention": conv,
            "level": li,
            "road_class": road_class_of(gd),
            "gd": float(gd),
            "speed": float(v),
            "n": n,
            "mean": mean,
            "max": float(np.max(ok)) if n else math.nan,
            "min": float(np.min(ok)) if n else math.nan,
            "std": math.sqrt(math.fsum((ok - mean) ** 2) / (n - 1)) if n > 1 else math.nan,
            "median": float(np.median(ok)) if n else math.nan,
            "p05": float(np.percentile(ok, 5)) if n else math.nan,
            "p95": float(np.percentile(ok, 95)) if n else math.nan,
            "lift_off": sum(bool(r["lift_off"]) for r in g),
            "failed": sum(r["status"] != "ok" for r in g),
        }
        ref = next(
            (p for p in paper if is_close(p["sr_1e6"] * 1e-6, gd) and is_close(float(v), 10.0)),
            None,
        )
        for key in ("mean", "max", "min", "std"):
            val = None if ref is None else ref.get(key)
            rec[f"paper_{key}"] = math.nan if val is None else float(val)
        out.append(rec)
    return out


# ---------------------------------------------------------------------------------------------
# results
# ---------------------------------------------------------------------------------------------


@dataclass
class StudyResult:
    """The outcome of :func:`run_study`: ``runs`` (one row per crossing) and ``summary`` (one
    row per convention x level x speed) as pandas DataFrames (columns :data:`RUN_COLUMNS`,
    :data:`SUMMARY_COLUMNS`), the config, the output folder (or None) and bookkeeping."""

    config: StudyConfig
    runs: Any
    summary: Any
    out: Path | None = None
    computed: int = 0  # crossings computed by this call
    reused: int = 0  # finished crossings found in ``out`` (resume)
    elapsed: float = 0.0  # wall time of this call (s)
    files: list[Path] = field(default_factory=list)

    def table(self) -> str:
        """The compact summary table (one line per convention x level x speed)."""
        from vbi_env.study.report import summary_table

        return summary_table(self)

    def replay(self, index: int, exact: bool = True) -> dict[str, Any]:
        """Recompute crossing ``runs.iloc[index]`` (see :func:`replay`)."""
        return replay(self.config, self.runs.iloc[index].to_dict(), exact=exact)


def _frames(config: StudyConfig, rows: Sequence[dict[str, Any]], summary: list[dict]):
    import pandas as pd

    runs = pd.DataFrame(list(rows), columns=list(RUN_COLUMNS))
    summ = pd.DataFrame(summary, columns=list(SUMMARY_COLUMNS))
    return runs, summ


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

    ``config``: a :class:`StudyConfig`, a preset name (``"paper-table3"``), a ``.toml`` path or
    a ``{"study": ..., "env": ...}`` dict; None: ``"paper-table3"`` (or, with ``resume``, the
    config stored in ``out``). ``out``: folder for study.json, runs.csv, summary.csv, figures
    and report.md (None: nothing is written). ``resume``: continue the study in ``out``
    (refused if ``out`` holds a different study). ``workers``: run the chunks on a local Dask
    cluster of that many single-threaded worker processes; ``scheduler``: on an existing Dask
    cluster (address). ``progress``: a tqdm bar (shown on a terminal). ``figures``: write the
    PNG figures (report.md is always written with ``out``). ``threads``: BLAS threads per
    process during rollouts (1 by default, see :func:`blas_threads`; None: the library's).

    Raises :class:`~vbi_env.config.ConfigError` (or :class:`StudyError`) on bad input before
    anything is written. Returns a :class:`StudyResult`.
    """
    t0 = time.perf_counter()
    if workers is not None and scheduler is not None:
        raise ConfigError(
            f"workers = {workers!r} and scheduler = {scheduler!r} are not allowed together: "
            "give one (a local cluster of N workers, or the address of an existing one)"
        )
    if workers is not None and (
        isinstance(workers, bool) or not isinstance(workers, int) or workers < 1
    ):
        raise ConfigError(f"workers = {workers!r} is not allowed: must be an integer >= 1")
    out_path = None if out is None else Path(out)
    if config is None and resume and out_path is not None and (out_path / "study.json").exists():
        config = stored_config(out_path)
    cfg = coerce_config(config)
    store = None if out_path is None else _Store(out_path, cfg)
    with contextlib.nullcontext() if store is None else store.locked():
        result = _run(cfg, store, resume, workers, scheduler, progress, figures, threads)
    result.elapsed = time.perf_counter() - t0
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

    def accept(result: dict[str, Any]) -> int:
        """Keep a computed chunk's missing rows (appended durably to runs.csv first)."""
        chunk = by_index[result["chunk"]]
        pairs = zip(chunk.row_keys(), chunk_rows(chunk, result), strict=True)
        new = {k: r for k, r in pairs if k not in rows}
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
            from vbi_env.study.distributed import run_chunks

            run_chunks(specs, lambda res: bar.update(accept(res)), workers, scheduler)
    finally:
        bar.close()
    ordered = sorted(rows.values(), key=_order_key(cfg))
    summary = summarise(cfg, ordered)
    runs_df, summary_df = _frames(cfg, ordered, summary)
    result = StudyResult(
        config=cfg,
        runs=runs_df,
        summary=summary_df,
        out=None if store is None else store.out,
        computed=pending,
        reused=len(finished),
    )
    if store is not None:
        store.finish(ordered, _summary_text(summary))
        result.files = [store.study_json, store.runs_csv, store.summary_csv]
        from vbi_env.study.report import write_report

        if figures:
            from vbi_env.study.figures import make_figures

            result.files += make_figures(result, store.out)
        result.files.append(write_report(result, store.out))
    return result


def _summary_text(summary: list[dict[str, Any]]) -> str:
    return ",".join(SUMMARY_COLUMNS) + "\n" + format_rows(summary, SUMMARY_COLUMNS)


class _NoBar:
    def update(self, n: int) -> None:
        pass

    def close(self) -> None:
        pass


def _progress_bar(total: int, config: StudyConfig, progress: bool):
    if not progress or total == 0:
        return _NoBar()
    from tqdm.auto import tqdm

    # disable=None: shown on a terminal, silent when stderr is not a TTY (logs, CI)
    return tqdm(total=total, unit="crossing", desc=config.name, disable=None, leave=False)


# ---------------------------------------------------------------------------------------------
# reading back, replay
# ---------------------------------------------------------------------------------------------


def stored_config(out: str | os.PathLike) -> StudyConfig:
    """The StudyConfig recorded in ``out/study.json``."""
    path = Path(out) / "study.json"
    try:
        meta = json.loads(path.read_text())
        return StudyConfig.from_dict(meta["config"], path=str(path))
    except (OSError, ValueError, KeyError, TypeError) as err:
        if isinstance(err, ConfigError):
            raise
        raise StudyError(f"out = {str(out)!r}: cannot read {path.name} ({err})") from None


def load_study(out: str | os.PathLike) -> StudyResult:
    """A finished (or partial) study read back from its folder: runs as stored, summary
    recomputed from them."""
    out_path = Path(out)
    cfg = stored_config(out_path)
    store = _Store(out_path, cfg)
    rows = sorted(store._read_finished().values(), key=_order_key(cfg))
    runs, summ = _frames(cfg, rows, summarise(cfg, rows))
    return StudyResult(config=cfg, runs=runs, summary=summ, out=out_path, reused=len(rows))


def replay(config: Any, row: dict[str, Any], exact: bool = True) -> dict[str, Any]:
    """Recompute one crossing of a study from its runs.csv row.

    ``exact=True`` reruns the row's whole chunk (the same vector-env batch), which reproduces
    every number bit for bit; ``exact=False`` runs the crossing alone through
    ``vbi_env.simulate(seeds=[seed])`` (equal to rounding, ~1e-15: the batched GEMM's
    summation order depends on the batch size). Returns the final values as a dict.
    """
    cfg = coerce_config(config)
    conv, gd, speed = str(row["convention"]), float(row["gd"]), float(row["speed"])
    if exact:
        chunk = plan_chunks(cfg)[int(row["chunk"])]
        if (chunk.convention, chunk.speed) != (conv, speed) or not is_close(chunk.gd, gd):
            raise ValueError(f"row = {row!r} is not allowed: it is not in chunk {chunk.index}")
        res = compute_chunk(chunk_spec(cfg, chunk))
        i = chunk.seeds.index(int(row["seed"]))
        return {k: v for k, v in chunk_rows(chunk, res)[i].items()}
    import vbi_env

    sim = vbi_env.simulate(**cfg.core_kwargs(conv, gd, speed), seeds=[int(row["seed"])], record=())
    return {
        "daf": float(sim.daf[0]),
        "max_dynamic_deflection": float(sim.max_dynamic_deflection[0, 0]),
        "max_static_deflection": float(sim.max_static_deflection[0, 0]),
        "lift_off": bool(sim.lift_off[0]),
    }
