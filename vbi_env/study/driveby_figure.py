"""The drive-by baseline's figure: the first frequency a vehicle sees against the FE value.

matplotlib (Agg) is imported only when the figure is drawn.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from pathlib import Path
from typing import Any

__all__ = ["FIGURE_NAME", "make_driveby_figure"]

FIGURE_NAME = "fig_driveby_f1.png"


def make_driveby_figure(
    rows: Sequence[dict[str, Any]], out: Path, channel: str = "body"
) -> Path | None:
    """Draw the baseline: estimated against FE first frequency, by severity; the errors.

    Top row, one panel per vehicle, on the smoothest road: the FE f1 of each scenario (black;
    solid at the last damage location, dashed at the others) and the estimates of ``channel``
    at each speed (markers, error bars +- the resolution) against the severity. Bottom row:
    |f_est - f1| of every cell per channel and road class, with each speed's resolution
    (dotted; a cell without a peak in the band is drawn at 10 Hz).

    Parameters
    ----------
    rows : sequence of dict
        :data:`~vbi_env.study.driveby_analysis.BASELINE_COLUMNS` rows.
    out : pathlib.Path
        Folder to write ``fig_driveby_f1.png`` into.
    channel : str
        The channel drawn.

    Returns
    -------
    pathlib.Path or None
        The figure (None when no row has that channel).
    """
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    every = list(rows)
    rows = [r for r in every if r["channel"] == channel]
    if not rows:
        return None
    vehicles = list(dict.fromkeys(r["vehicle"] for r in rows))
    speeds = sorted({r["speed"] for r in rows})
    roads = list(dict.fromkeys(r["road_class"] for r in sorted(every, key=lambda r: r["gd"])))
    channels = list(dict.fromkeys(r["channel"] for r in every))
    smooth = min(r["gd"] for r in rows)
    fractions = sorted({r["damage_fraction"] for r in rows if not math.isnan(r["damage_fraction"])})
    cmap = plt.get_cmap("viridis")
    colors = cmap([0.15 + 0.7 * i / max(1, len(speeds) - 1) for i in range(len(speeds))])
    road_colors = plt.get_cmap("plasma")(
        [0.1 + 0.7 * i / max(1, len(roads) - 1) for i in range(len(roads))]
    )
    fig, axes = plt.subplots(2, len(vehicles), figsize=(5.2 * len(vehicles), 7.5), squeeze=False)
    for col, vehicle in enumerate(vehicles):
        ax = axes[0, col]
        mine = [r for r in rows if r["vehicle"] == vehicle and r["gd"] == smooth]
        for k, frac in enumerate(fractions or [math.nan]):
            last = k == len(fractions) - 1 or not fractions
            at = sorted(
                (r for r in mine if r["damage_fraction"] == frac or (last and r["severity"] == 0)),
                key=lambda r: r["severity"],
            )
            fe = sorted(
                {(r["severity"], r["f1_fe"]) for r in mine if r["severity"] == 0}
                | {(r["severity"], r["f1_fe"]) for r in at}
            )
            ax.plot(
                *zip(*fe, strict=True),
                "k-" if last else "k--",
                lw=1.2,
                label=f"FE f1, zone at {frac:g} L",
            )
            for j, v in enumerate(speeds):
                pts = [r for r in at if r["speed"] == v]
                if not pts:
                    continue
                ax.errorbar(
                    [r["severity"] + 0.004 * (j - (len(speeds) - 1) / 2) for r in pts],
                    [r["f_est"] for r in pts],
                    yerr=[r["resolution"] for r in pts],
                    fmt="o" if last else "s",
                    mfc=colors[j] if last else "none",
                    color=colors[j],
                    ms=5,
                    capsize=2,
                    label=f"{v:g} m/s" + ("" if last else f", {frac:g} L"),
                )
        road = mine[0]["road_class"] if mine else ""
        ax.set_title(f"{vehicle}, {road} road, {channel} channel")
        ax.set_xlabel("stiffness reduction r of the zone (-)")
        ax.set_ylabel("first frequency (Hz); bars: +- resolution")
        ax.legend(fontsize=7)
        ax.grid(alpha=0.3)
        ax = axes[1, col]
        for i, road in enumerate(roads):
            for c, ch in enumerate(channels):
                pts = [
                    r
                    for r in every
                    if r["vehicle"] == vehicle and r["road_class"] == road and r["channel"] == ch
                ]
                ax.semilogy(
                    [c + 0.1 * (i - (len(roads) - 1) / 2)] * len(pts),
                    [max(abs(r["error"]), 1e-3) if math.isfinite(r["error"]) else 10 for r in pts],
                    "o",
                    color=road_colors[i],
                    ms=4,
                    alpha=0.8,
                    label=f"road {road}" if c == 0 else None,
                )
        for j, v in enumerate(speeds):
            res = [r["resolution"] for r in every if r["vehicle"] == vehicle and r["speed"] == v]
            if res:
                ax.axhline(min(res), color=colors[j], ls=":", lw=1, label=f"resolution {v:g} m/s")
        ax.set_xticks(range(len(channels)), channels)
        ax.set_xlabel("channel")
        ax.set_ylabel("|f_est - f1_FE| (Hz)")
        ax.legend(fontsize=7)
        ax.grid(alpha=0.3, which="both")
    fig.tight_layout()
    path = Path(out) / FIGURE_NAME
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path
