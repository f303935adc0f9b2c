"""Generate docs/validation.md and its figures: every validation of the simulation core.

    python scripts/make_validation_docs.py [--out docs]

Each section recomputes its numbers (nothing is copied from elsewhere): natural frequencies
and static influence lines against beam theory, the moving force against Fryba's series,
the Yang & Yau sprung mass (dt and mesh convergence, Newmark vs RK-Merson), modal reduction
against the full FE model, the batched solver against the dense reference solver, the PSD of
generated roads, the paper's bridge and truck at 10 m/s, and the rigid-body vehicles.
"""

from __future__ import annotations

import argparse
import copy
import time
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np
from scipy.signal import welch

import vbi_env
from vbi_env.core import build_bridge, build_road, build_vehicle
from vbi_env.core.actuator import LongitudinalActuator
from vbi_env.core.analytic import (
    FRYBA_BEAM,
    FRYBA_FLEXURAL_RIGIDITY,
    FRYBA_LENGTH,
    FRYBA_MASS_PER_LENGTH,
    fryba_vehicle,
    modal_crossing_deflection,
    modal_series_daf,
    natural_frequency,
    static_midspan_deflection,
)
from vbi_env.core.constants import GRAVITY
from vbi_env.core.reference import reference_crossing
from vbi_env.core.road import _grid_values
from vbi_env.study_data import reference_table


def table(headers, rows, fmt=None) -> str:
    fmt = fmt or ["{}"] * len(headers)
    out = ["| " + " | ".join(headers) + " |", "|" + "---|" * len(headers)]
    for r in rows:
        out.append("| " + " | ".join(f.format(v) for f, v in zip(fmt, r, strict=True)) + " |")
    return "\n".join(out)


class Doc:
    def __init__(self, out: Path):
        self.out = out
        self.img = out / "img"
        self.img.mkdir(parents=True, exist_ok=True)
        self.parts: list[str] = []

    def add(self, text: str) -> None:
        self.parts.append(text.strip("\n") + "\n")

    def figure(self, fig, name: str, caption: str) -> None:
        path = self.img / f"validation_{name}.png"
        fig.savefig(path, dpi=110, bbox_inches="tight")
        plt.close(fig)
        self.add(f"![{caption}](img/{path.name})\n\n*{caption}*")

    def write(self) -> Path:
        path = self.out / "validation.md"
        path.write_text("\n".join(self.parts))
        return path


# ------------------------------------------------------------------------------------------
def section_frequencies(doc: Doc) -> None:
    L, E, Imom, rho, A = 20.0, 3.0e10, 0.5, 2500.0, 1.0
    b = build_bridge(
        {
            "spans": [L],
            "youngs_modulus": E,
            "density": rho,
            "area": A,
            "second_moment": Imom,
            "element_length": 0.5,
            "damping": {"ratio": 0.0},
        }
    )
    f = b.natural_frequencies(5)
    exact = [
        (n * np.pi / L) ** 2 * np.sqrt(E * Imom / (rho * A)) / (2 * np.pi) for n in range(1, 6)
    ]
    rows = [(n + 1, exact[n], f[n], f[n] / exact[n] - 1) for n in range(5)]
    doc.add("## 1. Natural frequencies\n")
    doc.add(
        "Simply supported beam, L = 20 m, EI = 1.5e10 N m², m = 2500 kg/m, 40 Hermite elements "
        "(0.5 m). Exact: f_n = (n π / L)² √(EI/m) / 2π. Acceptance: within 0.1 %."
    )
    doc.add(
        table(
            ["mode", "exact (Hz)", "vbi_env (Hz)", "rel. error"],
            rows,
            ["{}", "{:.5f}", "{:.5f}", "{:+.2e}"],
        )
    )
    p = build_bridge("nguyen-tri-phuong")
    fp, zp = p.natural_frequencies(8), p.damping_ratios(8)
    doc.add(
        "\nThe paper's bridge (two 22.35 m spans, 1.4 m link slab, four support lines; "
        "Rayleigh damping 2.7 % on modes 1 and 2, docs/model.md §1):\n"
    )
    doc.add(
        table(
            ["mode", "f (Hz)", "damping ratio"],
            [(i + 1, fp[i], zp[i]) for i in range(8)],
            ["{}", "{:.4f}", "{:.4f}"],
        )
    )


