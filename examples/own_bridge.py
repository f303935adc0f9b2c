"""Your own bridge, step by step: a three-span continuous deck under a five-axle truck.

The Python form of ``examples/three_span_study.toml`` and of the tutorial in
``docs/engineering.md``: from the drawing of the deck's cross-section to the impact factors
of deflection and bending moment at the sections an engineer checks.

    python examples/own_bridge.py --out results/three_span            # the study (300 crossings)
    python examples/own_bridge.py --profiles 2 --level A --speed 10    # a quick look
    python examples/own_bridge.py --compare-damping 1 3 --profiles 100 --level C
    python examples/own_bridge.py --study paper-table3 --compare-damping 1 3 --level 512e-6
    python examples/own_bridge.py --compare-vehicles --level C --speed 20 --profiles 100

Steps (each a function below):

1. :func:`section_properties`: area and second moment of area of the cross-section drawn as
   rectangles; :func:`bridge_config`: three 20 m spans of it, continuous over the interior
   supports (``link_slab=True``: simply supported spans joined by link slabs instead).
2. :func:`independent_axle_truck`: the library's five-axle tractor-semitrailer
   (``five-axle-semitrailer``, a rigid-body vehicle) as five independent two-mass axles with
   its static axle loads, the vehicle model the study's ``vbi/Crossing-v0`` takes.
3. :func:`study_config`: the study (roads, speeds, responses, sections), the same study as the
   TOML file (same hash).
4. :func:`compare_damping`: the same study with the Rayleigh damping anchored on two other
   modes, the moment impact factors side by side.
5. :func:`compare_vehicle_models`: the library's rigid-body truck itself (through
   :func:`vbi_env.simulate`) against its independent-axle form, on the same roads.
"""

from __future__ import annotations

import argparse
import copy
import math
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

import vbi_env
from vbi_env.study import StudyConfig, load_config, parse_speed, preset, run_study
from vbi_env.study.sections import standard_sections

#: The cross-section of one traffic lane's strip of the deck, as drawn: two precast I-girders
#: (their flanges and webs side by side, widths summed) under a 4.0 m wide, 0.20 m deck slab.
#: Each rectangle is (width, depth, height of its bottom above the soffit), m.
DECK_RECTANGLES: tuple[tuple[float, float, float], ...] = (
    (2 * 0.60, 0.20, 0.00),  # bottom flanges
    (2 * 0.18, 0.65, 0.20),  # webs
    (2 * 0.60, 0.15, 0.85),  # top flanges
    (4.00, 0.20, 1.00),  # deck slab
)
#: Concrete: Young's modulus (Pa) and density (kg/m³) of reinforced concrete.
YOUNGS_MODULUS = 36e9
CONCRETE_DENSITY = 2500.0
#: Surfacing carried by the strip but adding no stiffness: 75 mm of asphalt over 4.0 m at
#: 2300 kg/m³ (kg/m).
SURFACING_MASS = 0.075 * 4.0 * 2300.0
SPANS = (20.0, 20.0, 20.0)
#: The library vehicle the study's truck is built from (docs/vehicles.md).
LIBRARY_TRUCK = "five-axle-semitrailer"
#: The study of examples/three_span_study.toml.
LEVELS: tuple[Any, ...] = ("A", "B", "C")
SPEEDS: tuple[Any, ...] = ("36 km/h", "72 km/h")
PROFILES = 50


def _sig(x: float, digits: int = 4) -> float:
    """Round to ``digits`` significant digits (the value written in the TOML file)."""
    return float(f"{x:.{digits}g}")


def section_properties(
    rectangles: Sequence[tuple[float, float, float]],
) -> tuple[float, float, float]:
    """Area, second moment of area and centroid height of a section made of rectangles.

    Parameters
    ----------
    rectangles : sequence of (float, float, float)
        Each rectangle's width (m), depth (m) and the height of its bottom above the soffit
        (m); rectangles side by side at the same heights may be given as one (widths summed).

    Returns
    -------
    tuple of float
        Area (m²), second moment of area about the horizontal centroidal axis (m⁴: the sum of
        b h³ / 12 + b h d² over the rectangles, d the distance of each one's centroid from
        the section's) and the centroid's height above the soffit (m).
    """
    area = sum(b * h for b, h, _ in rectangles)
    centroid = sum(b * h * (y + h / 2) for b, h, y in rectangles) / area
    second_moment = sum(
        b * h**3 / 12 + b * h * (y + h / 2 - centroid) ** 2 for b, h, y in rectangles
    )
    return area, second_moment, centroid


