"""Rendering a study's results: the printed summary table, Markdown tables and ``report.md``.

A leaf of the study package: it renders a :class:`~vbi_env.study.result.StudyResult` (read
through its attributes ``config``, ``summary``, ``runs``) and runs nothing.
``scripts/make_paper_reproduction.py`` builds ``docs/paper_reproduction.md`` from these tables.
"""

from __future__ import annotations

import dataclasses
import math
from pathlib import Path
from typing import Any

import numpy as np

from vbi_env.config import DampingConfig
from vbi_env.core import build_bridge, build_model
from vbi_env.study.codes import code_values
from vbi_env.study.confidence import BOOTSTRAP_RESAMPLES, profiles_for_mean
from vbi_env.study.figures import EXTRA_FIGURES, FIGURES, fit_label, fit_mean_curve
from vbi_env.study.values import speed_label

__all__ = [
    "DAMPING_SENSITIVITY",
    "DAMPING_SENSITIVITY_COMMAND",
    "markdown_table",
    "skewness",
    "summary_table",
    "write_report",
]

#: The command that measured :data:`DAMPING_SENSITIVITY` (25 s on two busy cores).
DAMPING_SENSITIVITY_COMMAND = (
    "python examples/own_bridge.py --study paper-table3 --compare-damping 1 3 --profiles 100 "
    "--level 128e-6 --level 512e-6 --level 2048e-6"
)
#: Measured on the paper's bridge (paper-table3, FOTON truck, 10 m/s, 100 profiles, seeds
#: 0..99): the change of 1+IM when the Rayleigh damping's 2.7 % is matched on modes 1 and 3
#: instead of 1 and 2. Per group of sections, at S_r = 128, 512, 2048 x 1e-6 m³: the largest
#: change of the mean and of the p95 over the group's sections (b - a, signed).
DAMPING_SENSITIVITY: tuple[tuple[str, tuple[tuple[float, float], ...]], ...] = (
    ("deflection, midspans", ((0.000, 0.000), (0.000, 0.001), (0.001, 0.002))),
    ("deflection, link-slab middle", ((0.001, 0.003), (0.003, 0.013), (0.006, 0.008))),
    ("moment, midspans", ((0.000, 0.000), (0.000, 0.003), (0.001, 0.002))),
    ("moment, link slab (start, middle, end)", ((0.001, 0.003), (0.003, 0.013), (0.006, 0.021))),
    ("moment, beside the interior supports", ((0.006, 0.015), (0.012, 0.042), (0.022, 0.085))),
)


def _num(v: Any, digits: int = 3) -> str:
    if v is None or (isinstance(v, float) and math.isnan(v)):
        return "–"
    return f"{float(v):.{digits}f}"


def summary_table(result: Any) -> str:
    """Render the compact text table: one line per convention x level x speed.

    Our statistics of 1+IM on the left, the paper's Table 3 on the right (where the study
    asks for it, ``paper_reference``).

    Parameters
    ----------
    result : StudyResult
        The study's results.

    Returns
    -------
    str
        A title line, the table and notes on lift-off and failed crossings.
    """
    s = result.summary
    several = len(result.config.pairs) > 1
    paper = result.config.paper_reference
    lines = []
    head = (
        (f"{'response':<11}{'point':<16}" if several else "")
        + f"{'convention':<14}{'class':<7}{'S_r 1e-6 m³':>12} {'speed':>20}{'n':>5}"
        f"{'mean':>8}{'max':>7}{'min':>7}{'std':>7}"
        + (f"  │{'paper':>7}{'max':>7}{'min':>7}{'std':>7}" if paper else "")
    )
    lines.append(head)
    lines.append("─" * len(head))
    for r in s.itertuples(index=False):
        lines.append(
            (f"{r.response:<11}{r.point:<16}" if several else "")
            + f"{r.convention:<14}{r.road_class:<7}{r.gd * 1e6:>12g} {speed_label(r.speed):>20}"
            f"{r.n:>5}{_num(r.mean):>8}{_num(r.max):>7}{_num(r.min):>7}{_num(r.std):>7}"
            + (
                f"  │{_num(r.paper_mean):>7}{_num(r.paper_max):>7}{_num(r.paper_min):>7}"
                f"{_num(r.paper_std):>7}"
                if paper
                else ""
            )
        )
    first = s[(s.response == s.response.iloc[0]) & (s.point == s.point.iloc[0])] if len(s) else s
    failed = int(first.failed.sum())
    lifted = int(first.lift_off.sum())
    cfg = result.config
    what = "every response at every section" if several else "1+IM at the primary point"
    title = f"vbi-study {cfg.name}: {what}, {cfg.describe().split(': ', 1)[1]}"
    notes = []
    if lifted:
        notes.append(f"{lifted} crossing(s) with tyre lift-off")
    if failed:
        notes.append(f"{failed} crossing(s) failed numerically (left out of the statistics)")
    return "\n".join([title, *lines, *notes])


