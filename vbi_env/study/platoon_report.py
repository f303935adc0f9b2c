"""A study of platoons, side by side: the combined result, ``platoons.csv``, report and figure.

A study with ``study.platoons`` runs one study per platoon (its own folder, runs.csv,
summary.csv, figures and report.md; :func:`vbi_env.study.runner.run_study`). This module sets
them side by side: :class:`PlatoonStudyResult` (every run and summary row with its platoon),
``platoons.csv`` (the summary rows with the platoon's columns), ``report.md`` (a table of 1+IM
per platoon and roughness level, each platoon's static response and its dynamic response
against one truck's static response) and ``fig_platoon_headway.png``. For a platoon R_S is the
static response of the whole platoon, so its 1+IM = R_D / R_S is the amplification of the
platoon's own static load effect; ``R_D / R_S,1`` sets the dynamic response beside the static
response of the first platoon (one truck alone in the preset), the load effect an engineer
designs with.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from vbi_env.config.platoon import PlatoonConfig, coerce_platoon
from vbi_env.study.config import StudyConfig
from vbi_env.study.result import StudyResult
from vbi_env.study.store import atomic_write

__all__ = [
    "PLATOON_COLUMNS",
    "PlatoonStudyResult",
    "parts_table",
    "platoon_result",
    "stacked_result",
    "write_parts_files",
    "write_platoon_files",
]

#: Columns put before the runs' and summary's own: the platoon's label, its vehicles and headways.
PLATOON_COLUMNS: tuple[str, ...] = ("platoon", "vehicles", "headway")


@dataclass
class PlatoonStudyResult(StudyResult):
    """A study of several platoons: the :class:`StudyResult` of each, and all of them together.

    Attributes
    ----------
    platoons : list of (str, dict, StudyResult)
        Each platoon's label, table and result, in the study's order.

    ``runs`` and ``summary`` hold every platoon's rows with the :data:`PLATOON_COLUMNS` first.
    """

    platoons: list[tuple[str, dict[str, Any], StudyResult]] = field(default_factory=list)

    def table(self) -> str:
        """Render each platoon's summary table under its label."""
        return parts_table(self.platoons)


def parts_table(parts: Sequence[tuple[str, Any, StudyResult]]) -> str:
    """Render each part's summary table (a platoon's, a meeting case's) under its label."""
    return "\n\n".join(f"== {label}\n{r.table()}" for label, _, r in parts)


def _describe(table: dict[str, Any]) -> tuple[int, str]:
    """Return the number of vehicles and the headways (m, as text) of a platoon table."""
    cfg = coerce_platoon(table, "platoon")
    if not isinstance(cfg, PlatoonConfig):
        return 1, ""
    return cfg.n_vehicles, " ".join(f"{h:g}" for h in cfg.headway)


def stacked_result(
    cls: type[StudyResult],
    config: StudyConfig,
    parts: Sequence[tuple[dict[str, Any], StudyResult]],
    **extra: Any,
) -> Any:
    """Combine the results of several studies into one ``cls`` (a :class:`StudyResult`).

    Parameters
    ----------
    cls : type
        The combined result's class.
    config : StudyConfig
        The study of which they are the parts.
    parts : sequence of (dict, StudyResult)
        Each part's own columns (name -> value, put first in its rows) and its result.
    **extra
        ``cls``'s other fields (``out``, ``elapsed``, ``platoons``, ...).

    Returns
    -------
    StudyResult
        ``runs``, ``summary`` and ``codes`` of every part with its columns first;
        ``computed``/``reused`` summed over the parts.
    """
    import pandas as pd  # optional dependency ([study] extra)

    def stacked(name: str):
        frames = []
        for columns, r in parts:
            frame = getattr(r, name).copy()
            for i, (col, value) in enumerate(columns.items()):
                frame.insert(i, col, value)
            frames.append(frame)
        return pd.concat(frames, ignore_index=True)

    return cls(
        config=config,
        runs=stacked("runs"),
        summary=stacked("summary"),
        codes=stacked("codes"),
        computed=sum(r.computed for _, r in parts),
        reused=sum(r.reused for _, r in parts),
        **extra,
    )


def platoon_result(
    config: StudyConfig, platoons: list[tuple[str, dict[str, Any], StudyResult]], **bookkeeping
) -> PlatoonStudyResult:
    """Combine each platoon's result into one :class:`PlatoonStudyResult`.

    Parameters
    ----------
    config : StudyConfig
        The study (with its ``platoons``).
    platoons : list of (str, dict, StudyResult)
        Each platoon's label, table and result.
    **bookkeeping
        ``out``, ``elapsed``, ... as :class:`StudyResult` takes them.

    Returns
    -------
    PlatoonStudyResult
        ``computed``/``reused`` summed over the platoons.
    """
    parts = [
        (dict(zip(PLATOON_COLUMNS, (label, *_describe(table)), strict=True)), r)
        for label, table, r in platoons
    ]
    return stacked_result(PlatoonStudyResult, config, parts, platoons=platoons, **bookkeeping)