def section_statics(doc: Doc) -> None:
    L, EI = 20.0, 1.5e10
    b = build_bridge(
        {
            "spans": [L],
            "youngs_modulus": 3e10,
            "density": 2500.0,
            "area": 1.0,
            "second_moment": 0.5,
            "element_length": 0.5,
            "damping": {"ratio": 0.0},
        }
    )
    pos = np.linspace(0, L, 401)
    il = b.influence_line(L / 2, pos)
    a = np.minimum(pos, L - pos)
    exact = a * (3 * L**2 - 4 * a**2) / (48 * EI)
    ilm = b.influence_line(5.0, pos, "bending_moment")
    exact_m = np.where(pos <= 5.0, pos * (L - 5.0) / L, 5.0 * (L - pos) / L)
    mid = b.static_deflection([L / 2], [1e5], L / 2) / (1e5 * L**3 / (48 * EI)) - 1
    doc.add("## 2. Static deflection and influence lines\n")
    doc.add(
        f"Same beam. Midspan deflection under a midspan point load: relative error {mid:+.1e} "
        f"(acceptance 0.1 %). Influence line of midspan deflection: max error "
        f"{np.abs(il - exact).max() / exact.max():.1e} of its peak; influence line of the "
        f"bending moment at x = 5 m: {np.abs(ilm - exact_m).max() / exact_m.max():.1e} of its "
        "peak (Hermite elements are exact for point loads)."
    )
    p = build_bridge("nguyen-tri-phuong")
    xs = np.linspace(0, p.length, 923)
    fig, ax = plt.subplots(1, 2, figsize=(10, 3.2))
    for x0, lab in ((11.175, "midspan 1"), (5.5875, "quarter 1"), (34.925, "midspan 2")):
        ax[0].plot(xs, p.influence_line(x0, xs) * 1e6, label=lab)
        ax[1].plot(xs, p.influence_line(x0, xs, "bending_moment"), label=lab)
    ax[0].set(xlabel="load position (m)", ylabel="deflection (µm/kN·1e3)", title="deflection IL")
    ax[1].set(xlabel="load position (m)", ylabel="M (N m / N)", title="bending-moment IL")
    for a_ in ax:
        a_.grid(alpha=0.3)
        a_.legend(fontsize=8)
    doc.figure(fig, "influence_lines", "Static influence lines of the paper's bridge")