def markdown_table(summary: Any, paper: bool = True, extra: tuple[str, ...] = ()) -> str:
    """Render the summary as a Markdown table (ours beside the paper's Table 3).

    Parameters
    ----------
    summary : pandas.DataFrame
        Summary rows (columns :data:`~vbi_env.study.summary.SUMMARY_COLUMNS`).
    paper : bool
        Add the paper's mean, max, min and std.
    extra : tuple of str
        More columns: a summary column, ``"lift-off"``, ``"(max−min)/std"`` or
        ``"paper (max−min)/std"``.

    Returns
    -------
    str
        The Markdown table.
    """
    cols = ["convention", "S_r (1e-6 m³)", "class", "speed", "n", "mean", "max", "min", "std"]
    cols += list(extra)
    if paper:
        cols += ["paper mean", "paper max", "paper min", "paper std"]
    out = ["| " + " | ".join(cols) + " |", "|" + "---|" * len(cols)]
    for r in summary.itertuples(index=False):
        cells = [
            r.convention,
            f"{r.gd * 1e6:g}",
            r.road_class,
            speed_label(r.speed),
            str(r.n),
            _num(r.mean),
            _num(r.max),
            _num(r.min),
            _num(r.std),
        ]
        for key in extra:
            cells.append(_extra(r, key))
        if paper:
            cells += [_num(r.paper_mean), _num(r.paper_max), _num(r.paper_min), _num(r.paper_std)]
        out.append("| " + " | ".join(cells) + " |")
    return "\n".join(out)


def _extra(r: Any, key: str) -> str:
    if key == "(max−min)/std":
        return _num((r.max - r.min) / r.std if r.std and r.std > 0 else math.nan, 2)
    if key == "paper (max−min)/std":
        ok = r.paper_std and not math.isnan(r.paper_std) and r.paper_std > 0
        return _num((r.paper_max - r.paper_min) / r.paper_std if ok else math.nan, 2)
    if key == "lift-off":
        return str(r.lift_off)
    return _num(getattr(r, key))


def skewness(x: np.ndarray) -> float:
    """Sample skewness (adjusted Fisher-Pearson).

    Parameters
    ----------
    x : numpy.ndarray
        Samples.

    Returns
    -------
    float
        The skewness; NaN below 3 values or with zero spread.
    """
    x = np.asarray(x, dtype=float)
    n = len(x)
    if n < 3:
        return math.nan
    d = x - x.mean()
    m2 = np.mean(d**2)
    if m2 <= 0:
        return math.nan
    g1 = np.mean(d**3) / m2**1.5
    return float(g1 * math.sqrt(n * (n - 1)) / (n - 2))


def _pair_rows(summary: Any, pair: Any) -> Any:
    return summary[(summary.response == pair.response) & (summary.point == pair.point)]


