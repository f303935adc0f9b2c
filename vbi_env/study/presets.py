"""The study presets: named grids of the Monte Carlo impact-factor study (plain data).

Each preset is a ``{"study": {...}, "env": {...}}`` table as a TOML study file would hold it;
:func:`vbi_env.study.preset` validates it into a :class:`~vbi_env.study.StudyConfig`. All
quantities SI: roughness levels G_d(n0) or the paper's S_r in m^3, speeds in m/s, engine force
amplitudes in N, frequencies in Hz.
"""

from __future__ import annotations

import copy
import difflib
from typing import Any

from vbi_env.core import GRAVITY
from vbi_env.errors import fail
from vbi_env.presets import vehicle_preset

#: The paper's Table 3 roughness values S_r(Omega_0), m^3 (smooth, grades A..E upper limits).
PAPER_LEVELS: tuple[float, ...] = (0.0, 32e-6, 128e-6, 512e-6, 2048e-6, 8192e-6)
#: The field-test speeds of the paper (10, 20, 30, 40 km/h) in m/s.
FIELD_SPEEDS: tuple[float, ...] = tuple(v / 3.6 for v in (10.0, 20.0, 30.0, 40.0))
#: Profiles per cell of a ``--quick`` study.
QUICK_PROFILES = 10
#: The paper's site road (Sec. IV.B), G_d(n0) in m^3: the rough road of Figs. 5 and 7.
PAPER_SITE_ROAD = 256e-6
#: Speeds of the speed-roughness map (km/h): the field-test speeds 10-40, the paper's
#: 36 (10 m/s), and 50-80 for a bridge on a faster road.
MAP_SPEEDS_KMH: tuple[float, ...] = (10.0, 20.0, 30.0, 36.0, 40.0, 50.0, 60.0, 80.0)

#: Engine excitation of the calibrated preset (see docs/paper_reproduction.md): a force
#: G_i sin(2 pi f t + phase) on each body mass with G_i proportional to the axle's static load
#: and f the first bridge frequency; CALIBRATED_ENGINE_FACTOR (G_i / axle weight) is the one
#: constant chosen so that the smooth-road 1+IM is the paper's 1.12.
CALIBRATED_ENGINE_FREQUENCY = 4.41
CALIBRATED_ENGINE_FACTOR = 0.0549
#: static weight of each axle of the paper's truck (body + axle mass) x g (N)
_AXLE_WEIGHTS = tuple(
    GRAVITY * (axle["body_mass"] + axle["axle_mass"])
    for axle in vehicle_preset("foton-dumper")["axles"]
)