def section_fryba(doc: Doc) -> None:
    beam = {
        "length": FRYBA_LENGTH,
        "flexural_rigidity": FRYBA_FLEXURAL_RIGIDITY,
        "mass_per_length": FRYBA_MASS_PER_LENGTH,
    }
    first_frequency = natural_frequency(1, **beam)
    force = fryba_vehicle(GRAVITY)
    ref = reference_table("fryba_moving_force")
    rows, ours = [], []
    for r in ref.itertuples():
        v = r.alpha * 2 * first_frequency * FRYBA_LENGTH
        res = vbi_env.simulate(
            FRYBA_BEAM,
            force,
            None,
            v,
            dt=(FRYBA_LENGTH / v) / 4000,
            modes=None,
            interaction=False,
            monitor=[FRYBA_LENGTH / 2],
            record=(),
        )
        own = modal_series_daf(r.alpha, **beam)
        ours.append(res.daf[0])
        rows.append((r.alpha, r.daf, own, res.daf[0], res.daf[0] / r.daf - 1))
    doc.add("## 3. Moving constant force (Frýba)\n")
    doc.add(
        "Undamped simply supported beam, one constant force, speed parameter α = v / (2 f₁ L); "
        "DAF = max midspan deflection while the force is on the beam / (P L³ / 48 EI). "
        "Reference: `vbi_env/data/fryba_moving_force.csv`, computed (not transcribed from a "
        "publication) by Frýba's exact modal series with 200 modes, rounded to 4 decimals; the "
        "test recomputes that series and checks the published single-mode maximum (1.743 at "
        "α ≈ 0.62, Frýba 1972); vbi_env: full FE, `interaction=False`, dt = L/v/4000. "
        "Acceptance: within 0.5 %."
    )
    doc.add(
        table(
            ["α", "reference", "modal series", "vbi_env", "rel. error"],
            rows,
            ["{:.2f}", "{:.4f}", "{:.5f}", "{:.5f}", "{:+.1e}"],
        )
    )
    al = np.linspace(0.02, 1.1, 80)
    fig, ax = plt.subplots(figsize=(6, 3.5))
    series = [modal_series_daf(a, **beam, n_modes=100, n_times=8001) for a in al]
    ax.plot(al, series, "-", label="modal series")
    ax.plot(ref.alpha, ref.daf, "o", label="reference table (computed, 200 modes)")
    ax.plot(ref.alpha, ours, "x", ms=9, label="vbi_env FE")
    ax.set(xlabel="α = v / (2 f₁ L)", ylabel="DAF", title="Moving force on a simply supported beam")
    ax.grid(alpha=0.3)
    ax.legend()
    doc.figure(fig, "fryba", "DAF of a moving constant force against the speed parameter")


def section_yang_yau(doc: Doc) -> None:
    case = {"bridge": "yang-yau-1997", "vehicle": "yang-yau-sprung-mass", "speed": 100 / 3.6}

    def run(**kw):
        opts = {"record": ("deflection",), "monitor": [12.5]}
        opts.update(kw)
        return vbi_env.simulate(**case, **opts)

    base = run()
    rows = []
    ref = base.max_dynamic_deflection[0, 0]
    for label, kw in (
        ("default (auto modes, dt 1 ms, 0.5 m)", {}),
        ("dt 0.5 ms", {"dt": 5e-4}),
        ("dt 0.25 ms", {"dt": 2.5e-4}),
        ("full FE", {"modes": None}),
        ("full FE, dt 0.5 ms", {"modes": None, "dt": 5e-4}),
    ):
        p = run(**kw).max_dynamic_deflection[0, 0]
        rows.append((label, p * 1e3, p / ref - 1))
    fine = vbi_env.simulate(
        {"preset": "yang-yau-1997", "element_length": 0.25},
        case["vehicle"],
        None,
        case["speed"],
        monitor=[12.5],
        record=(),
        modes=None,
    ).max_dynamic_deflection[0, 0]
    rows.append(("full FE, 0.25 m elements", fine * 1e3, fine / ref - 1))
    t0 = time.perf_counter()
    rk = run(integrator="rk-merson")
    t_rk = time.perf_counter() - t0
    p = rk.max_dynamic_deflection[0, 0]
    rows.append(("RK-Merson (rtol 1e-7)", p * 1e3, p / ref - 1))
    doc.add("## 4. Moving sprung mass (Yang & Yau 1997)\n")
    doc.add(
        "L = 25 m, E = 2.943e10 Pa, I = 2.9 m⁴, m = 2303 kg/m, M_v = 5750 kg, "
        "k_v = 1595 kN/m, v = 100 km/h, undamped. Peak midspan deflection; acceptance: halving "
        "dt or the element length changes it by < 0.05 %, Newmark and RK-Merson within 0.1 %. "
        f"(RK-Merson run time {t_rk:.1f} s.)"
    )
    doc.add(
        table(
            ["run", "peak deflection (mm)", "vs default"],
            rows,
            ["{}", "{:.5f}", "{:+.2e}"],
        )
    )
    fig, ax = plt.subplots(figsize=(6, 3.2))
    ax.plot(base.time, base.deflection[0, :, 0] * 1e3, label="Newmark")
    ax.plot(rk.time, rk.deflection[0, :, 0] * 1e3, "--", label="RK-Merson")
    st = 5750 * GRAVITY * 25**3 / (48 * 2.943e10 * 2.9)
    ax.axhline(st * 1e3, color="k", lw=0.6, ls=":", label="static, load at midspan")
    ax.set(xlabel="time (s)", ylabel="midspan deflection (mm)")
    ax.grid(alpha=0.3)
    ax.legend()
    doc.figure(fig, "yang_yau", "Midspan deflection under the moving sprung mass")