def _ci(value: float, lo: float, hi: float, digits: int = 3) -> str:
    if value is None or (isinstance(value, float) and math.isnan(value)):
        return "–"
    return f"{_num(value, digits)} [{_num(lo, digits)}, {_num(hi, digits)}]"


def _first_pairs(config: Any) -> list[Any]:
    out: dict[str, Any] = {}
    for p in config.pairs:
        out.setdefault(p.response, p)
    return list(out.values())


def _pair_label(pair: Any) -> str:
    what = "1+IM" if pair.response == "deflection" else "1+IM of the bending moment"
    return f"{what} at the {pair.section.where} (`{pair.point}`, x = {pair.section.x:.4g} m)"


def _sections_table(result: Any) -> list[str]:
    """Every response at every section: mean, std and p95 with their intervals."""
    out = [
        "| response | section | x (m) | convention | class | speed | n | mean [95 % CI] | "
        "std [95 % CI] | p95 [95 % CI] |",
        "|---|---|---|---|---|---|---|---|---|---|",
    ]
    for r in result.summary.itertuples(index=False):
        out.append(
            f"| {r.response} | {r.point} | {r.x:.4g} | {r.convention} | {r.road_class} | "
            f"{speed_label(r.speed)} | {r.n} | {_ci(r.mean, r.mean_lo, r.mean_hi)} | "
            f"{_ci(r.std, r.std_lo, r.std_hi)} | {_ci(r.p95, r.p95_lo, r.p95_hi)} |"
        )
    return out


def _confidence_lines(result: Any) -> list[str]:
    pair = result.config.pairs[0]
    out = [
        "## How sure the numbers are",
        "",
        f"{_pair_label(pair)}: every statistic with its 95 % percentile-bootstrap interval "
        f"({BOOTSTRAP_RESAMPLES} resamples of the crossings, fixed seed), and the profiles a "
        "95 % interval of ±0.01 on the mean needs, (1.96 s / 0.01)². `summary.csv` holds the "
        "intervals of every response and section (`mean_lo` … `p95_hi`); Fig. 12 shows the "
        "mean and p95 of the first n profiles against n.",
        "",
        "| convention | class | speed | n | mean [95 % CI] | std [95 % CI] | p95 [95 % CI] | "
        "profiles for ±0.01 |",
        "|---|---|---|---|---|---|---|---|",
    ]
    for r in _pair_rows(result.summary, pair).itertuples(index=False):
        need = profiles_for_mean(r.std)
        out.append(
            f"| {r.convention} | {r.road_class} | {speed_label(r.speed)} | {r.n} | "
            f"{_ci(r.mean, r.mean_lo, r.mean_hi)} | {_ci(r.std, r.std_lo, r.std_hi)} | "
            f"{_ci(r.p95, r.p95_lo, r.p95_hi)} | {'–' if math.isnan(need) else f'{need:.0f}'} |"
        )
    return [*out, ""]