def bridge_config(link_slab: bool = False, damping_modes: Sequence[int] = (1, 2)) -> dict:
    """The bridge: three 20 m spans of :data:`DECK_RECTANGLES`.

    Parameters
    ----------
    link_slab : bool
        False: one continuous deck over four rigid pin supports. True: three simply supported
        spans joined by the library's default link slab (1.4 m, each span pinned at its ends).
    damping_modes : sequence of int
        The two modes (1-based) on which the Rayleigh damping's 2.7 % is matched.

    Returns
    -------
    dict
        The ``bridge`` table (SI units): the area and second moment to 4 significant digits,
        the density raised so that density x area is the mass per length with the surfacing.
    """
    area, second_moment, _ = section_properties(DECK_RECTANGLES)
    mass_per_length = CONCRETE_DENSITY * area + SURFACING_MASS
    bridge: dict[str, Any] = {
        "name": "three-span-continuous" if not link_slab else "three-span-link-slabs",
        "spans": list(SPANS),
        "youngs_modulus": YOUNGS_MODULUS,
        "density": _sig(mass_per_length / area, 5),
        "area": _sig(area),
        "second_moment": _sig(second_moment),
        "element_length": 0.5,
        "damping": {"ratio": 0.027, "modes": list(damping_modes)},
    }
    if link_slab:
        bridge["link_slab"] = {
            "length": 1.4,
            "area": 0.15,
            "second_moment": 0.28e-3,
            "height": 0.15,
        }
    return bridge


def independent_axle_truck(name: str = LIBRARY_TRUCK) -> dict:
    """A library vehicle as independent two-mass axles carrying its static axle loads.

    :meth:`vbi_env.core.RigidBodyVehicle.independent_axle_table`, its body masses rounded to
    0.1 kg: each axle keeps the library's axle mass, suspension and tyre; its body mass is the
    static axle load / g less the axle mass, so the truck weighs what the library's does and
    loads each axle as it does. What is lost: the body's pitch and the articulation (the axles
    interact only through the deck, docs/model.md §2).

    Parameters
    ----------
    name : str
        A vehicle preset of the library (a rigid-body one).

    Returns
    -------
    dict
        The ``vehicle`` table of an independent-axle vehicle (kg, N/m, N s/m, m).
    """
    table = vbi_env.build_vehicle(name).independent_axle_table()
    for axle in table["axles"]:  # a table a reader can check by hand
        axle["body_mass"] = round(axle["body_mass"], 1)
    return table


def study_config(
    profiles: int = PROFILES,
    levels: Sequence[Any] = LEVELS,
    speeds: Sequence[Any] = SPEEDS,
    damping_modes: Sequence[int] = (1, 2),
    link_slab: bool = False,
) -> StudyConfig:
    """The study of ``examples/three_span_study.toml`` (the same hash at its defaults).

    Parameters
    ----------
    profiles : int
        Road profiles per level and speed.
    levels : sequence
        Roughness levels: G_d(n0) in m³, ``"smooth"`` or ISO 8608 class letters (each letter
        is its class's geometric mean, e.g. C: 256e-6 m³).
    speeds : sequence
        Speeds, m/s or strings such as ``"72 km/h"``.
    damping_modes : sequence of int
        The Rayleigh damping's anchor modes.
    link_slab : bool
        Link slabs instead of a continuous deck.

    Returns
    -------
    StudyConfig
        The validated study: deflection and bending moment at the standard sections.
    """
    return StudyConfig.from_dict(
        {
            "study": {
                "name": "three-span-study",
                "description": (
                    "Three 20 m continuous spans (two I-girders and a 4 m slab), the library's "
                    "five-axle semitrailer on independent axles, ISO classes A-C, 36 and 72 km/h"
                ),
                "levels": list(levels),
                "speeds": list(speeds),
                "profiles": profiles,
                "responses": ["all"],
                "points": "standard",
                "paper_reference": False,
            },
            "env": {
                "bridge": bridge_config(link_slab, damping_modes),
                "vehicle": independent_axle_truck(),
                "approach_length": 10.0,
            },
        },
        path="own_bridge",
    )