PRESETS: dict[str, dict[str, Any]] = {
    "paper-table3": {
        "study": {
            "name": "paper-table3",
            "description": (
                "Paper Table 3: six roughness values S_r = 0, 32, 128, 512, 2048, 8192 x 1e-6 "
                "m^3, 100 profiles each, 10 m/s, paper bridge (Rayleigh 2.7 %) and FOTON truck"
            ),
            "levels": list(PAPER_LEVELS),
            "conventions": ["iso"],
            "speeds": [10.0],
            "profiles": 100,
            "seed": 0,
        },
        "env": {},
    },
    "paper-table3-calibrated": {
        "study": {
            "name": "paper-table3-calibrated",
            "description": (
                "CALIBRATED variant of paper-table3: an engine excitation (not in the paper) "
                f"of {CALIBRATED_ENGINE_FACTOR:g} x axle weight at "
                f"{CALIBRATED_ENGINE_FREQUENCY:g} Hz, chosen so the smooth-road 1+IM is the "
                "paper's 1.12"
            ),
            "levels": list(PAPER_LEVELS),
            "conventions": ["iso"],
            "speeds": [10.0],
            "profiles": 100,
            "seed": 0,
        },
        "env": {
            "vehicle": {
                "preset": "foton-dumper",
                "engine": {
                    "amplitude": [round(CALIBRATED_ENGINE_FACTOR * w, 1) for w in _AXLE_WEIGHTS],
                    "frequency": CALIBRATED_ENGINE_FREQUENCY,
                    "phase": 0.0,
                },
            }
        },
    },
    "paper-field-speeds": {
        "study": {
            "name": "paper-field-speeds",
            "description": (
                "The paper's roughness values at its field-test speeds 10, 20, 30, 40 km/h"
            ),
            "levels": list(PAPER_LEVELS),
            "conventions": ["iso"],
            "speeds": list(FIELD_SPEEDS),
            "profiles": 100,
            "seed": 0,
        },
        "env": {},
    },
}
PRESETS["speed-roughness"] = {
    "study": {
        "name": "speed-roughness",
        "description": (
            "Speed x roughness map: the paper's roughness values and its site road "
            "(256e-6 m^3) at 10, 20, 30, 36, 40, 50, 60, 80 km/h (the field-test speeds "
            "included), 100 profiles per cell, deflection and moment at the standard sections"
        ),
        "levels": sorted({*PAPER_LEVELS, PAPER_SITE_ROAD}),
        "conventions": ["iso"],
        "speeds": [f"{v:g} km/h" for v in MAP_SPEEDS_KMH],
        "profiles": 100,
        "seed": 0,
        "responses": ["all"],
    },
    "env": {},
}
PRESETS["paper-table3-quick"] = copy.deepcopy(PRESETS["paper-table3"])
PRESETS["paper-table3-quick"]["study"].update(
    name="paper-table3-quick",
    profiles=QUICK_PROFILES,
    description=(
        f"Quick version of paper-table3: the six roughness values, {QUICK_PROFILES} profiles "
        "each, 10 m/s, paper bridge and truck"
    ),
)

#: Headways of the platoon preset (m, rear axle to the next front axle): 5 to 30 m, the gaps
#: truck-platooning studies consider.
PLATOON_HEADWAYS: tuple[float, ...] = (5.0, 10.0, 15.0, 20.0, 25.0, 30.0)
#: The quick version's headways (m).
PLATOON_QUICK_HEADWAYS: tuple[float, ...] = (5.0, 30.0)
#: Road before the deck in the platoon preset (m): every truck, the lead one too, has crossed
#: 100 m of the rough road when it arrives, 1.7 decay times of the truck's body bounce
#: (2.08 Hz at zeta ~ 1.3 %: 1 / (zeta omega) = 5.9 s, 59 m at 10 m/s), so the lead truck does
#: not arrive unexcited while its followers have been shaken by the road between them.
PLATOON_APPROACH = 100.0
#: The platoon preset's rougher road: ISO 8608 class D's geometric mean G_d(n0) (m^3).
PLATOON_ROUGH_ROAD = 1024e-6


def _platoons(headways: tuple[float, ...]) -> list[dict[str, Any]]:
    """One FOTON truck alone, then two and three of them at each headway (m)."""
    out: list[dict[str, Any]] = [{"vehicles": ["foton-dumper"]}]
    for n in (2, 3):
        out += [{"vehicles": ["foton-dumper"] * n, "headway": h} for h in headways]
    return out


PRESETS["platoon"] = {
    "study": {
        "name": "platoon",
        "description": (
            "Several trucks on the deck: one FOTON truck alone, then two and three of them in "
            "one lane at 10 m/s, headways 5, 10, 15, 20, 25, 30 m (rear axle to the next front "
            "axle), the paper's site road (256e-6 m^3, class C) and class D (1024e-6 m^3), "
            "100 m of road before the deck, 100 profiles each"
        ),
        "levels": [PAPER_SITE_ROAD, PLATOON_ROUGH_ROAD],
        "conventions": ["iso"],
        "speeds": [10.0],
        "profiles": 100,
        "seed": 0,
        "platoons": _platoons(PLATOON_HEADWAYS),
    },
    "env": {"approach_length": PLATOON_APPROACH},
}
PRESETS["platoon-quick"] = copy.deepcopy(PRESETS["platoon"])
PRESETS["platoon-quick"]["study"].update(
    name="platoon-quick",
    profiles=QUICK_PROFILES,
    platoons=_platoons(PLATOON_QUICK_HEADWAYS),
    description=(
        "Quick version of platoon: one truck, two and three trucks at 5 and 30 m, classes C "
        f"and D, {QUICK_PROFILES} profiles each"
    ),
)