def _codes_lines(result: Any) -> list[str]:
    cfg = result.config
    f1 = cfg.first_frequency
    codes = code_values(f1)
    out = [
        "## Beside the design codes",
        "",
        f"The bridge's first natural frequency f1 = {f1:.3f} Hz. Each code's impact allowance "
        "as 1 + IM (docs/study.md gives the sources):",
        "",
        "| code | clause | applies to | 1 + IM | verified |",
        "|---|---|---|---|---|",
        *(
            f"| {c.code} | {c.clause} | {c.applies} | {c.value:.3f} | "
            f"{'yes' if c.verified else '**no**'} |"
            for c in codes
        ),
        "",
        "EN 1991-2's road load models LM1 and LM2 include their dynamic amplification in the "
        "characteristic loads: there is no separate factor to set beside these numbers (its "
        "φ_fat applies to fatigue from recorded traffic). The TCVN 11823-3 value is not "
        "verified against the standard's text. A code's allowance goes with its own design "
        "loads; here it is set beside R_D / R_S of the study's truck.",
        "",
    ]
    for pair in _first_pairs(cfg):
        sel = result.codes[
            (result.codes.response == pair.response) & (result.codes.point == pair.point)
        ]
        out += [
            f"P(1+IM > code value), {_pair_label(pair)}; in brackets the Wilson 95 % interval "
            "(`codes.csv` has every section and the bootstrap interval too):",
            "",
            "| convention | class | speed | " + " | ".join(c.key for c in codes) + " |",
            "|---|---|---|" + "---|" * len(codes),
        ]
        for _, g in sel.groupby(["convention", "level", "speed"], sort=False):
            r0 = g.iloc[0]
            cells = []
            for c in codes:
                q = g[g.code == c.key].iloc[0]
                cells.append(_ci(q.p_exceed, q.wilson_lo, q.wilson_hi, 2))
            out.append(
                f"| {r0.convention} | {r0.road_class} | {speed_label(r0.speed)} | "
                + " | ".join(cells)
                + " |"
            )
        out.append("")
    return out


def _map_lines(result: Any) -> list[str]:
    """Mean (p95) of 1+IM over the speed x roughness grid, per response (first section)."""
    cfg = result.config
    if len(cfg.speeds) < 2 or len(cfg.levels) < 2:
        return []
    out = ["## Speed × roughness", ""]
    for pair in _first_pairs(cfg):
        rows = _pair_rows(result.summary, pair)
        for conv in cfg.conventions:
            sel = rows[rows.convention == conv]
            out += [
                f"Mean (p95) of {_pair_label(pair)}, {conv} convention:",
                "",
                "| S_r (1e-6 m³) | class | "
                + " | ".join(speed_label(v) for v in cfg.speeds)
                + " |",
                "|---|---|" + "---|" * len(cfg.speeds),
            ]
            for li, gd in enumerate(cfg.levels):
                cells = []
                for v in cfg.speeds:
                    r = sel[(sel.level == li) & (sel.speed == v)].iloc[0]
                    cells.append(f"{_num(r['mean'])} ({_num(r['p95'])})")
                label = sel[sel.level == li].road_class.iloc[0]
                out.append(f"| {gd * 1e6:g} | {label} | " + " | ".join(cells) + " |")
            out.append("")
    return out