def section_modal(doc: Doc) -> None:
    rows = []
    seeds = [0, 1, 2, 3]
    for road in (None, "C"):
        full = vbi_env.simulate(road=road, seeds=seeds, modes=None, record=())
        for K in (2, 4, 6, 8, 10, 14, "auto"):
            for corr in (True, False):
                r = vbi_env.simulate(
                    road=road, seeds=seeds, modes=K, static_correction=corr, record=()
                )
                err = np.abs(r.daf / full.daf - 1).max()
                errm = np.abs(r.daf_moment[:, 0] / full.daf_moment[:, 0] - 1).max()
                rows.append((road or "smooth", f"{K} ({r.model_info['modes']})", corr, err, errm))
    doc.add("## 5. Modal reduction against the full FE model\n")
    doc.add(
        "Paper bridge and truck, 10 m/s, seeds 0–3. The full FE model is every mode (196), which "
        "is exact for Rayleigh damping. `modes='auto'` keeps the modes up to `modal_cutoff` "
        "(250 Hz); the static correction adds the quasi-static response of the dropped modes to "
        "the monitored deflection and moment (mode-acceleration method). Max relative DAF "
        "error over the seeds; acceptance for the default: 0.5 %."
    )
    doc.add(
        table(
            ["road", "modes (kept)", "static correction", "DAF error", "moment-DAF error"],
            rows,
            ["{}", "{}", "{}", "{:.1e}", "{:.1e}"],
        )
    )


def section_reference(doc: Doc) -> None:
    bridge, vehicle = build_bridge("nguyen-tri-phuong"), build_vehicle("foton-dumper")
    prof = build_road("C").sample(np.random.default_rng(0))
    t0 = time.perf_counter()
    ref = reference_crossing(bridge, vehicle, prof, 10.0, dt=1e-3, monitor=[11.175])
    t_ref = time.perf_counter() - t0
    res = vbi_env.simulate(
        profiles=[prof],
        road="C",
        modes=None,
        monitor=[11.175],
        record=("deflection", "contact_force"),
    )
    d = np.abs(res.deflection[0, :, 0] - ref.deflection[:, 0]).max() / np.abs(ref.deflection).max()
    c = np.abs(res.contact_force[0] - ref.contact_force).max() / np.abs(ref.contact_force).max()
    bound = 10.0 ** np.ceil(np.log10(max(d, c)))
    doc.add("## 6. Batched modal solver against the dense reference solver\n")
    doc.add(
        "`vbi_env.core.reference` assembles the coupled FE + vehicle matrices densely at every "
        "step in physical coordinates and solves them with Newmark (the paper's formulation, "
        f"Eqs. 10–30); it took {t_ref:.1f} s for one crossing of the paper case (class C, seed 0). "
        "The production solver (modal coordinates, first-order trapezoidal form, low-rank "
        f"coupling) with all modes agrees to better than {bound:.0e} of the peaks in the midspan "
        "deflection history and in the contact forces; DAF "
        f"{res.daf[0]:.9f} vs {ref.daf:.9f}. The residual is rounding and the road table's "
        "interpolation (exact harmonic sums in the reference, quintic Hermite on an exact grid in "
        "the solver); its digits move between machines (measured 1.4e-9 and 4.5e-9 on an Intel "
        "Xeon with OpenBLAS's SkylakeX kernels, 8.4e-9 and 4.6e-9 on an AMD EPYC with its Haswell "
        "kernels), so the bound is what is printed: the next power of ten above both."
    )


