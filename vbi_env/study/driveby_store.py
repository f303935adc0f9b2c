"""The files of a drive-by data set: one NPZ file per chunk, written so that nothing is lost.

Layout of the output folder (docs/study.md, "Drive-by data set")::

    driveby.json           the config, its hash and fingerprint, the scenarios, the chunk list
    chunks/chunk-00000.npz one file per chunk (:data:`~vbi_env.study.driveby_chunks.SCHEMA`)
    labels.csv             one row per crossing (its chunk file and row, labels, f1)
    scenarios.csv          one row per damage scenario with its FE natural frequencies
    baseline.csv           the baseline frequency estimates (vbi_env.study.driveby_analysis)

``driveby.json`` is written first; each chunk file is written whole to a temporary name,
fsync'ed and renamed (:func:`write_npz`), so a file that exists is complete and an interrupted
run loses only the chunks it was computing. A resumed run keeps every chunk file that loads,
belongs to this data set (its ``meta`` holds the data set's hash, the chunk's index and seeds)
and holds every key of the schema; it recomputes the others. A folder that holds another data
set or an impact-factor study is refused. The CSV files are rewritten at the end, atomically.
"""

from __future__ import annotations

import contextlib
import json
import os
import zipfile
from collections.abc import Iterator, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from vbi_env import __version__
from vbi_env.study.driveby_chunks import SCHEMA, DrivebyChunk, plan_driveby_chunks
from vbi_env.study.driveby_config import DRIVEBY_FORMAT, DrivebyConfig
from vbi_env.study.store import (
    StudyError,
    atomic_write,
    folder_lock,
    format_rows,
    read_manifest,
)

__all__ = [
    "CHUNK_DIR",
    "LABEL_COLUMNS",
    "MANIFEST",
    "DrivebyData",
    "DrivebyStore",
    "check_schema",
    "load_chunk",
    "load_driveby",
    "stored_driveby_config",
    "write_npz",
]

MANIFEST = "driveby.json"
CHUNK_DIR = "chunks"
#: Columns of ``labels.csv`` (one row per crossing; f1 in Hz, gd in m^3, speed in m/s).
LABEL_COLUMNS: tuple[str, ...] = (
    "file",
    "row",
    "seed",
    "scenario",
    "severity",
    "damage_fraction",
    "damage_position",
    "damage_length",
    "mass_change",
    "vehicle",
    "road_class",
    "gd",
    "speed",
    "daf",
    "f1",
)
_BY_NAME = {f.name: f for f in SCHEMA}
_DTYPE_KIND = {"float64": "f", "int64": "i", "str": "U"}


def write_npz(path: Path, arrays: dict[str, np.ndarray]) -> None:
    """Write an NPZ file atomically (temporary file, fsync, rename).

    Parameters
    ----------
    path : pathlib.Path
        The file (replaced as a whole, never seen half-written).
    arrays : dict
        Its arrays by key (no object arrays: it loads with ``allow_pickle=False``).
    """
    tmp = path.with_name(f".{path.name}.tmp")
    with open(tmp, "wb") as fh:
        np.savez(fh, **arrays)
        fh.flush()
        os.fsync(fh.fileno())
    os.replace(tmp, path)


def check_schema(arrays: dict[str, Any], where: str = "chunk") -> None:
    """Check that a chunk's arrays are those of the schema: every key, its dtype and shape.

    Parameters
    ----------
    arrays : dict
        A chunk's arrays (as loaded, ``meta`` included).
    where : str
        Name of the chunk, for the message.

    Raises
    ------
    ValueError
        A missing or extra key, a dtype or a shape that is not the schema's.
    """
    missing = sorted(set(_BY_NAME) - set(arrays))
    extra = sorted(set(arrays) - set(_BY_NAME))
    if missing or extra:
        raise ValueError(f"{where}: keys missing {missing}, unexpected {extra}")
    dims: dict[str, int] = {}
    for name, f in _BY_NAME.items():
        a = np.asarray(arrays[name])
        if a.dtype.kind != _DTYPE_KIND[f.dtype] or (f.dtype != "str" and a.dtype.itemsize != 8):
            raise ValueError(f"{where}: {name} has dtype {a.dtype}, the schema's is {f.dtype}")
        if a.ndim != len(f.shape):
            raise ValueError(f"{where}: {name} has shape {a.shape}, the schema's is {f.shape}")
        for dim, size in zip(f.shape, a.shape, strict=True):
            if dims.setdefault(dim, size) != size:
                raise ValueError(f"{where}: {name} has {dim} = {size}, another key {dims[dim]}")