def _damping_lines(result: Any) -> list[str]:
    """Render the modal damping ratios under two anchorings and the measured sensitivity.

    Only for a study that reports moments: the higher modes, which the Rayleigh anchoring
    damps differently, weigh more in a bending moment than in a deflection.
    """
    cfg = result.config
    if "moment" not in cfg.responses:
        return []
    bridge = build_model(cfg.base_env().get("bridge")).bridge
    damping = bridge.config.damping
    n = min(8, len(bridge.natural_frequencies()))
    freqs, zeta = bridge.natural_frequencies(n), bridge.damping_ratios(n)
    out = ["## Damping and the moments' impact factors", ""]
    if damping.ratio is None or damping.ratio == 0.0:
        what = "no damping" if damping.ratio == 0.0 else "Rayleigh damping given by coefficients"
        out += [f"The deck has {what}; its modal damping ratios:", ""]
        out += ["| mode | f (Hz) | ζ |", "|---|---|---|"]
        out += [
            f"| {i + 1} | {f:.2f} | {z:.4f} |"
            for i, (f, z) in enumerate(zip(freqs, zeta, strict=True))
        ]
    else:
        own = list(damping.modes)
        alt = [1, 3] if own != [1, 3] else [1, 2]
        other = dataclasses.replace(
            bridge.config, damping=DampingConfig(ratio=damping.ratio, modes=tuple(alt))
        )
        zeta_alt = build_bridge(other).damping_ratios(n)
        out += [
            "The deck's Rayleigh damping, C = a M + b K, is matched to "
            f"{damping.ratio * 100:.1f} % on modes {own[0]} and {own[1]}; its stiffness part "
            "damps the higher modes more. "
            "A bending moment takes more of the higher modes than a deflection does (a mode's "
            "curvature grows as the square of its wavenumber), so the moments' 1+IM depends "
            f"more on this choice. The modal damping ratios of this bridge, and with the same "
            f"ratio matched on modes {alt[0]} and {alt[1]} instead:",
            "",
            f"| mode | f (Hz) | ζ, modes {own} (this study) | ζ, modes {alt} |",
            "|---|---|---|---|",
            *(
                f"| {i + 1} | {f:.2f} | {z:.4f} | {za:.4f} |"
                for i, (f, z, za) in enumerate(zip(freqs, zeta, zeta_alt, strict=True))
            ),
        ]
    out += [
        "",
        "Measured on the paper's bridge (`paper-table3`: two 22.35 m spans and a link slab, "
        "the FOTON truck, 10 m/s, 100 profiles; ζ = 12.1 % at 39.4 Hz with the default "
        "anchoring on modes 1 and 2, 5.1 % with modes 1 and 3): the change of 1+IM from "
        "anchoring on modes 1 and 3, the largest over each group of sections, mean (p95):",
        "",
        "| sections | " + " | ".join(f"S_r = {g:g}e-6 m³" for g in (128, 512, 2048)) + " |",
        "|---|---|---|---|",
        *(
            f"| {what} | " + " | ".join(f"{m:+.3f} ({p:+.3f})" for m, p in cells) + " |"
            for what, cells in DAMPING_SENSITIVITY
        ),
        "",
        "The same crossings (seeds) under both anchorings: the 95 % interval of a change of "
        "the mean is at most ±0.007 (paired differences). The moments beside the interior "
        "supports move most; the midspans' moments and every deflection hardly move. On a "
        "deck of n equal spans the first n modes are one family (close frequencies), so the "
        "anchoring that corresponds to the paper's modes 1 and 3 is modes 1 and n + 1. "
        f"Command: `{DAMPING_SENSITIVITY_COMMAND}`; for this bridge, run the study's TOML "
        "through `examples/own_bridge.py --study FILE.toml --compare-damping 1 3` "
        "(docs/engineering.md, *Damping*).",
        "",
    ]
    return out