def section_roads(doc: Doc) -> None:
    doc.add("## 7. Generated road profiles\n")
    rows = []
    fig, ax = plt.subplots(1, 2, figsize=(10, 3.5))
    for k, (cfg, dx) in enumerate(
        (({"class": "C"}, 0.05), ({"gd": 256e-6, "convention": "paper-angular"}, 0.25))
    ):
        model = build_road(cfg)
        period = 2 * np.pi / (model.wavenumbers[1] - model.wavenumbers[0])
        n = int(period / dx)
        rng = np.random.default_rng(0)
        prof = [model.sample(rng) for _ in range(200)]
        r = _grid_values(prof, 0.0, dx, n)[:, 0]
        f, p = welch(r, fs=1 / dx, nperseg=n // 2, axis=-1)
        p = p.mean(axis=0)
        lo, hi = np.array(model.config.band) / (2 * np.pi if model.angular else 1.0)
        sel = (f >= lo) & (f <= hi)
        target = model.psd_cycles(f[sel])
        ax[k].loglog(f[sel], p[sel], label="Welch, 200 profiles")
        ax[k].loglog(f[sel], target, "k--", label="target")
        ax[k].set_ylim(target.min() / 5, target.max() * 5)
        ax[k].set(xlabel="n (cycle/m)", ylabel="G_d (m³)", title=str(cfg))
        ax[k].legend(fontsize=8)
        ax[k].grid(alpha=0.3, which="both")
        rows.append((str(cfg), model.variance, np.var(r, axis=1).mean() / model.variance - 1))
    doc.add(
        "Ensemble PSD (scipy.signal.welch, Hann, 200 profiles of one period) against the target; "
        "the test asserts band-averaged agreement within 10 % from 0.05 cycle/m (within 5 % "
        "above the first two bands), variance within 5 %, identical profiles for identical "
        "seeds. Variances:"
    )
    doc.add(
        table(
            ["road", "target variance (m²)", "ensemble / target − 1"],
            rows,
            ["{}", "{:.3e}", "{:+.2e}"],
        )
    )
    doc.figure(fig, "road_psd", "Ensemble PSD of generated roads against the ISO 8608 target")


def section_paper(doc: Doc) -> None:
    res = vbi_env.simulate(record=("deflection", "static_deflection"))
    lc = vbi_env.simulate(initial_state="logic-control", record=())
    lit = vbi_env.simulate(
        bridge={
            "preset": "nguyen-tri-phuong",
            "damping": {"mass_coeff": 0.01, "stiffness_coeff": 0.027},
        },
        record=(),
    )
    f = build_bridge("nguyen-tri-phuong").natural_frequencies(5)
    doc.add("## 8. The paper's bridge and truck at 10 m/s\n")
    doc.add(
        "First five natural frequencies (Hz): " + ", ".join(f"{x:.3f}" for x in f) + ".\n\n"
        "Smooth-road impact factor at the midspan of span 1:"
    )
    doc.add(
        table(
            ["case", "1 + IM"],
            [
                ("paper, Table 3 (smooth)", 1.12),
                ("vbi_env default (equilibrium start, Rayleigh 2.7 %)", res.daf[0]),
                ("literal damping reading (β = 0.01, θ = 0.027 s)", lit.daf[0]),
                ("paper's logic-control start (Eqs. 3–5)", lc.daf[0]),
            ],
            ["{}", "{:.4f}"],
        )
    )
    doc.add(
        "docs/model.md §5: with the stated parameters the crossing is quasi-static (speed "
        "parameter v/(2 f₁ L) ≈ 0.05), so the smooth-road 1 + IM is about 1.02, not 1.12; the "
        "paper's value needs an unstated ingredient such as the engine excitation or the "
        "logic-control start, whose gravity step gives the larger value above."
    )
    fig, ax = plt.subplots(figsize=(7, 3.2))
    ax.plot(res.time, res.deflection[0, :, 0] * 1e3, label="dynamic, ½ span 1")
    ax.plot(res.time, res.static_deflection[0, :, 0] * 1e3, "--", label="static, ½ span 1")
    ax.plot(res.time, res.deflection[0, :, 1] * 1e3, label="dynamic, ¼ span 1")
    ax.set(xlabel="time (s)", ylabel="deflection (mm)")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)
    doc.figure(fig, "paper_case", "Smooth-road deflection histories of span 1 (paper Fig. 7)")