def compare_damping(config: StudyConfig, modes: Sequence[int]) -> pd.DataFrame:
    """Run a study twice: its own Rayleigh anchoring and one matched on ``modes``.

    Both runs cross the same road profiles (the same seeds), so each crossing's change of
    1+IM is a paired difference: its mean is known far better than either run's mean.

    Parameters
    ----------
    config : StudyConfig
        The study (its bridge's damping must be a ``ratio`` on two modes).
    modes : sequence of int
        The other two anchor modes (1-based).

    Returns
    -------
    pandas.DataFrame
        One row per response x section x level x speed: mean and p95 of 1+IM under each
        anchoring (``mean_a``, ``p95_a`` the study's own; ``mean_b``, ``p95_b`` the other),
        the differences ``b - a`` (``mean_diff``, ``p95_diff``) and the half-width of the
        95 % interval of ``mean_diff`` from the paired differences, 1.96 s / sqrt(n)
        (``mean_diff_ci``).
    """
    env = config.resolved_env()
    bridge = copy.deepcopy(env["bridge"])
    if not bridge["damping"].get("ratio"):
        raise ValueError(
            f"bridge.damping = {bridge['damping']!r}: compare_damping needs a 'ratio' matched on "
            "two modes (not coefficients, not zero)"
        )
    bridge["damping"] = {**bridge["damping"], "modes": list(modes)}
    other = config.replace(env={"bridge": bridge})
    keys = ["response", "point", "x", "road_class", "gd", "speed"]
    a = run_study(config, progress=False, figures=False)
    b = run_study(other, progress=False, figures=False)
    both = a.summary[[*keys, "level", "n", "mean", "p95"]].merge(
        b.summary[[*keys, "mean", "p95"]], on=keys, suffixes=("_a", "_b")
    )
    both["mean_diff"] = both["mean_b"] - both["mean_a"]
    both["p95_diff"] = both["p95_b"] - both["p95_a"]
    cell = ["convention", "level", "speed", "profile"]
    runs = a.runs.merge(b.runs, on=cell, suffixes=("_a", "_b"))
    half = []
    for r in both.itertuples(index=False):
        pair = next(p for p in config.pairs if (p.response, p.point) == (r.response, r.point))
        col = (
            "daf"
            if pair.primary and pair.response == "deflection"
            else f"{r.response}.{r.point}.daf"
        )
        sel = runs[(runs.level == r.level) & (runs.speed == r.speed)]
        diff = (sel[f"{col}_b"] - sel[f"{col}_a"]).dropna()
        half.append(1.96 * diff.std(ddof=1) / math.sqrt(len(diff)) if len(diff) > 1 else math.nan)
    both["mean_diff_ci"] = half
    return both.drop(columns="level")


def compare_vehicle_models(
    profiles: int = PROFILES, level: Any = "C", speed: float = 20.0, link_slab: bool = False
) -> pd.DataFrame:
    """The library's rigid-body truck against its independent-axle form, on the same roads.

    The study of this example uses the independent-axle form; ``vbi/Crossing-v0`` (and so the
    study) and :func:`vbi_env.simulate` run the rigid-body truck as well. Both trucks cross
    the same road profiles (seeds 0 .. profiles - 1) on the numpy backend; 1+IM of deflection
    and bending moment at the bridge's standard sections.

    Parameters
    ----------
    profiles : int
        Road profiles (one crossing of each truck on each).
    level : float or str
        Roughness: G_d(n0) in m³ or an ISO 8608 class letter.
    speed : float
        Speed (m/s).
    link_slab : bool
        Link slabs instead of a continuous deck.

    Returns
    -------
    pandas.DataFrame
        One row per response x section: mean and p95 of 1+IM with the independent axles
        (``_independent``) and the rigid body (``_rigid``), the change of the mean
        (rigid - independent) and the half-width of its 95 % interval from the paired
        differences, 1.96 s / sqrt(n) (``mean_diff_ci``).
    """
    bridge = bridge_config(link_slab)
    road = {"class": level} if isinstance(level, str) else {"gd": float(level)}
    sections = standard_sections(vbi_env.build_bridge(bridge))
    runs = {}
    for label, vehicle in (("independent", independent_axle_truck()), ("rigid", LIBRARY_TRUCK)):
        runs[label] = vbi_env.simulate(
            bridge,
            vehicle,
            road,
            speed,
            seeds=range(profiles),
            approach_length=10.0,
            monitor=[sec.x for sec in sections],
            record=(),
            backend="numpy",
        )
    rows = []
    for response, attr in (("deflection", "daf_all"), ("moment", "daf_moment")):
        for k, sec in enumerate(sections):
            if response not in sec.responses:
                continue
            a = getattr(runs["independent"], attr)[:, k]
            b = getattr(runs["rigid"], attr)[:, k]
            diff = b - a
            rows.append(
                {
                    "response": response,
                    "point": sec.name,
                    "x": sec.x,
                    "n": profiles,
                    "mean_independent": a.mean(),
                    "p95_independent": np.percentile(a, 95),
                    "mean_rigid": b.mean(),
                    "p95_rigid": np.percentile(b, 95),
                    "mean_diff": diff.mean(),
                    "mean_diff_ci": 1.96 * diff.std(ddof=1) / math.sqrt(profiles)
                    if profiles > 1
                    else math.nan,
                }
            )
    return pd.DataFrame(rows)