def write_report(result: Any, out: Path) -> Path:
    """Write ``report.md`` (config, summaries, confidence, design codes, figures) into ``out``.

    Parameters
    ----------
    result : StudyResult
        The study's results.
    out : pathlib.Path
        The folder (the figures already written there are linked).

    Returns
    -------
    pathlib.Path
        The path of ``report.md``.
    """
    cfg = result.config
    out = Path(out)
    first = cfg.pairs[0]
    main = _pair_rows(result.summary, first)
    lines = [f"# vbi-study: {cfg.name}", ""]
    if cfg.description:
        lines += [cfg.description, ""]
    lines += [
        f"- Study hash `{cfg.hash}`; {cfg.describe()}.",
        f"- Levels S_r = G_d(n0): {', '.join(f'{g * 1e6:g}' for g in cfg.levels)} × 1e-6 m³; "
        f"conventions: {', '.join(cfg.conventions)}; speeds: "
        f"{', '.join(speed_label(v) for v in cfg.speeds)}.",
        f"- Responses: {', '.join(cfg.responses)}, at "
        f"{', '.join(f'`{s.name}` (x = {s.x:.4g} m)' for s in cfg.sections)}; each with its own "
        "static reference R_S, all from the same crossings.",
        "- Common random numbers: profile j uses seed "
        f"{cfg.seed} + j at every level, convention and speed (same phases, amplitudes scale "
        "with sqrt(S_r)).",
        f"- Env overrides (`vbi/Crossing-v0`): {f'`{dict(cfg.env)}`' if cfg.env else 'none'}; "
        + (
            f"traffic `{list(cfg.traffic)}`: every crossing is one row of a batched "
            "`vbi_env.simulate(traffic=...)` call (docs/model.md §13)."
            if cfg.traffic
            else "every crossing is one episode of a native vector-env rollout."
        ),
        "- Files: `runs.csv` (one row per crossing, with its seed and chunk), `summary.csv` "
        "(one row per response × section × convention × level × speed), `codes.csv` "
        "(P(1+IM > each code value)), `study.json` (config and hash).",
        "",
    ]
    if first.primary and cfg.paper_reference:
        lines += [
            "## 1+IM at the primary monitored point (midspan of span 1) beside the paper's Table 3",
        ]
    elif first.primary:
        lines += ["## 1+IM at the primary monitored point (midspan of span 1)"]
    else:
        lines += [f"## {_pair_label(first)}"]
    lines += [
        "",
        markdown_table(main, paper=cfg.paper_reference, extra=("median", "p95", "lift-off")),
        "",
        "std uses ddof = 1."
        + (
            " The paper's columns are filled where it has the same S_r at 10 m/s (its Table 3)."
            if cfg.paper_reference
            else ""
        ),
        "",
    ]
    fits = []
    for conv in cfg.conventions:
        for v in cfg.speeds:
            s = main[(main.convention == conv) & (main.speed == v)]
            coef = fit_mean_curve(s.gd.to_numpy(), s["mean"].to_numpy())
            if coef is not None:
                fits.append(f"- {conv}, {speed_label(v)}: mean 1+IM ≈ {fit_label(coef)}")
    if fits:
        lines += ["Fitted curves (x = S_r in 1e-6 m³):", "", *fits, ""]
    if len(cfg.pairs) > 1:
        lines += ["## Every response at every section", "", *_sections_table(result), ""]
    lines += _map_lines(result)
    lines += _confidence_lines(result)
    lines += _codes_lines(result)
    lines += _damping_lines(result)
    lines += ["## Figures", ""]
    captions = {
        "fig5": "Road profiles at the paper's site road, S_r = 256e-6 m³ (paper Fig. 5)",
        "fig7": "Static and dynamic deflection at ¼ and ½ of span 1, smooth road and the "
        "site road (paper Fig. 7)",
        "fig10": "1+IM per profile for each level (paper Fig. 10)",
        "fig11": "Mean 1+IM against roughness with a fitted curve (paper Fig. 11)",
        "map": "Mean and p95 of 1+IM over speed and roughness",
        "convergence": "Mean and p95 of the first n profiles against n (convergence)",
        "codes": "1+IM per road class beside the design codes, and P(1+IM > code value)",
        "sections": "Mean 1+IM at every section",
    }
    names = [(captions[k], n) for k, n in FIGURES.items()]
    for pair in _first_pairs(cfg)[1:]:
        for key in ("fig10", "fig11"):
            names.append(
                (
                    f"{captions[key]}: {pair.response}",
                    FIGURES[key].replace(".png", f"_{pair.response}.png"),
                )
            )
    names += [(captions[k], n) for k, n in EXTRA_FIGURES.items()]
    for caption, name in names:
        if (out / name).exists():
            lines += [f"![{caption}]({name})", "", f"*{caption}*", ""]
    lines += [
        "## Replaying a crossing",
        "",
        "Every row of `runs.csv` names its seed: `vbi_env.simulate(seeds=[seed], road={'gd': gd,"
        " 'convention': convention}, speed=speed, ...)` or a `vbi/Crossing-v0` env reset with "
        "that seed reproduce it (to rounding); `vbi_env.study.replay(config, row)` reruns its "
        "chunk and reproduces it bit for bit under the same BLAS thread setting (else to 1e-7 "
        "relative).",
        "",
    ]
    path = out / "report.md"
    path.write_text("\n".join(lines), encoding="utf-8")
    return path
