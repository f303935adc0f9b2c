"""Time the compiled Newmark kernel (numba) per crossing-step.

    python scripts/bench_kernel.py                  # batches 1 and 64, 50 steps per call
    python scripts/bench_kernel.py --batch 1 8 64 256 --repeat 9
    python scripts/bench_kernel.py --compile        # first-call compile time (empty cache)
    python scripts/bench_kernel.py --cores          # can two threads share vector work here?
    python scripts/bench_kernel.py --vehicle foton-dumper foton-dumper-rigid   # side by side
    python scripts/bench_kernel.py --library        # each rigid-body preset against its twin
    python scripts/bench_kernel.py --library --batch 64 --rounds 5
    python scripts/bench_kernel.py --vehicle-step   # the vehicle step alone, dense vs blocks

For each vehicle (``--vehicle``, presets; default the paper's truck) and batch: a controlled
:class:`~vbi_env.core.Simulator` (class C road, the default bridge, ``backend="numba"``), its
axles on the deck, and one call of ``--steps`` steps repeated. Several vehicles in one command
compare their costs on the same machine state (a rigid-body vehicle against the
independent-axle truck with as many axles). Reported per crossing-step: the bare kernel on one
thread (best wall time and its thread CPU time), the same with the deflection-only outputs
the envs use (``Simulator(moments=False)``), the kernel on ``kernels.THREADS`` threads (best
wall time; forced, whatever :data:`~vbi_env.core.kernels.THREAD_WORK` says) and the whole
``Simulator.advance``. The machine may be shared: the load average is printed with the
figures, and the best of ``--repeat`` runs of ``--calls`` calls is taken.

``--library`` times every rigid-body preset of the vehicle library beside its independent-axle
twin (:func:`independent_twin`: the same axles, spacing and static axle loads, each axle's
share of the body carried by its own body mass), row after row in one command, and prints the
rigid-body vehicle's cost per crossing-step as a ratio of its twin's: the median and range over
``--rounds`` rounds of all pairs (on a shared machine a pair's two rows can meet different
loads; the rounds show how far that moves a ratio).

``--cores`` measures what a second thread adds on this machine, apart from the kernel: the
speed-up of two threads over one on two equal pieces of (a) throughput-bound vector code
(an L1-resident multiply-add sweep) and (b) a latency-bound scalar chain. Two independent
cores give ~2 on both; two hyperthreads of one core (as a VM's vCPUs may be) give ~2 on (b)
only, since they share the core's vector units.
"""

from __future__ import annotations

import argparse
import os
import subprocess
import sys
import tempfile
import time

import numpy as np
from bench_support import best, load, machine, make_simulator

from vbi_env import build_vehicle, presets
from vbi_env.core import kernels
from vbi_env.core.plan import build_model
from vbi_env.core.simulator import Simulator


def independent_twin(preset: str) -> dict:
    """An independent-axle vehicle with the axles, spacing and static loads of a rigid one.

    :meth:`~vbi_env.core.RigidBodyVehicle.independent_axle_table`: both vehicles load the deck
    alike, so the kernel's costs per crossing-step of a rigid-body vehicle and of independent
    axles compare for the same number of axles.
    """
    return build_vehicle(preset).independent_axle_table()


def kernel_call(sim: Simulator, steps: int):
    """The arguments of the kernel call that ``sim.advance(steps)`` makes."""
    captured = {}
    real = kernels.newmark_kernel

    def grab(*args, **kw):
        captured["args"] = args
        real(*args, **kw)

    kernels.newmark_kernel = grab
    try:
        sim.advance(steps, accel=np.full(sim.batch, 0.1))
    finally:
        kernels.newmark_kernel = real
    return captured["args"]


def compile_times() -> None:
    """First-call times of a one-lane and a wide batch in fresh processes (empty cache)."""
    code = (
        "import time, numpy as np, sys; sys.path.insert(0, {path!r}); "
        "import bench_support as bs; sim = bs.make_simulator({batch}); t = time.perf_counter(); "
        "sim.advance(50, accel=np.zeros({batch})); print(time.perf_counter() - t)"
    )
    with tempfile.TemporaryDirectory() as cache:
        env = dict(os.environ, NUMBA_CACHE_DIR=cache)
        for batch in (1, 64):
            for what in ("compile", "cache load"):
                src = code.format(path=os.path.dirname(__file__), batch=batch)
                out = subprocess.run(
                    [sys.executable, "-c", src], env=env, capture_output=True, text=True
                )
                print(f"batch {batch:3d} first call ({what}): {float(out.stdout):6.2f} s")


