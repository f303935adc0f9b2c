"""The outcome of a study (:class:`StudyResult`): runs, summary and codes as pandas DataFrames.

Built by :func:`~vbi_env.study.runner.run_study` and
:func:`~vbi_env.study.runner.load_study`; rendered by :mod:`vbi_env.study.report` (which
does not import this module: it reads the attributes).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from vbi_env.study.chunks import replay
from vbi_env.study.config import StudyConfig
from vbi_env.study.report import summary_table
from vbi_env.study.store import run_columns
from vbi_env.study.summary import CODE_COLUMNS, SUMMARY_COLUMNS

__all__ = ["StudyResult", "make_result"]


@dataclass
class StudyResult:
    """The outcome of a study.

    Attributes
    ----------
    config : StudyConfig
        The study.
    runs : pandas.DataFrame
        One row per crossing (columns :func:`~vbi_env.study.store.run_columns`, SI units).
    summary : pandas.DataFrame
        One row per response x section x convention x level x speed (columns
        :data:`~vbi_env.study.summary.SUMMARY_COLUMNS`).
    codes : pandas.DataFrame
        P(1+IM > each design code's value) per response, section and cell (columns
        :data:`~vbi_env.study.summary.CODE_COLUMNS`).
    out : pathlib.Path or None
        The output folder (None: nothing was written).
    computed : int
        Crossings computed by this call.
    reused : int
        Finished crossings found in ``out`` (resume).
    elapsed : float
        Wall time of this call (s).
    files : list of pathlib.Path
        The files written.
    """

    config: StudyConfig
    runs: Any
    summary: Any
    codes: Any = None
    out: Path | None = None
    computed: int = 0
    reused: int = 0
    elapsed: float = 0.0
    files: list[Path] = field(default_factory=list)

    def table(self) -> str:
        """Render the compact summary table (one line per convention x level x speed)."""
        return summary_table(self)

    def replay(self, index: int, exact: bool = True) -> dict[str, Any]:
        """Recompute crossing ``runs.iloc[index]`` (see :func:`~vbi_env.study.chunks.replay`).

        Parameters
        ----------
        index : int
            Position of the crossing in :attr:`runs`.
        exact : bool
            Rerun its whole chunk (bit for bit) rather than the crossing alone.

        Returns
        -------
        dict
            The crossing's final values.
        """
        return replay(self.config, self.runs.iloc[index].to_dict(), exact=exact)


def make_result(
    config: StudyConfig,
    rows: Sequence[dict[str, Any]],
    summary: Sequence[dict[str, Any]],
    codes: Sequence[dict[str, Any]] = (),
    **bookkeeping: Any,
) -> StudyResult:
    """Build a :class:`StudyResult` from runs.csv rows and summary rows.

    Parameters
    ----------
    config : StudyConfig
        The study.
    rows : sequence of dict
        Every crossing's row, in the canonical order.
    summary : sequence of dict
        The summary rows.
    codes : sequence of dict
        The design-code comparison rows.
    **bookkeeping
        ``out``, ``computed``, ``reused``, ``elapsed``, ``files``.

    Returns
    -------
    StudyResult
        With ``runs``, ``summary`` and ``codes`` as pandas DataFrames.
    """
    import pandas as pd  # optional dependency ([study] extra)

    runs = pd.DataFrame(list(rows), columns=list(run_columns(config)))
    summ = pd.DataFrame(list(summary), columns=list(SUMMARY_COLUMNS))
    code = pd.DataFrame(list(codes), columns=list(CODE_COLUMNS))
    return StudyResult(config=config, runs=runs, summary=summ, codes=code, **bookkeeping)