def build_parser() -> argparse.ArgumentParser:
    """The command line of this example."""
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--study", help="a study preset or TOML instead of this bridge's study")
    p.add_argument("--profiles", type=int, help=f"profiles per cell (default {PROFILES})")
    p.add_argument("--level", action="append", help="roughness level (repeatable)")
    p.add_argument("--speed", action="append", help="speed, m/s or '72 km/h' (repeatable)")
    p.add_argument("--link-slab", action="store_true", help="link slabs instead of continuity")
    p.add_argument(
        "--compare-damping",
        nargs=2,
        type=int,
        metavar=("M1", "M2"),
        help="also run with the Rayleigh damping anchored on modes M1, M2; print both",
    )
    p.add_argument(
        "--compare-vehicles",
        action="store_true",
        help="the library's rigid-body truck against its independent-axle form (vbi_env.simulate;"
        " the first --level and --speed, default C and 20 m/s)",
    )
    p.add_argument(
        "--out",
        help="output folder of the study (report.md, CSVs, figures); with --compare-damping: "
        "of damping_comparison.csv",
    )
    p.add_argument("--no-figures", action="store_true", help="no PNG figures")
    return p


def _levels(texts: Sequence[str] | None) -> list[Any] | None:
    if not texts:
        return None
    out: list[Any] = []
    for text in texts:
        try:
            out.append(float(text))
        except ValueError:
            out.append(text)
    return out


def _show(shown: pd.DataFrame, table: pd.DataFrame, out: str | None, name: str) -> None:
    """Print ``shown`` (4 decimals) and write ``table`` as ``out/name`` where ``out`` is given."""
    with pd.option_context("display.width", 160, "display.max_rows", 500):
        print(shown.round(4).to_string(index=False))
    if out is not None:
        Path(out).mkdir(parents=True, exist_ok=True)
        table.to_csv(Path(out) / name, index=False)


def main(argv: Sequence[str] | None = None) -> Any:
    """Run the study (or the damping comparison) and print its table.

    Parameters
    ----------
    argv : sequence of str, optional
        Command-line arguments (default: ``sys.argv[1:]``).

    Returns
    -------
    StudyResult or pandas.DataFrame
        The study's result, or the comparison table with ``--compare-damping`` or
        ``--compare-vehicles``.
    """
    args = build_parser().parse_args(argv)
    changes: dict[str, Any] = {}
    if args.profiles is not None:
        changes["profiles"] = args.profiles
    if args.level:
        changes["levels"] = _levels(args.level)
    if args.speed:
        changes["speeds"] = _levels(args.speed)
    if args.compare_vehicles:
        levels = _levels(args.level) or ["C"]
        speed = parse_speed(args.speed[0], "--speed") if args.speed else 20.0
        profiles = PROFILES if args.profiles is None else args.profiles
        table = compare_vehicle_models(profiles, levels[0], speed, args.link_slab)
        print(
            f"1+IM of {LIBRARY_TRUCK}: independent axles against the rigid body, level "
            f"{levels[0]}, {speed:g} m/s, {profiles} profiles:"
        )
        _show(table, table, args.out, "vehicle_comparison.csv")
        return table
    if args.study is None:
        config = study_config(link_slab=args.link_slab)
    elif args.study.endswith(".toml"):
        config = load_config(args.study)
    else:
        config = preset(args.study)
        if args.compare_damping:  # the moments at the standard sections as well
            changes.setdefault("responses", ["all"])
    if changes:
        config = config.replace(**changes)
    print(config.describe())
    if args.compare_damping:
        table = compare_damping(config, args.compare_damping)
        modes = list(config.resolved_env()["bridge"]["damping"]["modes"])
        print(f"1+IM, Rayleigh 2.7 % on modes {modes} (a) and {args.compare_damping} (b):")
        shown = table.assign(gd=table.gd * 1e6).rename(columns={"gd": "S_r 1e-6 m3"})
        _show(shown, table, args.out, "damping_comparison.csv")
        return table
    result = run_study(config, out=args.out, progress=False, figures=not args.no_figures)
    print(result.table())
    return result


if __name__ == "__main__":
    main()
