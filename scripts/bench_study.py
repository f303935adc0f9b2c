"""Cost of the Monte Carlo study through the environments against the core, in one command.

Times, in this process and on this machine (issue #4, "Acceptance"):

  1. env path: ``vbi_env.study.run_study(preset, out=None, figures=False)`` -- the study's
     own code path: for every chunk (a paper level, 100 crossings) a native vector env of
     ``vbi/Crossing-v0`` is built (the env cache is cleared before each repetition, so
     construction is counted), reset with the chunk's seeds and stepped to the end; then the
     summary statistics;
  2. core direct: the same crossings (same chunks, same seeds, same config) through
     ``vbi_env.simulate(..., seeds=chunk_seeds, record=())``, one call per chunk;

both with one BLAS thread (the study's default; ``--threads``), alternating which goes first,
``--repeat`` times (:func:`time_env_and_core`, which ``scripts/make_paper_reproduction.py``
uses too).
Prints the best and median of each and the overhead ratio env / core (best over best; and the
median of the per-repetition ratios). Then, unless ``--no-cli``, the wall time of the whole
command ``vbi-study --preset paper-table3 --out TMP`` in a fresh process (imports, 600
crossings, CSV files, figures, report) and of the quick study.

``--responses`` times the study with every response (deflection and bending moment at the
standard sections, ``responses = ["deflection", "moment"]``) against the deflection-only study
(the primary point), same crossings, both through :func:`~vbi_env.study.run_study`
(:func:`time_responses`; issue target: all <= 1.5x deflection-only).

``--platoons`` times the ``platoon`` preset's crossings instead (:func:`time_platoons`): each
platoon's study (one to three FOTON trucks, docs/model.md §10) at ``--platoon-profiles``
profiles per cell through the study's own path (vector-env rollouts, numpy backend), after a
one-profile warm-up (model build); the wall time per crossing of each platoon and of the
preset's mix.

    python scripts/bench_study.py [--repeat 5] [--preset paper-table3] [--json out.json]
    python scripts/bench_study.py --responses [--repeat 5] [--preset paper-table3]
    python scripts/bench_study.py --platoons [--platoon-profiles 10] [--json out.json]
"""

from __future__ import annotations

import argparse
import json
import statistics
import subprocess
import sys
import tempfile
import time
from typing import Any

import numpy as np
from bench_support import load, machine

from vbi_env.core import simulate
from vbi_env.study import plan_chunks, preset, run_study
from vbi_env.study.chunks import blas_threads, clear_env_cache
from vbi_env.study.config import coerce_config


def time_env_and_core(config: Any, repeat: int = 3, threads: int = 1) -> dict[str, Any]:
    """Wall times of a study through the env path and through the core, and their ratio.

    The env path is :func:`~vbi_env.study.run_study` with the vector-env cache cleared before
    each repetition (so construction counts); the core path runs the same crossings through
    ``vbi_env.simulate`` called once per chunk (same seeds, same config). The order of the two
    alternates; both run with ``threads`` BLAS threads.

    Parameters
    ----------
    config : StudyConfig, str, path or dict
        The study.
    repeat : int
        Repetitions of each.
    threads : int
        BLAS threads.

    Returns
    -------
    dict
        ``env_s``/``core_s`` (s, per repetition), their best and median, the ratios env /
        core (best over best; median of the per-repetition ratios), ``crossings`` and
        ``max_daf_difference`` (largest |daf env - daf core|).
    """
    cfg = coerce_config(config)
    chunks = plan_chunks(cfg)

    def env() -> tuple[float, np.ndarray]:
        clear_env_cache()
        t0 = time.perf_counter()
        res = run_study(cfg, progress=False, figures=False, threads=threads)
        return time.perf_counter() - t0, res.runs.daf.to_numpy()

    def core() -> tuple[float, np.ndarray]:
        t0 = time.perf_counter()
        out = []
        with blas_threads(threads):
            for c in chunks:
                kw = cfg.core_kwargs(c.convention, c.gd, c.speed)
                out.append(simulate(**kw, seeds=list(c.seeds), record=()).daf)
        return time.perf_counter() - t0, np.concatenate(out)

    small = cfg.replace(profiles=min(2, cfg.profiles))  # warm-up: models, kernels
    run_study(small, progress=False, figures=False, threads=threads)
    env_t, core_t, ratios, diff = [], [], [], 0.0
    for rep in range(repeat):
        (te, de), (tc, dc) = (env(), core()) if rep % 2 == 0 else reversed((core(), env()))
        env_t.append(te)
        core_t.append(tc)
        ratios.append(te / tc)
        diff = max(diff, float(np.max(np.abs(de - dc))))
    return {
        "crossings": cfg.n_crossings,
        "env_s": env_t,
        "core_s": core_t,
        "env_best_s": min(env_t),
        "core_best_s": min(core_t),
        "env_median_s": statistics.median(env_t),
        "core_median_s": statistics.median(core_t),
        "overhead_best_over_best": min(env_t) / min(core_t),
        "overhead_median_ratio": statistics.median(ratios),
        "max_daf_difference": diff,
    }


