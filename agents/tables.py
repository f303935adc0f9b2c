"""Results tables: CSV files and the Markdown tables that ``vbi-bench`` prints.

CSV cells: floats with 6 significant digits, NaN as an empty cell, booleans as 0/1.
"""

from __future__ import annotations

import csv
import math
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np

__all__ = [
    "comparison_markdown",
    "markdown_table",
    "score_cell",
    "score_tables",
    "write_csv",
]


def write_csv(path: str | Path, rows: Sequence[Mapping[str, Any]], columns: Sequence[str]) -> None:
    """Rows as CSV (floats with 6 significant digits, NaN as an empty cell)."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    with path.open("w", newline="") as fh:
        writer = csv.writer(fh, lineterminator="\n")
        writer.writerow(columns)
        for row in rows:
            writer.writerow([_cell(row.get(c)) for c in columns])


def _cell(value: Any) -> str:
    if value is None:
        return ""
    if isinstance(value, bool | np.bool_):
        return str(int(value))
    if isinstance(value, float | np.floating):
        return "" if math.isnan(value) else f"{value:.6g}"
    return str(value)


def markdown_table(rows: Sequence[Mapping[str, Any]]) -> str:
    """The score table in Markdown (one line per task and policy)."""
    head = (
        "| task | policy | return (95 % CI) | DAF mean | DAF p95 | travel time (s) | "
        "peak body acc. (m/s²) | lift-off | task-specific |\n"
        "| --- | --- | --- | --- | --- | --- | --- | --- | --- |\n"
    )
    lines = []
    for r in rows:
        if r["task"] == "braking":
            extra = (
                f"target met {100 * r['target_met_rate']:.0f} %, "
                f"v at target {r['speed_at_target_mean']:.2f} m/s"
            )
        elif not math.isnan(r.get("speed_limit_excess_mean", math.nan)):
            extra = f"over limit {r['speed_limit_excess_mean']:.2f} m"
        else:
            extra = ""
        lines.append(
            f"| {r['task']} | {r['policy']} | {r['return_mean']:+.3f} ± {r['return_ci95']:.3f} "
            f"| {r['daf_mean']:.4f} | {r['daf_p95']:.4f} | {r['travel_time_mean']:.2f} "
            f"| {r['peak_body_acc_mean']:.3f} | {100 * r['lift_off_rate']:.0f} % | {extra} |"
        )
    return head + "\n".join(lines) + "\n"


def _fmt(value: float, spec: str) -> str:
    """A number, or an en dash for NaN (outside the constant speeds' travel times)."""
    return "–" if math.isnan(value) else format(value, spec)


def comparison_markdown(comparison: Sequence[Mapping[str, Any]]) -> str:
    """The comparison of :func:`compare_to_constant_speeds` as a Markdown table."""
    head = (
        "| task | policy | return | best constant speed (return) | return gap (paired 95 % CI) "
        "| travel time (s) | DAF | constant-speed DAF at equal time | DAF gap |\n"
        "| --- | --- | --- | --- | --- | --- | --- | --- | --- |\n"
    )
    lines = [
        f"| {c['task']} | {c['policy']} | {c['return_mean']:+.3f} ± {c['return_ci95']:.3f} | "
        f"{c['best_constant_speed']} ({c['best_constant_return']:+.3f} ± "
        f"{c['best_constant_ci95']:.3f}) | {c['return_gap']:+.3f} ± {c['return_gap_ci95']:.3f} | "
        f"{c['travel_time_mean']:.2f} | {c['daf_mean']:.4f} | "
        f"{_fmt(c['daf_constant_at_equal_time'], '.4f')} | {_fmt(c['daf_gap'], '+.4f')} |"
        for c in comparison
    ]
    return head + "\n".join(lines) + "\n"


def score_cell(row: Mapping[str, Any], key: str) -> str:
    """``"0.123 [0.045, 0.201]"``: the score statistic ``key`` (``iqm``, ``mean``) of a summary
    row with its 95 % CI, three decimals."""
    return f"{row[f'score_{key}']:.3f} [{row[f'score_{key}_lo']:.3f}, {row[f'score_{key}_hi']:.3f}]"


def score_tables(
    rows: Sequence[Mapping[str, Any]],
    columns: Sequence[tuple[str, Any]],
    titles: tuple[str, str] = ("All road classes", "Per road class"),
) -> str:
    """Two Markdown tables of a suite's summary rows: those over all road classes
    (``road == "all"``), then those per road class.

    ``columns``: (header, ``cell(row) -> str``) pairs, in order; ``titles``: the two tables'
    headings (level 3).
    """
    head = "| " + " | ".join(h for h, _ in columns) + " |\n" + "| --- " * len(columns) + "|"
    out = []
    keeps = (lambda r: r["road"] == "all", lambda r: r["road"] != "all")
    for title, keep in zip(titles, keeps, strict=True):
        lines = [f"### {title}", "", head]
        lines += ["| " + " | ".join(cell(r) for _, cell in columns) + " |" for r in rows if keep(r)]
        out.append("\n".join(lines))
    return "\n\n".join(out)
