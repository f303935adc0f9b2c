"""The v1 suite's figures: DAF against travel time per row (a Pareto view) and the training
runs' learning curves."""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np

__all__ = ["learning_curves", "plot_learning_curves_v1", "plot_pareto_v1"]


def plot_pareto_v1(path: str | Path, rows: Sequence[Mapping[str, Any]]) -> None:
    """Mean DAF against mean travel time (s) of every summary row, one panel per task.

    Rows with ``road == "all"`` are drawn (references as open markers, scored policies
    filled, one colour per observation mode); the figure is written to ``path`` (PNG).
    """
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    shown = [r for r in rows if r["road"] == "all"]
    tasks = list(dict.fromkeys(r["task"] for r in shown))
    fig, axes = plt.subplots(1, max(1, len(tasks)), figsize=(5.5 * max(1, len(tasks)), 4.2))
    axes = axes if hasattr(axes, "__len__") else [axes]
    colours = {"full": "tab:blue", "onboard": "tab:orange", "preview": "tab:green", "any": "black"}
    for ax, task in zip(axes, tasks, strict=False):
        for r in (r for r in shown if r["task"] == task):
            ref = r["observation"] == "any"
            ax.plot(
                r["travel_time_mean"],
                r["daf_mean"],
                "o" if not ref else "s",
                mfc="none" if ref else colours.get(r["observation"], "grey"),
                mec=colours.get(r["observation"], "grey"),
            )
            ax.annotate(
                f"{r['policy']} ({r['observation']})",
                (r["travel_time_mean"], r["daf_mean"]),
                fontsize=7,
                xytext=(3, 3),
                textcoords="offset points",
            )
        ax.set_xlabel("mean travel time (s)")
        ax.set_ylabel("mean DAF (midspan, span 1)")
        ax.set_title(task)
        ax.grid(alpha=0.3)
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)


def learning_curves(
    records: Sequence[Mapping[str, Any]],
) -> dict[tuple[str, str, str], tuple[np.ndarray, np.ndarray]]:
    """The validation learning curves of training records, grouped by run kind.

    Parameters
    ----------
    records : sequence of mapping
        ``scripts/train_v1.py`` run records (their ``task``, ``algo``, ``observation`` and
        ``learning_curve``: points of ``env_steps`` and ``score_mean``).

    Returns
    -------
    dict
        ``{(task, algo, observation): (steps, scores)}``: ``steps`` (P,) the env steps of the
        first run's evaluation points, ``scores`` (S, P) each seed's mean validation score
        interpolated linearly onto them (seeds in the order given).
    """
    groups: dict[tuple[str, str, str], list[Mapping[str, Any]]] = {}
    for r in records:
        groups.setdefault((r["task"], r["algo"], r["observation"]), []).append(r)
    out = {}
    for key, runs in groups.items():
        steps = np.array([p["env_steps"] for p in runs[0]["learning_curve"]], dtype=float)
        scores = np.array(
            [
                np.interp(
                    steps,
                    [p["env_steps"] for p in run["learning_curve"]],
                    [p["score_mean"] for p in run["learning_curve"]],
                )
                for run in runs
            ]
        )
        out[key] = (steps, scores)
    return out


def plot_learning_curves_v1(path: str | Path, records: Sequence[Mapping[str, Any]]) -> None:
    """Validation score against env steps of every training run, one panel per task.

    Each (algorithm, observation) is drawn as its median over seeds with the band between the
    lowest and highest seed (:func:`learning_curves`); the score is 0 at the best single
    constant speed and 1 at the oracle (agents.scores). The y axis is symmetric-logarithmic
    beyond |score| = 1, since untrained policies score far below 0. Written to ``path`` (PNG).
    """
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    curves = learning_curves(records)
    tasks = list(dict.fromkeys(task for task, _, _ in curves))
    fig, axes = plt.subplots(1, max(1, len(tasks)), figsize=(5.5 * max(1, len(tasks)), 4.2))
    axes = axes if hasattr(axes, "__len__") else [axes]
    for ax, task in zip(axes, tasks, strict=False):
        for (t, algo, obs), (steps, scores) in curves.items():
            if t != task:
                continue
            label = f"{algo} ({obs}, {scores.shape[0]} seeds)"
            line = ax.plot(steps, np.median(scores, axis=0), label=label)[0]
            ax.fill_between(
                steps, scores.min(axis=0), scores.max(axis=0), color=line.get_color(), alpha=0.2
            )
        ax.axhline(0.0, color="black", lw=0.8, ls="--")
        ax.axhline(1.0, color="black", lw=0.8, ls=":")
        ax.set_yscale("symlog", linthresh=1.0)
        ax.set_xlabel("env steps")
        ax.set_ylabel("validation score (0 constant speed, 1 oracle)")
        ax.set_title(task)
        ax.grid(alpha=0.3)
        ax.legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)


def plot_learning_curves_v2(path: str | Path, records: Sequence[Mapping[str, Any]]) -> None:
    """The v2 learned runs' validation return against training, one panel per (task, kind).

    ``records``: run records of :mod:`agents.policy_search` (``curve`` of ``train_episodes``
    and ``validation_return``; their best-constant reference ``reference.validation_return``)
    and of :mod:`agents.training` (``learning_curve`` of ``env_steps`` and ``return_mean``).
    Each run is one line (x: training episodes of the search, env steps of the RL run; y: mean
    validation return), the best single constant speed on the same validation episodes dashed
    where the record holds it. Written to ``path`` (PNG).
    """
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    panels: dict[tuple[str, str], list[Mapping[str, Any]]] = {}
    for r in records:
        kind = "CMA-ES" if "curve" in r else str(r.get("algo", "rl")).upper()
        panels.setdefault((r["task"], kind), []).append(r)
    keys = sorted(panels)
    fig, axes = plt.subplots(1, max(1, len(keys)), figsize=(4.6 * max(1, len(keys)), 3.8))
    axes = axes if hasattr(axes, "__len__") else [axes]
    colours = {"full": "tab:blue", "onboard": "tab:orange", "preview": "tab:green"}
    for ax, key in zip(axes, keys, strict=False):
        for r in panels[key]:
            points = r.get("curve") or r.get("learning_curve") or []
            y = [p.get("validation_return", p.get("return_mean")) for p in points]
            x = [p.get("train_episodes", p.get("env_steps")) for p in points]
            ax.plot(
                x,
                y,
                color=colours.get(r["observation"], "grey"),
                lw=0.9,
                label=f"{r['observation']} s{r['seed']}",
            )
            ref = r.get("reference", {}).get("validation_return")
            if ref is not None:
                ax.axhline(ref, color="black", lw=0.8, ls="--")
        ax.set_xlabel("training episodes" if key[1] == "CMA-ES" else "env steps")
        ax.set_ylabel("mean validation return")
        ax.set_title(f"{key[0]}: {key[1]}")
        ax.grid(alpha=0.3)
        ax.legend(fontsize=6, ncol=2)
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)