#: Meeting points of the meeting preset: midspan of span 1, the interior support (the middle
#: of the link slab between the two support lines, x = 23.05 m on the paper's bridge) and
#: midspan of span 2 (vbi_env.study.traffic_config: section names or deck positions, m).
MEETING_POINTS: tuple[str, ...] = ("midspan-1", "link-1-middle", "midspan-2")
#: Speeds of the meeting preset (m/s; 36, 54 and 72 km/h), each truck's.
MEETING_SPEEDS: tuple[float, ...] = (10.0, 15.0, 20.0)

PRESETS["meeting"] = {
    "study": {
        "name": "meeting",
        "description": (
            "Two FOTON trucks crossing in opposite directions, their front axles meeting at "
            "midspan of span 1, the interior support (link-slab middle) and midspan of span 2, "
            "at 10, 15 and 20 m/s each, and each truck alone; deflections at those three "
            "sections; the paper's site road (256e-6 m^3, class C) and class D (1024e-6 m^3), "
            "at least 100 m of road before each entrance, 100 profiles each"
        ),
        "levels": [PAPER_SITE_ROAD, PLATOON_ROUGH_ROAD],
        "conventions": ["iso"],
        "speeds": list(MEETING_SPEEDS),
        "profiles": 100,
        "seed": 0,
        "points": list(MEETING_POINTS),
        "meeting": {
            "vehicles": ["foton-dumper", "foton-dumper"],
            "points": list(MEETING_POINTS),
            "speed_ratio": 1.0,
            "alone": True,
        },
    },
    "env": {"approach_length": PLATOON_APPROACH},
}
PRESETS["meeting-quick"] = copy.deepcopy(PRESETS["meeting"])
PRESETS["meeting-quick"]["study"].update(
    name="meeting-quick",
    profiles=QUICK_PROFILES,
    description=(
        "Quick version of meeting: the three meeting points and each truck alone at 10, 15 and "
        f"20 m/s, classes C and D, {QUICK_PROFILES} profiles each"
    ),
)

# ---------------------------------------------------------------------------------------------
# the drive-by data set (vbi_env.study.driveby_config; docs/study.md "Drive-by data set")
# ---------------------------------------------------------------------------------------------

#: A light single-axle test cart, the classic drive-by sensor (docs/model.md §12; the library
#: has no light vehicle): body 1000 kg on 1e5 N/m (2000 N s/m), axle 100 kg on a 1e6 N/m
#: (1000 N s/m) tyre; 1.52 and 16.7 Hz on a rigid road; 1.1 t, 2.7 % of a 22.35 m span's mass.
DRIVEBY_CART: dict[str, Any] = {
    "name": "driveby-cart",
    "axles": [
        {
            "body_mass": 1000.0,
            "axle_mass": 100.0,
            "suspension_stiffness": 1.0e5,
            "suspension_damping": 2000.0,
            "tyre_stiffness": 1.0e6,
            "tyre_damping": 1000.0,
        }
    ],
    "axle_spacing": [],
    "engine": None,
    "cg_height": 0.0,
}
#: The drive-by data set's own vehicles by name, beside the library's presets
#: (vbi_env.presets.VEHICLE_PRESETS).
DRIVEBY_VEHICLES: dict[str, dict[str, Any]] = {"cart": DRIVEBY_CART}
#: Seeds per cell of a drive-by ``--quick`` run that has no quick twin.
DRIVEBY_QUICK_PROFILES = 2