def time_platoons(
    config: Any = "platoon", profiles: int = 10, repeat: int = 1, threads: int = 1
) -> dict[str, Any]:
    """Wall time per crossing of each platoon of a study with ``study.platoons``.

    Parameters
    ----------
    config : StudyConfig, str, path or dict
        A study with platoons (default: the ``platoon`` preset).
    profiles : int
        Profiles per cell of each timed run (fewer than the preset's: a small, quick sample).
    repeat : int
        Repetitions of each run (the best counts).
    threads : int
        BLAS threads.

    Returns
    -------
    dict
        ``platoons``: per platoon its label, crossings, best wall time (s) and time per
        crossing (s); ``per_crossing_s``: the mix's total time over its crossings.
    """
    cfg = coerce_config(config)
    rows = []
    for label, sub in cfg.platoon_studies():
        small = sub.replace(profiles=min(profiles, sub.profiles))
        run_study(small.replace(profiles=1), progress=False, figures=False, threads=threads)
        best = float("inf")
        for _ in range(repeat):
            clear_env_cache()
            t0 = time.perf_counter()
            run_study(small, progress=False, figures=False, threads=threads)
            best = min(best, time.perf_counter() - t0)
        n = small.n_crossings
        rows.append({"platoon": label, "crossings": n, "best_s": best, "per_crossing_s": best / n})
    total_s = sum(r["best_s"] for r in rows)
    total_n = sum(r["crossings"] for r in rows)
    return {"platoons": rows, "crossings": total_n, "per_crossing_s": total_s / total_n}


def time_responses(config: Any, repeat: int = 3, threads: int = 1) -> dict[str, Any]:
    """Wall times of a study with every response against the deflection-only study.

    Both run the same crossings through :func:`~vbi_env.study.run_study` (env cache cleared
    before each, figures off), alternating which goes first, ``repeat`` times each.

    Returns
    -------
    dict
        ``deflection_s`` and ``all_s`` (s, per repetition), their best, the ratio of the bests
        and the median of the per-repetition ratios (all / deflection-only), ``crossings``,
        the number of summary rows of each.
    """
    cfg = coerce_config(config)
    variants = {
        "deflection": cfg.replace(responses=("deflection",)),
        "all": cfg.replace(responses=("deflection", "moment")),
    }
    rows = {}

    def run(name: str) -> float:
        clear_env_cache()
        t0 = time.perf_counter()
        res = run_study(variants[name], progress=False, figures=False, threads=threads)
        rows[name] = len(res.summary)
        return time.perf_counter() - t0

    for v in variants.values():  # warm-up: models, kernels
        run_study(v.replace(profiles=min(2, v.profiles)), progress=False, figures=False)
    times: dict[str, list[float]] = {"deflection": [], "all": []}
    for rep in range(repeat):
        for name in ("deflection", "all") if rep % 2 == 0 else ("all", "deflection"):
            times[name].append(run(name))
    ratios = [a / d for a, d in zip(times["all"], times["deflection"], strict=True)]
    return {
        "crossings": cfg.n_crossings,
        "deflection_s": times["deflection"],
        "all_s": times["all"],
        "deflection_best_s": min(times["deflection"]),
        "all_best_s": min(times["all"]),
        "all_over_deflection_best": min(times["all"]) / min(times["deflection"]),
        "all_over_deflection_median": statistics.median(ratios),
        "summary_rows": rows,
    }


def _responses_main(args) -> dict:
    cfg = preset(args.preset)
    print(f"machine: {machine()}; {load()}")
    print(f"study: {cfg.describe()}")
    t = time_responses(cfg, args.repeat, args.threads)
    for rep, (d, a) in enumerate(zip(t["deflection_s"], t["all_s"], strict=True)):
        print(
            f"  rep {rep}: deflection only {d:6.3f} s, all responses {a:6.3f} s, ratio {a / d:.3f}"
        )
    print(
        f"all responses / deflection only ({t['crossings']} crossings; summary rows "
        f"{t['summary_rows']['all']} against {t['summary_rows']['deflection']}): "
        f"{t['all_over_deflection_best']:.3f} (best / best), "
        f"{t['all_over_deflection_median']:.3f} (median of ratios)  (target <= 1.5)"
    )
    print(load())
    return {"machine": machine(), "study": cfg.describe(), "threads": args.threads, **t}


