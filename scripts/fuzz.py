"""Long fuzz run: random valid and invalid configs through ``simulate``, ``gymnasium.make`` and
``gymnasium.make_vec`` of every id, v0 and v1 (+ a few steps with random, also invalid,
actions, and resets with random, also invalid, options: the v1 ids' road, payload and initial
speed pins, one value or one per sub-env).

Only two outcomes are allowed: finite results, or the validation ``ValueError`` naming the
field (a refused reset option: naming the option). Every other outcome is a failure; they are
printed and written to the summary.

    python scripts/fuzz.py --seed 1 --count 3000 --out results/fuzz.json
    python scripts/fuzz.py --count 400 --targets make:vbi/SpeedControl-v1,make_vec:vbi/Braking-v1

The cases and their classification are :mod:`vbi_env.fuzz` (shared with the bounded fuzz test).
"""

from __future__ import annotations

import argparse
import collections
import json
import time
from pathlib import Path

from vbi_env import fuzz


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawTextHelpFormatter)
    ap.add_argument("--seed", type=int, default=0, help="seed of the case generator")
    ap.add_argument("--count", type=int, default=2000, help="number of cases")
    ap.add_argument("--steps", type=int, default=4, help="env steps per env case")
    ap.add_argument("--p-mutate", type=float, default=0.6, help="probability of mutating a case")
    ap.add_argument(
        "--targets",
        default="all",
        help="comma-separated subset of: " + ", ".join(fuzz.TARGETS),
    )
    ap.add_argument("--time-limit", type=float, default=30.0, help="s per case (0: none)")
    ap.add_argument(
        "--memory-limit", type=float, default=4.0, help="GiB of address space (0: no limit)"
    )
    ap.add_argument("--backend", default=None, help="force the solver backend of every case")
    ap.add_argument("--out", type=Path, default=None, help="JSON summary file")
    ap.add_argument("--quiet", action="store_true")
    args = ap.parse_args(argv)
    if args.memory_limit:
        import resource

        limit = int(args.memory_limit * 2**30)
        resource.setrlimit(resource.RLIMIT_AS, (limit, resource.getrlimit(resource.RLIMIT_AS)[1]))
    targets = fuzz.TARGETS if args.targets == "all" else tuple(args.targets.split(","))
    fuzz.warm_up()
    counts: collections.Counter = collections.Counter()
    failures: list[dict] = []
    valid_rejections: collections.Counter = collections.Counter()
    t0 = time.perf_counter()
    done: collections.Counter = collections.Counter()

    def on_case(case: fuzz.Case, outcome: fuzz.Outcome) -> None:
        counts[(case.target, "valid" if case.valid else "mutated", outcome.kind)] += 1
        done.update(
            steps=outcome.steps,
            invalid_actions=outcome.invalid_actions,
            pinned_resets=outcome.pinned_resets,
            invalid_options=outcome.invalid_options,
        )
        n = sum(counts.values())
        if case.valid and outcome.kind == "rejected":
            valid_rejections[outcome.detail.split(" is not allowed")[0][:60]] += 1
        if outcome.kind == "failure":
            failures.append(
                {
                    "target": case.target,
                    "mutations": case.mutations,
                    "seed": case.seed,
                    "kwargs": repr(case.kwargs)[:2000],
                    "detail": outcome.detail,
                }
            )
            if not args.quiet:
                print(f"FAIL #{n} {case.target} {case.mutations}: {outcome.detail}", flush=True)
        if not args.quiet and n % 100 == 0:
            el = time.perf_counter() - t0
            print(f"{n} cases, {len(failures)} failures, {el:.0f} s", flush=True)

    fuzz.fuzz(
        args.count,
        args.seed,
        targets,
        p_mutate=args.p_mutate,
        n_steps=args.steps,
        on_case=on_case,
        time_limit=args.time_limit or None,
        backend=args.backend,
    )
    elapsed = time.perf_counter() - t0
    by_kind = collections.Counter()
    for (_, _, kind), n in counts.items():
        by_kind[kind] += n
    summary = {
        "seed": args.seed,
        "count": args.count,
        "elapsed_s": round(elapsed, 1),
        "outcomes": dict(by_kind),
        "env_steps": done["steps"],
        "invalid_actions_rejected": done["invalid_actions"],
        "resets_with_pins": done["pinned_resets"],
        "invalid_options_rejected": done["invalid_options"],
        "by_target": {f"{t} / {v} / {k}": n for (t, v, k), n in sorted(counts.items())},
        "valid_cases_rejected_by_field": dict(valid_rejections.most_common()),
        "failures": failures,
    }
    print(
        f"{args.count} cases in {elapsed:.0f} s: "
        + ", ".join(f"{k} {n}" for k, n in sorted(by_kind.items()))
        + f"; {done['steps']} env steps, {done['invalid_actions']} invalid actions rejected, "
        + f"{done['pinned_resets']} resets with pins, "
        + f"{done['invalid_options']} invalid options rejected"
    )
    for key, n in sorted(summary["by_target"].items()):
        print(f"  {key}: {n}")
    if args.out is not None:
        args.out.parent.mkdir(parents=True, exist_ok=True)
        args.out.write_text(json.dumps(summary, indent=2))
    return 1 if failures else 0


if __name__ == "__main__":
    raise SystemExit(main())
