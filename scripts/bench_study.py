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
``--repeat`` times (``vbi_env.study.report.time_env_and_core``, which the docs use too).
Prints the best and median of each and the overhead ratio env / core (best over best; and the
median of the per-repetition ratios). Then, unless ``--no-cli``, the wall time of the whole
command ``vbi-study --preset paper-table3 --out TMP`` in a fresh process (imports, 600
crossings, CSV files, figures, report) and of the quick study.

    python scripts/bench_study.py [--repeat 5] [--preset paper-table3] [--json out.json]
"""

from __future__ import annotations

import argparse
import json
import subprocess
import sys
import tempfile
import time

from bench_support import load, machine

from vbi_env.study import plan_chunks, preset
from vbi_env.study.report import time_env_and_core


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
    args = p.parse_args(argv)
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