def _platoon_main(args) -> dict:
    cfg = preset(args.platoon_preset)
    print(f"machine: {machine()}; {load()}")
    print(f"study: {cfg.describe()}; timed at {args.platoon_profiles} profile(s) per cell")
    t = time_platoons(cfg, args.platoon_profiles, args.repeat, args.threads)
    for r in t["platoons"]:
        print(
            f"  {r['platoon']:<24} {r['crossings']:4d} crossings {r['best_s']:8.2f} s  "
            f"{r['per_crossing_s']:.3f} s per crossing"
        )
    print(
        f"{args.platoon_preset}: {t['per_crossing_s']:.3f} s per crossing over the preset's mix "
        f"({t['crossings']} crossings; the full preset: {cfg.n_crossings})"
    )
    print(load())
    return {"machine": machine(), "study": cfg.describe(), "threads": args.threads, **t}


def time_cli(args: list[str], repeat: int) -> float:
    best = float("inf")
    for _ in range(repeat):
        with tempfile.TemporaryDirectory() as tmp:
            t0 = time.perf_counter()
            subprocess.run(
                [
                    sys.executable,
                    "-m",
                    "vbi_env.study.cli",
                    *args,
                    "--out",
                    f"{tmp}/out",
                    "--no-progress",
                ],
                check=True,
                stdout=subprocess.DEVNULL,
            )
            best = min(best, time.perf_counter() - t0)
    return best


def main(argv=None) -> dict:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--preset", default="paper-table3")
    p.add_argument("--repeat", type=int, default=5, help="repetitions (best and median shown)")
    p.add_argument("--threads", type=int, default=1, help="BLAS threads (default 1)")
    p.add_argument("--no-cli", action="store_true", help="skip the end-to-end command timings")
    p.add_argument("--cli-repeat", type=int, default=2)
    p.add_argument("--json", help="also write the figures to this JSON file")
    p.add_argument("--platoons", action="store_true", help="time the platoon preset instead")
    p.add_argument(
        "--responses", action="store_true", help="time every response against deflection only"
    )
    p.add_argument("--platoon-preset", default="platoon")
    p.add_argument("--platoon-profiles", type=int, default=10, help="profiles per cell")
    args = p.parse_args(argv)
    if args.platoons or args.responses:
        out = _platoon_main(args) if args.platoons else _responses_main(args)
        if args.json:
            with open(args.json, "w") as fh:
                json.dump(out, fh, indent=2)
        return out
    cfg = preset(args.preset)
    print(f"machine: {machine()}; {load()}")
    print(f"study: {cfg.describe()}; {len(plan_chunks(cfg))} chunks (vector-env rollouts)")
    t = time_env_and_core(cfg, repeat=args.repeat, threads=args.threads)
    for rep, (te, tc) in enumerate(zip(t["env_s"], t["core_s"], strict=True)):
        print(f"  rep {rep}: env {te:6.3f} s, core {tc:6.3f} s, ratio {te / tc:5.3f}")
    out = {"machine": machine(), "study": cfg.describe(), "threads": args.threads, **t}
    print(f"max |daf env - daf core| = {t['max_daf_difference']:.1e}")
    print(
        f"env path    (run_study, {cfg.n_crossings} crossings): best {t['env_best_s']:.3f} s, "
        f"median {t['env_median_s']:.3f} s  (target <= 5 s)"
    )
    print(
        f"core direct (simulate, same chunks and seeds)  : best {t['core_best_s']:.3f} s, "
        f"median {t['core_median_s']:.3f} s"
    )
    print(
        f"overhead env / core: {t['overhead_best_over_best']:.3f} (best / best), "
        f"{t['overhead_median_ratio']:.3f} (median of ratios)  (target <= 1.20)"
    )
    if not args.no_cli:
        full = time_cli(["--preset", args.preset], args.cli_repeat)
        quick = time_cli(["--preset", args.preset, "--quick"], args.cli_repeat)
        out["cli_full_s"], out["cli_quick_s"] = full, quick
        print(
            f"vbi-study --preset {args.preset} --out TMP (fresh process, files and figures): "
            f"{full:.2f} s wall (best of {args.cli_repeat})"
        )
        print(
            f"vbi-study --preset {args.preset} --quick --out TMP                         : "
            f"{quick:.2f} s wall"
        )
    print(load())
    if args.json:
        with open(args.json, "w") as fh:
            json.dump(out, fh, indent=2)
    return out


if __name__ == "__main__":
    main()