def core_scaling(repeat: int) -> None:
    """Print the two-thread speed-ups of throughput-bound vector and latency-bound scalar work."""
    import threading

    import numba

    @numba.njit(nogil=True, fastmath=True, cache=False)
    def sweep(a, reps):  # independent multiply-adds over lanes: vector units' throughput
        for _ in range(reps):
            for i in range(a.shape[0]):
                a[i] = a[i] * 0.999999 + 1e-7
        return a[0]

    @numba.njit(nogil=True, cache=False)
    def chain(n):  # one dependent multiply-add chain: latency, not throughput
        x = 1.0
        for _ in range(n):
            x = x * 1.0000001 + 1e-9
        return x

    pieces = {
        "vector (throughput)": (sweep, [(np.ones(2048), 200_000), (np.ones(2048), 200_000)]),
        "scalar (latency)": (chain, [(20_000_000,), (20_000_000,)]),
    }
    sweep(np.ones(8), 1), chain(1)  # compile
    print("two threads against one on two equal pieces of work (best of runs):")
    for name, (fn, work) in pieces.items():
        serial = parallel = np.inf
        for _ in range(repeat):
            t0 = time.perf_counter()
            for w in work:
                fn(*w)
            serial = min(serial, time.perf_counter() - t0)
            threads = [threading.Thread(target=fn, args=w) for w in work]
            t0 = time.perf_counter()
            for t in threads:
                t.start()
            for t in threads:
                t.join()
            parallel = min(parallel, time.perf_counter() - t0)
        print(
            f"  {name:20s} one {serial * 1e3:6.1f} ms, two {parallel * 1e3:6.1f} ms: "
            f"speed-up {serial / parallel:4.2f}"
        )


def vehicle_step_times(reps: int = 20000) -> None:
    """The vehicle step alone: each rigid-body preset's dense block against its twin's blocks.

    Both solves (``kernels._vehicle_solve_dense``, ``kernels._vehicle_solve``) run ``reps``
    times on one block of :data:`~vbi_env.core.kernels.LANES` lanes of a workspace with random
    states (the contact rows restored before each solve, so that nothing grows), inside a
    compiled loop; best of five, in ns per crossing-step.
    """
    import numba

    fm = kernels._FASTMATH

    @numba.njit(inline="always")
    def restore(lay, n, nl, AB, AB0):  # the contact system's rows, as the step before sets them
        RHS, EG, NP = lay[0][6], lay[0][14], nl + kernels.ROW_PAD
        AB[RHS * NP : (RHS + n) * NP] = AB0[RHS * NP : (RHS + n) * NP]
        AB[EG * NP : (EG + 2 * n * n) * NP] = AB0[EG * NP : (EG + 2 * n * n) * NP]

    @numba.njit(fastmath=fm, error_model="numpy")
    def dense(reps, lane_t, S, dphi, dgam, dgv, dcz, dby, dbt, dbf, a0, kc, cc, W, AB, AB0):
        nl, n = len(lane_t), len(W)
        lay = (kernels._a_rows(n), kernels._i_rows(n), kernels._m_cf(n))
        for _ in range(reps):
            restore(lay, n, nl, AB, AB0)
            kernels._vehicle_solve_dense(
                lay, n, nl, S, dphi, dgam, dgv, dcz, dby, dbt, dbf, a0, kc, cc, W, 1.0, AB
            )

    @numba.njit(fastmath=fm, error_model="numpy")
    def blocks(reps, lane_t, phi4, gb4, gv4, kb4, cs, tb, ibm, a0, kc, cc, W, AB, AB0):
        nl, n = len(lane_t), len(W)
        lay = (kernels._a_rows(n), kernels._i_rows(n), kernels._m_cf(n))
        for _ in range(reps):
            restore(lay, n, nl, AB, AB0)
            kernels._vehicle_solve(
                lay, n, nl, phi4, gb4, gv4, kb4, cs, tb, ibm, a0, kc, cc, W, 1.0, AB
            )

    lane_t = (0,) * kernels.LANES

    def timed(fn, args, AB0):
        fn(1, lane_t, *args, AB0.copy(), AB0)  # compile
        best_s = np.inf
        for _ in range(5):
            AB = AB0.copy()
            t0 = time.perf_counter()
            fn(reps, lane_t, *args, AB, AB0)
            best_s = min(best_s, time.perf_counter() - t0)
        return best_s / reps / kernels.LANES * 1e9

    print("vehicle step alone, 32 lanes [ns/crossing-step]: rigid-body dense block, its twin's")
    for name in (k for k, v in presets.VEHICLE_PRESETS.items() if "body" in v):
        r = kernels.model_arrays(build_model(None, name, {"backend": "numba"}))
        b = kernels.model_arrays(build_model(None, independent_twin(name), {"backend": "numba"}))
        n = len(r[19])
        NP = kernels.LANES + kernels.ROW_PAD
        AB0 = np.random.default_rng(0).normal(size=kernels._a_rows(n)[-1] * NP) * 1e-3
        EG = kernels._a_rows(n)[14]
        AB0[EG * NP : (EG + n * n) * NP] = 1e-4  # the bridge's small share of (I - E G)
        td = timed(dense, (*r[26:34], *r[16:20]), AB0)
        tb = timed(blocks, (*b[9:20],), AB0)
        print(f"{name:22s} {td:8.1f} {tb:8.1f}   difference {td - tb:6.1f}", flush=True)


