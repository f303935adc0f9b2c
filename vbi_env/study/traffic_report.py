"""A meeting study, side by side: the combined result, ``meeting.csv``, its report and figure.

A study with ``study.meeting`` runs one traffic study per case and speed (each vehicle alone,
then the two meeting at each point; :mod:`vbi_env.study.traffic_config`) in its own folder
(runs.csv, summary.csv, report.md; :func:`vbi_env.study.runner.run_study`). This module sets
them side by side, as :mod:`~vbi_env.study.platoon_report` does platoons:
:class:`TrafficStudyResult` (every run and summary row with its case's columns),
``meeting.csv`` (the summary rows), ``report.md`` (per road level, speed and case: 1+IM with
its 95 % bootstrap intervals, R_S, R_D and R_D / R_S,1) and ``fig_meeting.png``. R_S of a
meeting is the static response of both vehicles along their paths (docs/model.md §13), so its
1+IM amplifies the meeting's own static load effect; ``R_D / R_S,1`` sets its dynamic response
beside the larger static response of one vehicle alone at the same speed and level.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from vbi_env.study.config import StudyConfig
from vbi_env.study.figures import new_figure, save_figure
from vbi_env.study.platoon_report import parts_table, stacked_result, write_parts_files
from vbi_env.study.result import StudyResult
from vbi_env.study.traffic_config import TrafficCase

__all__ = ["TRAFFIC_COLUMNS", "TrafficStudyResult", "traffic_result", "write_traffic_files"]

#: Columns put before the runs' and summary's own: the case's folder, the case, its kind
#: (``meeting``, ``alone``), the meeting point as given, x_m (m), t_m (s), the vehicles.
TRAFFIC_COLUMNS: tuple[str, ...] = (
    "study",
    "case",
    "kind",
    "meeting_point",
    "x_m",
    "t_m",
    "vehicles",
)
#: The figure of a meeting study.
MEETING_FIGURE = "fig_meeting.png"


@dataclass
class TrafficStudyResult(StudyResult):
    """A meeting study: the :class:`StudyResult` of each case, and all of them together.

    Attributes
    ----------
    cases : list of (str, TrafficCase, StudyResult)
        Each case's folder label, the case and its result, in the study's order.

    ``runs`` and ``summary`` hold every case's rows with the :data:`TRAFFIC_COLUMNS` first.
    """

    cases: list[tuple[str, TrafficCase, StudyResult]] = field(default_factory=list)

    def table(self) -> str:
        """Render each case's summary table under its label."""
        return parts_table(self.cases)


def traffic_result(
    config: StudyConfig, cases: list[tuple[str, TrafficCase, StudyResult]], **bookkeeping: Any
) -> TrafficStudyResult:
    """Combine each case's result into one :class:`TrafficStudyResult`.

    Parameters
    ----------
    config : StudyConfig
        The study (with its ``meeting``).
    cases : list of (str, TrafficCase, StudyResult)
        Each case's label, the case and its result.
    **bookkeeping
        ``out``, ``elapsed``, ... as :class:`StudyResult` takes them.

    Returns
    -------
    TrafficStudyResult
        ``computed``/``reused`` summed over the cases.
    """
    parts = [({"study": label, **case.info()}, r) for label, case, r in cases]
    return stacked_result(TrafficStudyResult, config, parts, cases=cases, **bookkeeping)


def _num(x: float, digits: int = 3) -> str:
    return "–" if x != x else f"{x:.{digits}f}"


def _interval(row: Any, stat: str) -> str:
    """``1.234 [1.200, 1.270]``: a statistic and its 95 % bootstrap interval."""
    return f"{_num(row[stat])} [{_num(row[f'{stat}_lo'])}, {_num(row[f'{stat}_hi'])}]"


