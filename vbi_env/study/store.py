"""The results store of a study: its output folder, written so that no interruption loses data.

``study.json`` (config, hash, fingerprint) is written first; each finished chunk's rows are
appended to the journal ``runs.csv`` in one write, flushed and fsync'ed
(:func:`durable_append`), so a SIGKILL loses nothing written. A resumed study drops a
truncated last line, keeps every complete row that belongs to the study and refuses a folder
that holds another study (:meth:`ResultsStore.check`). At the end ``runs.csv`` is rewritten in
the canonical order and ``summary.csv`` beside it, each atomically (:func:`atomic_write`).
A lock file holding the pid keeps a second run out of the folder while one runs.

The CSV text is deterministic (the shortest round-trip repr of every float), so the same
study gives the same bytes.
"""

from __future__ import annotations

import contextlib
import csv
import json
import math
import os
from collections.abc import Iterator, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from vbi_env import __version__
from vbi_env.config import ConfigError
from vbi_env.study.chunks import plan_chunks
from vbi_env.study.config import FORMAT_VERSION, StudyConfig
from vbi_env.study.summary import CODE_COLUMNS, SUMMARY_COLUMNS, order_key
from vbi_env.study.values import is_close

__all__ = [
    "RUN_COLUMNS",
    "ResultsStore",
    "StudyError",
    "atomic_write",
    "durable_append",
    "folder_lock",
    "format_rows",
    "parse_run_line",
    "read_manifest",
    "run_columns",
    "stored_config",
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


def run_columns(config: StudyConfig) -> tuple[str, ...]:
    """Columns of a study's ``runs.csv``: :data:`RUN_COLUMNS`, then each response's.

    Every (response, section) pair but the primary deflection adds ``<response>.<section>.daf``
    (1+IM), ``.dynamic`` and ``.static`` (R_D and R_S, m or N m).
    """
    extra = [c for p in config.pairs if not p.primary for c in p.columns]
    return (*RUN_COLUMNS, *extra)


class StudyError(ConfigError):
    """A study cannot start or continue with the given output folder (exit status 2)."""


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
    """CSV lines of ``rows`` (no header).

    Parameters
    ----------
    rows : sequence of dict
        Rows keyed by (at least) ``columns``.
    columns : sequence of str
        The columns, in order.

    Returns
    -------
    str
        One line per row, each ending in a newline: floats as their shortest round-trip repr
        (NaN as an empty field), booleans as True/False.
    """
    return "".join(",".join(_fmt(r[c]) for c in columns) + "\n" for r in rows)


def parse_run_line(fields: list[str], columns: Sequence[str] = RUN_COLUMNS) -> dict[str, Any]:
    """Parse a runs.csv row from its fields (the inverse of :func:`format_rows`).

    Parameters
    ----------
    fields : list of str
        The line's fields, in the order of ``columns``.
    columns : sequence of str
        The study's columns (:func:`run_columns`; the response columns are floats).

    Returns
    -------
    dict
        The row with typed values.

    Raises
    ------
    ValueError
        A field count or a value that does not parse.
    """
    if len(fields) != len(columns):
        raise ValueError(f"{len(fields)} fields, expected {len(columns)}")
    row: dict[str, Any] = {}
    for name, text in zip(columns, fields, strict=True):
        if name in _FLOAT_RUN or name not in RUN_COLUMNS:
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


def durable_append(path: Path, text: str) -> None:
    """Append ``text`` in one write, then flush and fsync (a SIGKILL loses nothing written).

    Parameters
    ----------
    path : pathlib.Path
        The journal (created if missing).
    text : str
        Whole lines to append.
    """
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


def atomic_write(path: Path, text: str) -> None:
    """Write a file atomically (temporary file, fsync, rename).

    Parameters
    ----------
    path : pathlib.Path
        The file to write (replaced as a whole, never seen half-written).
    text : str
        Its contents.
    """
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


@contextlib.contextmanager
def folder_lock(out: Path) -> Iterator[None]:
    """Hold ``out/.vbi-study.lock`` (the pid) while a study or data set runs there.

    A second vbi-study on the same folder is refused (:class:`StudyError`); a lock left by a
    killed run (dead pid) is taken over.

    Parameters
    ----------
    out : pathlib.Path
        The output folder (created if missing).
    """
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


class ResultsStore:
    """The output folder of a study: study.json, runs.csv (journal, then sorted), summary.csv.

    Parameters
    ----------
    out : pathlib.Path
        The folder.
    config : StudyConfig
        The study whose results it holds.
    """

    def __init__(self, out: Path, config: StudyConfig):
        self.out = out
        self.config = config
        self.study_json = out / "study.json"
        self.runs_csv = out / "runs.csv"
        self.summary_csv = out / "summary.csv"
        self.codes_csv = out / "codes.csv"
        self.columns = run_columns(config)
        self.header = ",".join(self.columns) + "\n"

    @contextlib.contextmanager
    def locked(self) -> Iterator[None]:
        """Hold ``out/.vbi-study.lock`` (the pid) while the study runs (:func:`folder_lock`)."""
        with folder_lock(self.out):
            yield

    def meta(self) -> dict[str, Any]:
        """Return the contents of study.json: tool, version, format, hash, columns, config."""
        return {
            "tool": "vbi-study",
            "vbi_env_version": __version__,
            "format": FORMAT_VERSION,
            "hash": self.config.hash,
            "n_crossings": self.config.n_crossings,
            "columns": list(self.columns),
            "config": self.config.to_dict(),
            "fingerprint": self.config.fingerprint(),
        }

    def check(self, resume: bool) -> dict[tuple, dict[str, Any]]:
        """Refuse a folder with another study's results; the finished rows to keep.

        Writes nothing.

        Parameters
        ----------
        resume : bool
            Keep the finished crossings found in the folder.

        Returns
        -------
        dict
            Rows by (convention, level, speed index, profile): the finished ones with
            ``resume``, empty for a new study or a rerun of this one.

        Raises
        ------
        StudyError
            The folder holds another study or a drive-by data set, results without
            study.json, an unreadable study.json or rows that do not belong to this study.
        """
        out = self.out
        if (out / "driveby.json").exists():
            raise StudyError(
                f"out = {str(out)!r} is not allowed: it holds a drive-by data set "
                "(driveby.json); choose another --out for the study"
            )
        has_meta = self.study_json.exists()
        has_results = self.runs_csv.exists() or self.summary_csv.exists()
        if not has_meta:
            if has_results:
                raise StudyError(
                    f"out = {str(out)!r} is not allowed: it holds runs.csv/summary.csv without "
                    "study.json (not a vbi-study folder, or damaged); choose another --out"
                )
            return {}
        meta = read_manifest(self.study_json, out)
        old_hash = meta["hash"]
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
        return self.read_finished()

    def read_finished(self) -> dict[tuple, dict[str, Any]]:
        """Read and check the complete rows of runs.csv (a truncated last line is dropped).

        Returns
        -------
        dict
            Rows by (convention, level, speed index, profile); the first of duplicates kept.

        Raises
        ------
        StudyError
            A header or a row that does not belong to this study.
        """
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
        if complete[0] + "\n" != self.header:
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
                row = parse_run_line(next(csv.reader([line])), self.columns)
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
        atomic_write(self.study_json, json.dumps(self.meta(), indent=2, allow_nan=True) + "\n")
        ordered = sorted(finished.values(), key=order_key(self.config))
        atomic_write(self.runs_csv, self.header + format_rows(ordered, self.columns))

    def append(self, rows: Sequence[dict[str, Any]]) -> None:
        """Append a computed chunk's rows to the journal, durably, in one write."""
        durable_append(self.runs_csv, format_rows(rows, self.columns))

    def finish(
        self,
        rows: Sequence[dict[str, Any]],
        summary: Sequence[dict[str, Any]],
        codes: Sequence[dict[str, Any]] = (),
    ) -> list[Path]:
        """Rewrite runs.csv in the canonical order; write summary.csv and codes.csv.

        Parameters
        ----------
        rows : sequence of dict
            Every crossing's row, in the canonical order.
        summary : sequence of dict
            The summary rows (:func:`~vbi_env.study.summary.summarise`).
        codes : sequence of dict
            The design-code comparison rows (:func:`~vbi_env.study.summary.code_exceedance`).

        Returns
        -------
        list of pathlib.Path
            study.json, runs.csv, summary.csv and codes.csv.
        """
        atomic_write(self.runs_csv, self.header + format_rows(rows, self.columns))
        header = ",".join(SUMMARY_COLUMNS) + "\n"
        atomic_write(self.summary_csv, header + format_rows(summary, SUMMARY_COLUMNS))
        header = ",".join(CODE_COLUMNS) + "\n"
        atomic_write(self.codes_csv, header + format_rows(codes, CODE_COLUMNS))
        return [self.study_json, self.runs_csv, self.summary_csv, self.codes_csv]


def _alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:
        return True
    return True


def read_manifest(path: Path, out: Path) -> dict[str, Any]:
    """Read the JSON manifest ``path`` of the output folder ``out`` (it must hold a ``hash``).

    Raises
    ------
    StudyError
        If it cannot be read, is not a JSON object or holds no ``hash``.
    """
    try:
        meta = json.loads(path.read_text())
        meta["hash"]
    except (OSError, ValueError, KeyError, TypeError) as err:
        raise StudyError(
            f"out = {str(out)!r} is not allowed: its {path.name} is unreadable ({err}); "
            "choose another --out"
        ) from None
    return meta


def stored_config(out: str | os.PathLike) -> StudyConfig:
    """Read the StudyConfig recorded in ``out/study.json``.

    Parameters
    ----------
    out : str or path
        A study's output folder.

    Returns
    -------
    StudyConfig
        The config the study ran with.

    Raises
    ------
    StudyError
        study.json is missing or unreadable (a ConfigError if its config is invalid).
    """
    path = Path(out) / "study.json"
    try:
        meta = json.loads(path.read_text())
        return StudyConfig.from_dict(meta["config"], path=str(path))
    except (OSError, ValueError, KeyError, TypeError) as err:
        if isinstance(err, ConfigError):
            raise
        raise StudyError(f"out = {str(out)!r}: cannot read {path.name} ({err})") from None