def load_chunk(path: str | os.PathLike) -> dict[str, Any]:
    """Read one chunk file into memory, checked against the schema.

    Parameters
    ----------
    path : str or path
        A ``chunk-*.npz`` file of a data set.

    Returns
    -------
    dict
        Every key of :data:`~vbi_env.study.driveby_chunks.SCHEMA` (numpy arrays; ``meta``
        parsed from its JSON into a dict).

    Raises
    ------
    ValueError
        The file does not hold a chunk of the documented schema (OSError if unreadable).
    """
    with np.load(path, allow_pickle=False) as npz:
        arrays: dict[str, Any] = {k: npz[k] for k in npz.files}
    check_schema(arrays, str(path))
    arrays["meta"] = json.loads(str(arrays["meta"]))
    return arrays


class DrivebyStore:
    """The output folder of a drive-by data set.

    Parameters
    ----------
    out : pathlib.Path
        The folder.
    config : DrivebyConfig
        The data set it holds.
    """

    def __init__(self, out: Path, config: DrivebyConfig):
        self.out = out
        self.config = config
        self.manifest = out / MANIFEST
        self.chunk_dir = out / CHUNK_DIR
        self.chunks = plan_driveby_chunks(config)

    @contextlib.contextmanager
    def locked(self) -> Iterator[None]:
        """Hold the folder's lock while the data set runs (a second run is refused)."""
        with folder_lock(self.out):
            yield

    def path(self, chunk: DrivebyChunk) -> Path:
        """Return the chunk's file."""
        return self.chunk_dir / chunk.file_name

    def meta(self) -> dict[str, Any]:
        """Contents of driveby.json: tool, version, format, hash, config, scenarios, chunks."""
        cfg = self.config
        return {
            "tool": "vbi-study",
            "kind": "driveby",
            "vbi_env_version": __version__,
            "format": DRIVEBY_FORMAT,
            "hash": cfg.hash,
            "n_crossings": cfg.n_crossings,
            "sampling_rate": cfg.sampling_rate,
            "config": cfg.to_dict(),
            "fingerprint": cfg.fingerprint(),
            "chunks": [
                {
                    "index": c.index,
                    "file": f"{CHUNK_DIR}/{c.file_name}",
                    "scenario": c.cell.scenario.index,
                    "vehicle": c.cell.vehicle,
                    "gd": c.cell.gd,
                    "speed": c.cell.speed,
                    "seeds": list(c.seeds),
                }
                for c in self.chunks
            ],
        }

    def chunk_meta(self, chunk: DrivebyChunk) -> dict[str, Any]:
        """Return the ``meta`` entry of a chunk file."""
        return {
            "format": DRIVEBY_FORMAT,
            "hash": self.config.hash,
            "name": self.config.name,
            "chunk": chunk.index,
            "seeds": list(chunk.seeds),
            "units": {f.name: f.unit for f in SCHEMA},
        }

    def check(self, resume: bool) -> set[int]:
        """Refuse a folder holding something else; the chunks already written (with resume).

        Writes nothing.

        Parameters
        ----------
        resume : bool
            Keep the valid chunk files found in the folder.

        Returns
        -------
        set of int
            Indices of the chunks whose files are complete and belong to this data set
            (empty without ``resume``: everything is computed again).

        Raises
        ------
        StudyError
            The folder holds an impact-factor study, another data set, or an unreadable
            driveby.json.
        """
        out = self.out
        if (out / "study.json").exists():
            raise StudyError(
                f"out = {str(out)!r} is not allowed: it holds an impact-factor study "
                "(study.json); choose another --out for the drive-by data set"
            )
        if not self.manifest.exists():
            return set()
        old_hash = read_manifest(self.manifest, out)["hash"]
        if old_hash != self.config.hash:
            raise StudyError(
                f"out = {str(out)!r} is not allowed: it holds a different drive-by data set "
                f"(hash {old_hash}, this one {self.config.hash}); choose another --out or "
                "rerun with the same config"
            )
        if not resume:
            return set()
        return {c.index for c in self.chunks if self.valid(c)}

    def valid(self, chunk: DrivebyChunk) -> bool:
        """Tell whether the chunk's file is complete and belongs to this data set.

        Complete: it opens, holds every key of the schema and its ``meta`` names this data
        set's hash, the chunk's index and its seeds (a file is only ever renamed into place
        whole, :func:`write_npz`).
        """
        path = self.path(chunk)
        if not path.exists():
            return False
        try:
            with np.load(path, allow_pickle=False) as npz:
                if set(npz.files) != set(_BY_NAME):
                    return False
                meta = json.loads(str(npz["meta"]))
        except (OSError, ValueError, KeyError, EOFError, zipfile.BadZipFile):
            return False
        return (
            meta.get("hash") == self.config.hash
            and meta.get("chunk") == chunk.index
            and meta.get("seeds") == list(chunk.seeds)
        )

    def start(self) -> None:
        """Create the folders and write driveby.json."""
        self.chunk_dir.mkdir(parents=True, exist_ok=True)
        atomic_write(self.manifest, json.dumps(self.meta(), indent=2, allow_nan=True) + "\n")

    def write_chunk(self, chunk: DrivebyChunk, arrays: dict[str, np.ndarray]) -> Path:
        """Write a computed chunk's file (its arrays and ``meta``), atomically."""
        data = dict(arrays)
        data["meta"] = np.array(json.dumps(self.chunk_meta(chunk), sort_keys=True))
        check_schema(data, chunk.file_name)
        path = self.path(chunk)
        write_npz(path, data)
        return path

    def finish(
        self,
        labels: Sequence[dict[str, Any]],
        scenarios: Sequence[dict[str, Any]],
        baseline: Sequence[dict[str, Any]],
        baseline_columns: Sequence[str],
    ) -> list[Path]:
        """Write labels.csv, scenarios.csv and baseline.csv (each atomically)."""
        files = []
        for name, rows, columns in (
            ("labels.csv", labels, LABEL_COLUMNS),
            ("scenarios.csv", scenarios, tuple(scenarios[0]) if scenarios else ()),
            ("baseline.csv", baseline, tuple(baseline_columns)),
        ):
            path = self.out / name
            atomic_write(path, ",".join(columns) + "\n" + format_rows(rows, columns))
            files.append(path)
        return files


