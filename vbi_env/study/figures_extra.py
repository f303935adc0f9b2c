"""The figures ``vbi-study`` adds to the paper's: convergence, design codes, sections.

- ``fig12_convergence.png``: mean and 95th percentile of 1+IM over the first n profiles
  against n, one line per road class, with the bootstrap 95 % interval of all profiles at the
  right: where the lines settle inside it, more profiles change little;
- ``fig13_design_codes.png``: per response (its first section), the 1+IM of every crossing
  per road class beside the design codes' allowances (:mod:`vbi_env.study.codes`), and the
  probability of exceeding each allowance per road class and speed;
- ``fig14_sections.png``: mean 1+IM and its interval at every section, per response and road
  class;
- ``fig15_speed_roughness.png`` (several speeds and levels): the mean and the 95th
  percentile of 1+IM over the speed x roughness grid, per response (its first section).

matplotlib's object API on Agg, imported lazily (through :mod:`vbi_env.study.figures`).
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

from vbi_env.study.codes import code_values
from vbi_env.study.confidence import running_statistics
from vbi_env.study.figures import EXTRA_FIGURES, first_pairs, new_figure, pair_view, save_figure

__all__ = ["make_extra_figures"]


def make_extra_figures(result: Any, out: Path) -> list[Path]:
    """Write the convergence, design-code and (several sections) sections figures.

    Parameters
    ----------
    result : StudyResult
        The study's results.
    out : pathlib.Path
        The folder.

    Returns
    -------
    list of pathlib.Path
        The files written.
    """
    out = Path(out)
    pairs = first_pairs(result.config)
    paths = [
        _fig_convergence(pair_view(result, pairs[0]), out / EXTRA_FIGURES["convergence"]),
        _fig_codes(result, pairs, out / EXTRA_FIGURES["codes"]),
    ]
    if len(result.config.sections) > 1:
        paths.append(_fig_sections(result, out / EXTRA_FIGURES["sections"]))
    if len(result.config.speeds) > 1 and len(result.config.levels) > 1:
        paths.append(_fig_map(result, pairs, out / EXTRA_FIGURES["map"]))
    return paths


def _level_label(gd: float, road_class: str) -> str:
    return f"{road_class} ({gd * 1e6:g}e-6)" if gd > 0 else "smooth"


def _fig_convergence(view: Any, path: Path) -> Path:
    cfg = view.config
    conv, v = cfg.conventions[0], cfg.speeds[0]
    runs = view.runs[(view.runs.convention == conv) & (view.runs.speed == v)]
    runs = runs[runs.status == "ok"]
    summary = view.summary[(view.summary.convention == conv) & (view.summary.speed == v)]
    fig = new_figure(10.0, 4.2)
    axes = fig.subplots(1, 2)
    fig.subplots_adjust(left=0.07, right=0.98, bottom=0.13, top=0.88, wspace=0.2)
    for k, r in enumerate(summary.itertuples(index=False)):
        x = runs[runs.level == r.level].sort_values("profile").daf.to_numpy()
        if len(x) < 2:
            continue
        mean, p95 = running_statistics(x)
        n = np.arange(1, len(x) + 1)
        colour = f"C{k % 10}"
        label = _level_label(r.gd, r.road_class)
        for ax, series, lo, hi in (
            (axes[0], mean, r.mean_lo, r.mean_hi),
            (axes[1], p95, r.p95_lo, r.p95_hi),
        ):
            ax.plot(n, series, lw=1.0, color=colour, label=label)
            ax.errorbar(
                [len(x) * 1.03],
                [series[-1]],
                yerr=[[max(series[-1] - lo, 0.0)], [max(hi - series[-1], 0.0)]],
                fmt="none",
                ecolor=colour,
                capsize=3,
            )
    axes[0].set_ylabel("mean 1 + IM of the first n profiles")
    axes[1].set_ylabel("95th percentile of the first n profiles")
    for ax in axes:
        ax.set_xlabel("number of profiles n (bars: bootstrap 95 % interval of all)")
        ax.grid(alpha=0.3)
    axes[0].legend(fontsize=7)
    fig.suptitle(
        f"Convergence of {view.label} with the number of road profiles ({conv}, {v:g} m/s)",
        fontsize=10,
    )
    return save_figure(fig, path)


def _fig_codes(result: Any, pairs: list[Any], path: Path) -> Path:
    cfg = result.config
    codes = code_values(cfg.first_frequency)
    conv = cfg.conventions[0]
    fig = new_figure(5.2 * len(pairs), 7.0)
    axes = np.atleast_2d(fig.subplots(2, len(pairs), squeeze=False))
    fig.subplots_adjust(left=0.08, right=0.98, bottom=0.08, top=0.92, hspace=0.3, wspace=0.22)
    styles = ["-", "--", ":", "-."]
    for j, pair in enumerate(pairs):
        view = pair_view(result, pair)
        runs = view.runs[(view.runs.convention == conv) & (view.runs.status == "ok")]
        top, bottom = axes[0, j], axes[1, j]
        v0 = cfg.speeds[0]
        data = [
            runs[(runs.level == li) & (runs.speed == v0)].daf.to_numpy()
            for li in range(len(cfg.levels))
        ]
        labels = [
            _level_label(g, c)
            for g, c in view.summary[
                (view.summary.convention == conv) & (view.summary.speed == v0)
            ][["gd", "road_class"]].itertuples(index=False)
        ]
        top.boxplot(data, whis=(5, 95), sym=".")
        top.set_xticks(np.arange(1, len(labels) + 1), labels, fontsize=7, rotation=20)
        for k, c in enumerate(codes):
            top.axhline(c.value, color=f"C{k}", lw=0.9, ls="--", label=f"{c.code} {c.key}")
        top.set_ylabel("1 + IM (box 25-75 %, whiskers 5-95 %)", fontsize=8)
        top.set_title(f"{view.label} ({conv}, {v0:g} m/s)", fontsize=9)
        top.legend(fontsize=6, loc="upper left")
        sel = result.codes[
            (result.codes.response == pair.response)
            & (result.codes.point == pair.point)
            & (result.codes.convention == conv)
        ]
        x = np.arange(len(cfg.levels))
        for k, c in enumerate(codes):
            for si, v in enumerate(cfg.speeds):
                rows = sel[(sel.code == c.key) & (sel.speed == v)].sort_values("level")
                bottom.plot(
                    x,
                    rows.p_exceed,
                    marker="o",
                    ms=3,
                    lw=0.9,
                    ls=styles[si % len(styles)],
                    color=f"C{k}",
                    label=f"{c.key}, {v:.3g} m/s" if len(cfg.speeds) > 1 else c.key,
                )
        bottom.set_xticks(x, labels, fontsize=7, rotation=20)
        bottom.set_ylim(-0.03, 1.03)
        bottom.set_ylabel("P(1 + IM > code value)", fontsize=8)
        bottom.grid(alpha=0.3)
        bottom.legend(fontsize=6, ncol=2)
        top.grid(alpha=0.3)
    fig.suptitle("1+IM beside the design codes' impact allowances", fontsize=10)
    return save_figure(fig, path)


def _fig_sections(result: Any, path: Path) -> Path:
    cfg = result.config
    conv, v = cfg.conventions[0], cfg.speeds[0]
    responses = list(cfg.responses)
    fig = new_figure(6.0 * len(responses), 4.4)
    axes = np.atleast_1d(fig.subplots(1, len(responses), squeeze=False)).ravel()
    fig.subplots_adjust(left=0.07, right=0.98, bottom=0.25, top=0.9, wspace=0.18)
    s = result.summary[(result.summary.convention == conv) & (result.summary.speed == v)]
    for ax, response in zip(axes, responses, strict=True):
        sel = s[s.response == response]
        points = list(dict.fromkeys(sel.point))
        x = np.arange(len(points))
        for k, li in enumerate(sorted(set(sel.level))):
            rows = sel[sel.level == li].set_index("point").loc[points]
            ax.errorbar(
                x + 0.06 * (k - 2.5),
                rows["mean"],
                yerr=[
                    np.maximum(rows["mean"] - rows.mean_lo, 0.0),
                    np.maximum(rows.mean_hi - rows["mean"], 0.0),
                ],
                fmt="o-",
                ms=3,
                lw=0.8,
                capsize=2,
                color=f"C{k % 10}",
                label=_level_label(float(rows.gd.iloc[0]), str(rows.road_class.iloc[0])),
            )
        ax.set_xticks(x, points, fontsize=7, rotation=35, ha="right")
        ax.set_title(f"{response} ({conv}, {v:g} m/s)", fontsize=9)
        ax.set_ylabel("mean 1 + IM (bars: bootstrap 95 % interval)", fontsize=8)
        ax.grid(alpha=0.3)
        ax.legend(fontsize=6)
    fig.suptitle("Mean 1+IM at every section", fontsize=10)
    return save_figure(fig, path)


def _fig_map(result: Any, pairs: list[Any], path: Path) -> Path:
    cfg = result.config
    conv = cfg.conventions[0]
    speeds = [v * 3.6 for v in cfg.speeds]
    fig = new_figure(11.0, 0.6 + 3.6 * len(pairs))
    axes = np.atleast_2d(fig.subplots(len(pairs), 2, squeeze=False))
    fig.subplots_adjust(left=0.12, right=0.97, bottom=0.08, top=0.92, hspace=0.45, wspace=0.25)
    for i, pair in enumerate(pairs):
        view = pair_view(result, pair)
        s = view.summary[view.summary.convention == conv]
        labels = [
            _level_label(g, c)
            for g, c in s[s.speed == cfg.speeds[0]][["gd", "road_class"]].itertuples(index=False)
        ]
        for j, stat in enumerate(("mean", "p95")):
            grid = np.array(
                [
                    [float(s[(s.level == li) & (s.speed == v)][stat].iloc[0]) for v in cfg.speeds]
                    for li in range(len(cfg.levels))
                ]
            )
            ax = axes[i, j]
            im = ax.imshow(grid, origin="lower", aspect="auto", cmap="viridis")
            for (a, b), value in np.ndenumerate(grid):
                ax.text(b, a, f"{value:.2f}", ha="center", va="center", fontsize=6, color="w")
            ax.set_xticks(np.arange(len(speeds)), [f"{v:.0f}" for v in speeds], fontsize=7)
            ax.set_yticks(np.arange(len(labels)), labels, fontsize=7)
            ax.set_xlabel("speed (km/h)", fontsize=8)
            ax.set_title(f"{stat} {view.label} ({conv})", fontsize=8)
            fig.colorbar(im, ax=ax, shrink=0.9)
    fig.suptitle("1+IM over speed and roughness", fontsize=10)
    return save_figure(fig, path)