_DRIVEBY_BASE: dict[str, Any] = {
    "damage_span": 1,
    "damage_locations": [0.25, 0.5],
    "damage_length": 2.0,
    "severities": [0.0, 0.1, 0.2, 0.3],
    "speeds": [2.0, 5.0, 10.0],
    "levels": ["smooth", "A", "B"],
    "vehicles": ["foton-dumper", "cart"],
    "profiles": 20,
    "seed": 0,
    "record_interval": 10,
}
#: The drive-by presets: damage scenarios x speeds x road classes x vehicles, plain tables of
#: :class:`~vbi_env.study.driveby_config.DrivebyConfig` keys.
DRIVEBY_PRESETS: dict[str, dict[str, Any]] = {}
DRIVEBY_PRESETS["driveby"] = {
    **_DRIVEBY_BASE,
    "name": "driveby",
    "bridge": "nguyen-tri-phuong",
    "description": (
        "Drive-by data set on the paper's bridge: a 2 m zone at 1/4 and 1/2 of span 1 with EI "
        "reduced by 0, 10, 20, 30 % (7 scenarios) x 2, 5, 10 m/s x smooth, class A, B x FOTON "
        "truck and a 1.1 t cart, 20 seeds, records at 100 Hz"
    ),
}
_DRIVEBY_SPAN: dict[str, Any] = {
    **_DRIVEBY_BASE,
    "name": "driveby-span",
    "bridge": "simply-supported",
    "description": (
        "The driveby grid on one 22.35 m simply supported span (an isolated first frequency: "
        "f2 = 4 f1)"
    ),
}


def _driveby_quick(base: dict[str, Any]) -> dict[str, Any]:
    """Return the quick twin of a drive-by preset: 3 scenarios, 2 speeds, 2 levels, 2 seeds."""
    return {
        **copy.deepcopy(base),
        "name": f"{base['name']}-quick",
        "severities": [0.0, 0.3],
        "speeds": [5.0, 10.0],
        "levels": ["smooth", "A"],
        "profiles": DRIVEBY_QUICK_PROFILES,
        "description": (
            f"Quick version of {base['name']}: undamaged and 30 % at 1/4 and 1/2 of span 1, 5 "
            f"and 10 m/s, smooth and class A, truck and cart, {DRIVEBY_QUICK_PROFILES} seeds"
        ),
    }


DRIVEBY_PRESETS["driveby-quick"] = _driveby_quick(DRIVEBY_PRESETS["driveby"])
DRIVEBY_PRESETS["driveby-span"] = _DRIVEBY_SPAN
DRIVEBY_PRESETS["driveby-span-quick"] = _driveby_quick(_DRIVEBY_SPAN)


def study_preset(name: Any, path: str = "preset") -> dict[str, Any]:
    """Return a copy of the study preset ``name``'s tables (``{"study": ..., "env": ...}``).

    Raises
    ------
    ConfigError
        ``name`` is no study preset (a drive-by preset's name says so; a near name is offered).
    """
    if not isinstance(name, str) or name not in PRESETS:
        if isinstance(name, str) and name in DRIVEBY_PRESETS:
            fail(
                path,
                name,
                "a drive-by data set, not an impact-factor study: run it with "
                "vbi_env.study.run_driveby or vbi-study --preset",
            )
        known = [*PRESETS, *DRIVEBY_PRESETS]
        near = difflib.get_close_matches(str(name), known, n=1, cutoff=0.4)
        hint = f" (did you mean {near[0]!r}?)" if near else ""
        fail(
            path,
            name,
            f"unknown study preset{hint}; valid presets: {', '.join(PRESETS)}; drive-by "
            f"presets (vbi-study, run_driveby): {', '.join(DRIVEBY_PRESETS)}",
        )
    return copy.deepcopy(PRESETS[name])