def _num(x: float) -> str:
    return "–" if x != x else f"{x:.3f}"


def report_text(result: PlatoonStudyResult) -> str:
    """Return report.md of a platoon study: 1+IM per platoon and level, links to each report."""
    cfg = result.config
    runs = result.runs
    levels = [f"{gd * 1e6:g}" for gd in cfg.levels]
    first = result.platoons[0][0]
    lines = [
        f"# {cfg.name}: several vehicles on the deck",
        "",
        cfg.description,
        "",
        f"{cfg.describe()}. Each platoon ran as a study of its own (its folder: runs.csv, "
        "summary.csv, figures, report.md). Deflection at the primary point; R_S is the static "
        "response of the whole platoon, so 1+IM = R_D / R_S amplifies the platoon's own static "
        f"load effect; R_D / R_S,1 sets its dynamic response beside the static response of "
        f"`{first}` (the load effect relative to that vehicle).",
        "",
        "| platoon | vehicles | headway (m) | R_S (mm) | "
        + " | ".join(f"1+IM mean (p95), S_r {v}e-6 | R_D / R_S,1 mean, S_r {v}e-6" for v in levels)
        + " |",
        "|---|---|---|---|" + "---|---|" * len(levels),
    ]
    base = runs[runs.platoon == first]
    for label, table, _ in result.platoons:
        n, gaps = _describe(table)
        own = runs[runs.platoon == label]
        cells = [f"{own.max_static_deflection.mean() * 1e3:.2f}"]
        for li in range(len(cfg.levels)):
            at = own[own.level == li]
            rs1 = base[base.level == li].max_static_deflection.mean()
            cells.append(f"{_num(at.daf.mean())} ({_num(at.daf.quantile(0.95))})")
            cells.append(_num(at.max_dynamic_deflection.mean() / rs1))
        link = f"[{label}]({label}/report.md)"
        lines.append(f"| {link} | {n} | {gaps or '–'} | " + " | ".join(cells) + " |")
    lines += ["", "Figure: `fig_platoon_headway.png` (mean 1+IM against the headway).", ""]
    return "\n".join(lines)


def _figure(result: PlatoonStudyResult, path: Path) -> Path | None:
    """Mean 1+IM against the headway, one line per vehicle count and level."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    runs = result.runs
    several = runs[runs.vehicles > 1]
    if several.empty:
        return None
    fig, ax = plt.subplots(figsize=(6.4, 4.0))
    for li, gd in enumerate(result.config.levels):
        single = runs[(runs.vehicles == 1) & (runs.level == li)].daf.mean()
        for n in sorted(set(several.vehicles)):
            rows = several[(several.vehicles == n) & (several.level == li)]
            rows = rows.assign(h=[float(str(g).split()[0]) for g in rows.headway])
            mean = rows.groupby("h").daf.mean()
            ax.plot(mean.index, mean.values, marker="o", label=f"{n} trucks, S_r {gd * 1e6:g}e-6")
        if single == single:
            ax.axhline(single, ls="--", lw=0.8, color="grey")
    ax.set_xlabel("headway, rear axle to the next front axle (m)")
    ax.set_ylabel("mean 1+IM (deflection, primary point)")
    ax.set_title(f"{result.config.name}: dashed = one truck alone", fontsize=10)
    ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)
    return path


def write_parts_files(
    result: StudyResult,
    out: Path,
    table: str,
    text: str,
    figure: Callable[[Path], Path | None] | None = None,
) -> list[Path]:
    """Write a study of parts' files in ``out``: its summary rows, report.md and a figure.

    Parameters
    ----------
    result : StudyResult
        The combined result (its ``summary`` with the parts' columns).
    out : pathlib.Path
        The folder.
    table : str
        File name of the summary rows (``platoons.csv``, ``meeting.csv``).
    text : str
        The report.
    figure : callable or None
        ``figure(out)`` draws the figure and returns its path (None: no figure to draw).

    Returns
    -------
    list of Path
        The files written.
    """
    out = Path(out)
    files = [out / table, out / "report.md"]
    atomic_write(files[0], result.summary.to_csv(index=False))
    atomic_write(files[1], text)
    drawn = None if figure is None else figure(out)
    return files + ([] if drawn is None else [drawn])


def write_platoon_files(result: PlatoonStudyResult, out: Path, figures: bool = True) -> list[Path]:
    """Write ``platoons.csv``, ``report.md`` and (with ``figures``) the headway figure in ``out``.

    Returns
    -------
    list of Path
        The files written.
    """
    figure = (lambda o: _figure(result, o / "fig_platoon_headway.png")) if figures else None
    return write_parts_files(result, out, "platoons.csv", report_text(result), figure)
