"""Cold compile time against warm speed, for each way of building the kernel that was tried.

    python scripts/bench_compile_designs.py                       # the designs below
    python scripts/bench_compile_designs.py --designs default numpy
    python scripts/bench_compile_designs.py --source no-inlining=/tmp/tree   # another checkout

Each (design, batch) runs in a fresh Python process with its own empty ``NUMBA_CACHE_DIR`` (a
fresh install): a controlled :class:`~vbi_env.core.Simulator` (the paper's bridge and truck,
class C road) is reset, its first ``advance`` of ``--steps`` steps is timed (the compile, the
first-use stall of an env step) and then the best of later calls (warm), in ns per
crossing-step. Designs:

- ``default``: the shipped kernel (numba, ``NUMBA_OPT=3``: LLVM's full optimisation);
- ``opt2``, ``opt1``, ``opt0``: the same source at lower LLVM optimisation levels
  (``NUMBA_OPT``, numba's own setting; less optimisation compiles faster, runs slower);
- ``numpy``: no compilation at all (``solver.backend = "numpy"``, the core's numpy path);
- ``--source LABEL=DIR``: the kernel of another checkout (e.g. one whose passes are not
  force-inlined), run with ``PYTHONPATH=DIR``.

For the compiled designs numba's own record of the compile is printed beside: its whole
duration and the part spent in LLVM (the rest is numba's typing, inlining and lowering).
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile

from bench_support import load, machine

_CASE = r"""
import json, sys, time
import numpy as np
backend, batch, steps, scripts = sys.argv[1], int(sys.argv[2]), int(sys.argv[3]), sys.argv[4]
sys.path.insert(0, scripts)
from bench_support import best, make_simulator
sim = make_simulator(batch, backend=backend, moments=False)
acc = np.full(batch, 0.05)
t0 = time.perf_counter()
sim.advance(steps, accel=acc)
first = time.perf_counter() - t0
wall, _ = best(lambda: sim.advance(steps, accel=acc), calls=10, repeat=7)
timers = {}
if backend == "numba":  # numba's own record of the compile: all of it, and LLVM's part
    from vbi_env.core import kernels
    for sig in kernels._lanes.signatures:
        t = kernels._lanes.get_metadata(sig).get("timers", {})
        timers = dict(compile_s=t.get("compiler_lock"), llvm_s=t.get("llvm_lock"))
print(json.dumps(dict(first_s=first, warm_ns=wall / (batch * steps) * 1e9, **timers)))
"""

_SCRIPTS = os.path.dirname(os.path.abspath(__file__))

#: name -> (extra environment, solver backend)
DESIGNS: dict[str, tuple[dict[str, str], str]] = {
    "default": ({}, "numba"),
    "opt2": ({"NUMBA_OPT": "2"}, "numba"),
    "opt1": ({"NUMBA_OPT": "1"}, "numba"),
    "opt0": ({"NUMBA_OPT": "0"}, "numba"),
    "numpy": ({}, "numpy"),
}


def run_case(extra: dict[str, str], backend: str, batch: int, steps: int) -> dict:
    """Time one design at one batch in a fresh process with an empty numba cache."""
    with tempfile.TemporaryDirectory() as cache:
        env = dict(os.environ, NUMBA_CACHE_DIR=cache, **extra)
        out = subprocess.run(
            [sys.executable, "-c", _CASE, backend, str(batch), str(steps), _SCRIPTS],
            env=env,
            capture_output=True,
            text=True,
            check=False,
        )
    if out.returncode != 0:
        raise RuntimeError(out.stderr[-2000:])
    return json.loads(out.stdout.strip().splitlines()[-1])


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--designs", nargs="+", default=list(DESIGNS), choices=list(DESIGNS))
    p.add_argument("--source", nargs="*", default=[], metavar="LABEL=DIR")
    p.add_argument("--batch", type=int, nargs="+", default=[1, 64])
    p.add_argument("--steps", type=int, default=50, help="steps per advance (an env step's)")
    p.add_argument("--json", default=None, help="also write the rows here")
    args = p.parse_args(argv)
    designs = [(name, *DESIGNS[name]) for name in args.designs]
    for item in args.source:
        label, _, path = item.partition("=")
        extra = {"PYTHONPATH": os.path.abspath(path)}
        designs.append((label, extra, "numba"))
    print(f"{machine()}; {load()}")
    print(
        "design        batch   first advance (s)   warm (ns/crossing-step)"
        "   numba compile (s)   of it LLVM (s)"
    )
    rows = []
    for name, extra, backend in designs:
        for batch in args.batch:
            r = run_case(extra, backend, batch, args.steps)
            rows.append(dict(design=name, batch=batch, **r))
            compiled = f"{r['compile_s']:19.1f} {r['llvm_s']:16.1f}" if r.get("compile_s") else ""
            print(
                f"{name:12s} {batch:6d} {r['first_s']:19.2f} {r['warm_ns']:25.0f} {compiled}",
                flush=True,
            )
    print(load())
    if args.json:
        with open(args.json, "w") as fh:
            json.dump(dict(machine=machine(), rows=rows), fh, indent=1)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