def section_speed(doc: Doc) -> None:
    import subprocess
    import sys

    out = subprocess.run(
        [sys.executable, str(Path(__file__).with_name("bench_core.py")), "--repeat", "3"],
        capture_output=True,
        text=True,
        check=True,
    ).stdout
    doc.add("## 9. Speed (`scripts/bench_core.py`)\n")
    doc.add("```\n" + out.strip() + "\n```")


RIGID_PRESETS = ("foton-dumper-rigid", "two-axle-truck", "hs20-44", "five-axle-semitrailer")


def section_rigid(doc: Doc) -> None:
    """Rigid-body vehicles (docs/model.md §6): the library's static loads and modes, a
    two-axle truck on a beam against an independent modal solution, convergence, braking."""
    doc.add("## 10. Rigid-body vehicles (docs/model.md §6, docs/vehicles.md)\n")
    rows = []
    for name in RIGID_PRESETS:
        v = build_vehicle(name)
        f, z = v.natural_frequencies(), v.damping_ratios()
        rows.append(
            (
                name,
                ", ".join(f"{w / 1000:.1f}" for w in v.static_axle_loads),
                ", ".join(f"{x:.2f}" for x in f[:3]),
                ", ".join(f"{x:.2f}" for x in z[:2]),
            )
        )
    doc.add(
        "Static axle loads (kN, front to rear; statically indeterminate bodies solved from "
        "K u = f for gravity), the lowest rigid-road natural frequencies (Hz, undamped) and "
        "the damping ratios of the two lowest (body) modes. Static loads against the lever "
        "rule (two axles), an independent equilibrium of a three-axle body, free bodies of an "
        "articulated truck, modes against a Lagrange eigen-solution and the bounce-pitch "
        "closed form, and energy conservation are asserted in `tests/core/test_rigid_vehicle.py`."
    )
    doc.add(table(["preset", "axle loads", "f (Hz)", "zeta (body)"], rows))
    # a two-axle rigid truck at 20 m/s on the undamped simply supported beam
    truck = copy.deepcopy(vbi_env.presets.vehicle_preset("two-axle-truck"))
    v = build_vehicle(truck)
    beam = {"preset": "simply-supported", "damping": {"ratio": 0.0}}
    b = build_bridge(beam)
    L, EI = b.length, b.config.youngs_modulus[0] * b.config.second_moment[0]
    m_bar = b.config.density[0] * b.config.area[0]
    speed = 20.0
    res = vbi_env.simulate(beam, truck, None, speed, record=("deflection",))
    K, C = v.stiffness, v.damping
    ref = modal_crossing_deflection(
        length=L,
        flexural_rigidity=EI,
        mass_per_length=m_bar,
        n_modes=6,
        mass_matrix=v.mass_matrix,
        stiffness_matrix=K,
        damping_matrix=C,
        contact_dof=v.contact_dof,
        tyre_stiffness=v.contact_stiffness,
        tyre_damping=v.contact_damping,
        axle_offsets=v.axle_offsets,
        axle_loads=v.static_axle_loads,
        speed=speed,
        times=res.time,
    )
    static = static_midspan_deflection(
        speed * res.time[:, None] - v.axle_offsets, v.static_axle_loads, L, EI
    )
    daf_ref = ref.max() / static.max()
    peak = np.abs(res.deflection[0, :, 0] - ref).max() / ref.max()
    doc.add(
        f"**Two-axle rigid truck on a simply supported beam** (`two-axle-truck`, 20 m/s, the "
        f"`simply-supported` span undamped): DAF {res.daf[0]:.5f} against {daf_ref:.5f} from "
        f"the independent modal solution (`vbi_env/core/analytic.py`: exact beam modes, "
        f"DOP853, mode-acceleration correction), a difference of "
        f"{abs(res.daf[0] / daf_ref - 1) * 100:.3f} %; the midspan deflection histories differ "
        f"by at most {peak * 100:.3f} % of the peak."
    )
    conv = []
    for dt, element in ((1e-3, 0.5), (5e-4, 0.5), (2.5e-4, 0.5), (1e-3, 0.25), (5e-4, 0.25)):
        bridge = {**beam, "element_length": element}
        daf = vbi_env.simulate(bridge, truck, None, speed, dt=dt).daf[0]
        conv.append((f"{dt:g}", f"{element:g}", f"{daf:.6f}"))
    doc.add(table(["dt (s)", "element (m)", "DAF"], conv))
    # steady braking on a rigid road: the axle-load change against m a h / wheelbase
    a = -2.0
    K_rr, _ = v.rigid_road_matrices()
    u = np.linalg.solve(K_rr, v.known_forces(0.0, a))
    dF = -v.contact_stiffness * u[v.contact_dof]
    h = truck["body"]["cg_height"]
    expected = v.total_mass * -a * h / v.wheelbase
    doc.add(
        f"**Steady braking** at {-a:g} m/s² (`two-axle-truck`, rigid road): the pitch "
        f"dynamics' steady state moves {dF[0] / 1000:.3f} kN onto the front axle, against "
        f"m a h / wheelbase = {expected / 1000:.3f} kN (no quasi-static formula is applied to "
        "rigid bodies; the same holds in the coupled model to 0.2 %, "
        "`tests/core/test_rigid_crossing.py`)."
    )
    act = LongitudinalActuator(v.total_mass, 0.6, 0.45, np.inf, rolling_resistance=0.0)
    state = act.initial_state([20.0])
    for _ in range(100):
        state = act.step(state, -2.0, 0.0045)
    doc.add(
        f"**Actuators** (`vbi_env/core/actuator.py`): a brake step reaches "
        f"{state.acceleration[0] / -2.0 * 100:.2f} % of the request at its time constant "
        "(0.45 s, FMVSS 121); under a 2.5 Hz full-throttle/full-brake request the jerk never "
        "exceeds the limit, and a braking truck stops without reversing "
        "(`tests/core/test_actuator.py`)."
    )


def main(argv=None) -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--out", default="docs")
    p.add_argument("--skip-speed", action="store_true")
    args = p.parse_args(argv)
    doc = Doc(Path(args.out))
    doc.add(
        "# Validation of the simulation core\n\n"
        "Generated by `python scripts/make_validation_docs.py`; every number below is recomputed "
        "by that script with the installed vbi_env. The same checks run as assertions in "
        "`tests/core/`. SI units throughout."
    )
    for section in (
        section_frequencies,
        section_statics,
        section_fryba,
        section_yang_yau,
        section_modal,
        section_reference,
        section_roads,
        section_paper,
    ):
        t0 = time.perf_counter()
        section(doc)
        print(f"{section.__name__}: {time.perf_counter() - t0:.1f} s")
    if not args.skip_speed:
        section_speed(doc)
    section_rigid(doc)
    print(f"wrote {doc.write()}")


if __name__ == "__main__":
    main()