def stored_driveby_config(out: str | os.PathLike) -> DrivebyConfig:
    """Return the DrivebyConfig stored in ``out/driveby.json`` (validated again).

    Raises
    ------
    StudyError
        The folder has no readable driveby.json.
    """
    path = Path(out) / MANIFEST
    try:
        data = json.loads(path.read_text())["config"]
    except (OSError, ValueError, KeyError, TypeError) as err:
        raise StudyError(
            f"out = {str(out)!r} is not allowed: no readable {MANIFEST} there ({err})"
        ) from None
    return DrivebyConfig.from_dict(data, path=str(path))


@dataclass
class DrivebyData:
    """A drive-by data set read back from its folder (the chunk files load on demand).

    Attributes
    ----------
    config : DrivebyConfig
        The data set.
    out : pathlib.Path
        Its folder.
    chunks : list of DrivebyChunk
        Every planned chunk, in order.
    """

    config: DrivebyConfig
    out: Path
    chunks: list[DrivebyChunk]

    def path(self, index: int) -> Path:
        """File of chunk ``index``."""
        return self.out / CHUNK_DIR / self.chunks[index].file_name

    def chunk(self, index: int) -> dict[str, Any]:
        """Load the arrays of chunk ``index`` (:func:`load_chunk`)."""
        return load_chunk(self.path(index))

    def __iter__(self) -> Iterator[dict[str, Any]]:
        """Each chunk's arrays in turn (one chunk in memory at a time)."""
        for i in range(len(self.chunks)):
            yield self.chunk(i)

    def __len__(self) -> int:
        """Return the number of chunks."""
        return len(self.chunks)

    def labels(self) -> dict[str, np.ndarray]:
        """Every crossing's labels, concatenated over the chunks (the ``(B,)`` keys, ``chunk``).

        Reads only the label arrays of each file (NPZ members load on demand).
        """
        keys = [f.name for f in SCHEMA if f.shape == ("B",)] + ["bridge_frequencies"]
        parts: dict[str, list[np.ndarray]] = {k: [] for k in (*keys, "chunk")}
        for i in range(len(self.chunks)):
            with np.load(self.path(i), allow_pickle=False) as npz:
                for k in keys:
                    parts[k].append(npz[k])
                parts["chunk"].append(np.full(len(npz["seed"]), i, dtype=np.int64))
        return {k: np.concatenate(v) for k, v in parts.items()}


def load_driveby(out: str | os.PathLike) -> DrivebyData:
    """Open a drive-by data set's folder.

    Parameters
    ----------
    out : str or path
        The folder ``vbi-study --preset driveby --out`` wrote.

    Returns
    -------
    DrivebyData
        The config and the chunks (their files load on demand, checked against the schema).

    Raises
    ------
    StudyError
        No readable driveby.json.
    """
    cfg = stored_driveby_config(out)
    return DrivebyData(cfg, Path(out), plan_driveby_chunks(cfg))