def time_row(veh, B: int, args) -> tuple[float, ...]:
    """Time one vehicle (a preset name or a table) at batch B; print and return its row.

    Returns the seconds per crossing-step: the kernel on one thread (wall, thread CPU), with
    the deflection-only outputs, on the kernel's threads, and the whole ``Simulator.advance``.
    """
    sim = make_simulator(B, modes=args.modes, vehicle=veh)
    call = kernel_call(sim, args.steps)
    cs = B * args.steps
    w1, c1 = best(
        lambda call=call: kernels.newmark_kernel(*call, threads=1), args.calls, args.repeat
    )
    lean = make_simulator(B, modes=args.modes, moments=False, vehicle=veh)
    call_d = kernel_call(lean, args.steps)
    wd, _ = best(
        lambda call=call_d: kernels.newmark_kernel(*call, threads=1), args.calls, args.repeat
    )
    limit, kernels.THREAD_WORK = kernels.THREAD_WORK, 0.0
    try:
        wt, _ = best(lambda call=call: kernels.newmark_kernel(*call), args.calls, args.repeat)
    finally:
        kernels.THREAD_WORK = limit
    acc = np.zeros(B)
    sim = make_simulator(B, modes=args.modes, vehicle=veh)
    wa, _ = best(
        lambda sim=sim, acc=acc: sim.advance(args.steps, accel=acc), args.calls, args.repeat
    )
    label = veh if isinstance(veh, str) else veh.get("name", "table")
    print(
        f"{label:31s} {B:6d} {w1 / cs * 1e9:16.0f} {c1 / cs * 1e9:6.0f} {wd / cs * 1e9:17.0f} "
        f"{wt / cs * 1e9:15.0f} {wa / cs * 1e9:15.0f}",
        flush=True,
    )
    return tuple(x / cs for x in (w1, c1, wd, wt, wa))


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--batch", type=int, nargs="+", default=[1, 64])
    p.add_argument("--steps", type=int, default=50)
    p.add_argument("--calls", type=int, default=20)
    p.add_argument("--repeat", type=int, default=7)
    p.add_argument("--modes", type=int, default=None, help="bridge modes (default: auto)")
    p.add_argument("--vehicle", nargs="+", default=["foton-dumper"], help="vehicle presets to time")
    p.add_argument(
        "--library",
        action="store_true",
        help="every rigid-body preset against its independent-axle twin, with ratios",
    )
    p.add_argument("--rounds", type=int, default=3, help="--library: rounds of all pairs")
    p.add_argument(
        "--vehicle-step",
        action="store_true",
        help="the vehicle step alone: rigid-body dense blocks against their twins' blocks",
    )
    p.add_argument("--compile", action="store_true", help="time compilation instead")
    p.add_argument("--cores", action="store_true", help="two-thread speed-ups of this machine")
    args = p.parse_args(argv)
    print(f"{machine()}; {load()}; kernel threads {kernels.THREADS}")
    if args.compile:
        compile_times()
        return 0
    if args.cores:
        core_scaling(args.repeat)
        return 0
    if args.vehicle_step:
        vehicle_step_times()
        return 0
    head = (
        "vehicle                          batch   1 thread: wall  (cpu)   deflection only"
        "   threads: wall   advance: wall   [ns/crossing-step]"
    )
    print(head)
    if args.library:
        rigid = [k for k, v in presets.VEHICLE_PRESETS.items() if "body" in v]
        ratios: dict[tuple[str, int], list[tuple[float, float, float]]] = {}
        for _ in range(args.rounds):  # rounds alternate the pairs: the machine may drift
            for B in args.batch:
                for name in rigid:
                    twin = time_row(independent_twin(name), B, args)
                    own = time_row(name, B, args)
                    ratios.setdefault((name, B), []).append(
                        (own[0] / twin[0], own[2] / twin[2], own[4] / twin[4])
                    )
        print(
            "rigid-body preset against its independent-axle twin: ratio of ns/crossing-step, "
            f"median [min, max] over {args.rounds} round(s)"
        )
        print("preset                  batch   kernel 1 thread      deflection only      advance")
        for (name, B), rs in ratios.items():
            cols = []
            for k in range(3):
                x = np.array([r[k] for r in rs])
                cols.append(f"{np.median(x):5.2f} [{x.min():.2f}, {x.max():.2f}]")
            print(f"{name:22s} {B:6d}   " + "   ".join(cols))
    else:
        for B, veh in ((B, veh) for B in args.batch for veh in args.vehicle):
            time_row(veh, B, args)
    print(load())
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