def _pair_lines(result: TrafficStudyResult, pair: Any) -> list[str]:
    """Return the tables of one response at one section: per level, each speed's cases."""
    cfg, runs, summary = result.config, result.runs, result.summary
    _, dyn, st = pair.columns
    scale, unit = (1e3, "mm") if pair.response == "deflection" else (1e-3, "kN m")
    main = summary[(summary.response == pair.response) & (summary.point == pair.point)]
    out = []
    for li, gd in enumerate(cfg.levels):
        out += [
            f"### {pair.response} at {pair.point} (x = {pair.section.x:.4g} m), S_r = "
            f"{gd * 1e6:g}e-6 m³",
            "",
            "| case | speed (m/s) | x_m (m) | t_m (s) | 1+IM mean [95 % CI] | p95 [95 % CI] | "
            f"R_S ({unit}) | R_D mean ({unit}) | R_D / R_S,1 |",
            "|---|---|---|---|---|---|---|---|---|",
        ]
        for v in cfg.speeds:
            here = runs[(runs.level == li) & (runs.speed == v)]
            rs1 = here[here.kind == "alone"].groupby("study")[st].mean().max()
            for label, case, _ in result.cases:
                if case.speed != v:
                    continue
                own = here[here.study == label]
                row = main[(main.study == label) & (main.level == li)].iloc[0]
                rd = own[dyn].mean()
                out.append(
                    f"| [{case.case}]({label}/report.md) | {v:g} | {_num(case.x_m, 2)} | "
                    f"{_num(case.t_m, 2)} | {_interval(row, 'mean')} | {_interval(row, 'p95')} | "
                    f"{own[st].mean() * scale:.2f} | {rd * scale:.2f} | {_num(rd / rs1)} |"
                )
        out.append("")
    return out


def report_text(result: TrafficStudyResult) -> str:
    """Return report.md of a meeting study: per section, level, speed and case 1+IM with CIs."""
    cfg = result.config
    ratio = cfg.meeting["speed_ratio"]
    lines = [
        f"# {cfg.name}: vehicles meeting on the deck",
        "",
        cfg.description,
        "",
        f"{cfg.describe()}. Vehicle 1 (`{cfg.meeting['vehicles'][0]}`) drives towards "
        f"increasing x at the cell's speed v, vehicle 2 (`{cfg.meeting['vehicles'][1]}`) towards "
        f"x = 0 at {ratio:g} v; their front axles meet at x_m at t_m = max((x_m + a) / v1, "
        "(L − x_m + a) / v2), from x1(0) = x_m − v1 t_m and x2(0) = x_m + v2 t_m (a = "
        f"{cfg.env.get('approach_length', 0.0):g} m of road at least before each entrance). "
        "Each case ran as a traffic study of its own (its folder: runs.csv, summary.csv, "
        "report.md).",
        "",
        "R_S is the static response of the same traffic (both vehicles where they are, "
        "docs/model.md §13), so a meeting's 1+IM = R_D / R_S amplifies the meeting's own static "
        "load effect; R_D / R_S,1 sets its dynamic response beside the larger static response "
        "of one vehicle alone (`alone-1`, `alone-2`) at the same speed and level. Intervals: "
        "95 % bootstrap of the cell's crossings.",
        "",
    ]
    for pair in cfg.pairs:
        lines += _pair_lines(result, pair)
    lines += [f"Figure: `{MEETING_FIGURE}` (mean 1+IM against the meeting point).", ""]
    return "\n".join(lines)


def _figure(result: TrafficStudyResult, path: Path) -> Path | None:
    """Mean 1+IM against x_m per speed, one panel per level; each vehicle alone dashed/dotted."""
    runs = result.runs
    meets = runs[runs.kind == "meeting"]
    if meets.empty:
        return None
    levels = result.config.levels
    fig = new_figure(5.0 * len(levels), 4.0)
    for li, gd in enumerate(levels):
        ax = fig.add_subplot(1, len(levels), li + 1)
        for k, v in enumerate(result.config.speeds):
            color = f"C{k}"
            rows = meets[(meets.level == li) & (meets.speed == v)]
            mean = rows.groupby("x_m").daf.mean()
            ax.plot(mean.index, mean.values, marker="o", color=color, label=f"meeting, {v:g} m/s")
            for case, style in (("alone-1", "--"), ("alone-2", ":")):
                at = runs[(runs.case == case) & (runs.level == li) & (runs.speed == v)]
                if not at.empty:
                    ax.axhline(at.daf.mean(), ls=style, lw=0.8, color=color)
        ax.set_xlabel("meeting point x_m of the front axles (m)")
        ax.set_ylabel("mean 1+IM (deflection, primary point)")
        ax.set_title(f"S_r {gd * 1e6:g}e-6 m³; dashed: vehicle 1 alone, dotted: 2", fontsize=9)
        ax.legend(fontsize=8)
    fig.tight_layout()
    return save_figure(fig, path)


def write_traffic_files(result: TrafficStudyResult, out: Path, figures: bool = True) -> list[Path]:
    """Write ``meeting.csv``, ``report.md`` and (with ``figures``) ``fig_meeting.png`` in ``out``.

    Returns
    -------
    list of Path
        The files written.
    """
    figure = (lambda o: _figure(result, o / MEETING_FIGURE)) if figures else None
    return write_parts_files(result, out, "meeting.csv", report_text(result), figure)
