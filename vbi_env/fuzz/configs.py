"""Random valid configurations of small, cheap models: ``simulate``, every env id, the study.

Short decks, coarse meshes, few road harmonics, short episodes: each generator draws one valid
configuration from a :class:`numpy.random.Generator` (:mod:`vbi_env.fuzz.mutations` then breaks
some). The v1 ids (:func:`random_v1_env_kwargs`) drive a rigid-body vehicle preset and draw
their road classes, payload levels, speed bounds, actuator interval, observation mode (and the
road preview's keys), sensor noise, speed-floor rule and reward weights as well (their v2 ids
alike). A traffic (:func:`random_traffic`) mixes every vehicle kind in both directions, at
constant speed, accelerating or braking, from starts before, on or beyond the deck.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from vbi_env.envs import ACTUATOR_IDS, ENV_DEFINITIONS
from vbi_env.envs.actuator_config import (
    OBSERVATION_MODES,
    ROAD_CLASSES,
    SPEED_FLOORS,
    BrakingV1Config,
)
from vbi_env.envs.spec import CROSSING_ID, SPEED_CONTROL_ID

__all__ = [
    "random_bridge",
    "random_env_kwargs",
    "random_road",
    "random_simulate",
    "random_solver",
    "random_study",
    "random_traffic",
    "random_traffic_entries",
    "random_v1_env_kwargs",
    "random_vehicle",
    "small_bridge",
    "twelve_metre_span",
]


def _log_uniform(rng: np.random.Generator, lo: float, hi: float) -> float:
    return float(math.exp(rng.uniform(math.log(lo), math.log(hi))))


def _section(rng: np.random.Generator) -> dict[str, float]:
    return {
        "youngs_modulus": _log_uniform(rng, 2e10, 2.1e11),
        "density": float(rng.uniform(2000.0, 7850.0)),
        "area": float(rng.uniform(0.3, 2.0)),
        "second_moment": _log_uniform(rng, 0.05, 1.0),
    }


def _damping(rng: np.random.Generator) -> dict[str, Any] | None:
    kind = rng.integers(4)
    if kind == 0:
        return None
    if kind == 1:
        return {"ratio": 0.0}
    if kind == 2:
        return {"mass_coeff": float(rng.uniform(0, 0.5)), "stiffness_coeff": 1e-4}
    return {"ratio": float(rng.uniform(0.0, 0.08)), "modes": [1, int(rng.integers(2, 4))]}


def random_bridge(rng: np.random.Generator) -> Any:
    """Draw a small valid bridge: a preset name, the span shorthand or segments + supports."""
    kind = rng.choice(["preset", "spans", "segments"], p=[0.1, 0.6, 0.3])
    if kind == "preset":
        return str(rng.choice(["simply-supported", "yang-yau-1997", "nguyen-tri-phuong"]))
    n = int(rng.integers(1, 4))
    spans = [round(float(rng.uniform(6.0, 20.0)), 2) for _ in range(n)]
    h = round(min(spans) / int(rng.integers(3, 8)), 3)
    if kind == "spans":
        out: dict[str, Any] = {"spans": spans, **_section(rng), "element_length": h}
        if rng.random() < 0.4:  # per-span properties
            out["density"] = [float(rng.uniform(2000, 3000)) for _ in spans]
        if n > 1 and rng.random() < 0.4:
            out["link_slab"] = {
                "length": round(float(rng.uniform(0.5, 1.5)), 2),
                "supports": str(rng.choice(["span-ends", "centre"])),
            }
        if rng.random() < 0.2:
            out["support_vertical_stiffness"] = _log_uniform(rng, 1e8, 1e11)
        if rng.random() < 0.2:
            out["support_rotational_stiffness"] = float(rng.choice([0.0, 1e8, math.inf]))
    else:
        segs = [{"length": s, **_section(rng)} for s in spans]
        total = sum(spans)
        xs = [0.0, *np.cumsum(spans).tolist()]
        sups: list[Any] = []
        for x in xs:
            x = round(x, 6)
            r = rng.random()
            if r < 0.6:
                sups.append(x)
            elif r < 0.8:
                sups.append({"x": x, "vertical_stiffness": _log_uniform(rng, 1e8, 1e11)})
            else:
                sups.append({"x": x, "rotational_stiffness": float(rng.choice([1e9, math.inf]))})
        if rng.random() < 0.3:  # a cantilever
            sups = [{"x": 0.0, "rotational_stiffness": math.inf}]
            total = min(total, 12.0)
            segs = [{"length": total, **_section(rng)}]
            h = round(total / 6, 3)
        out = {"segments": segs, "supports": sups, "element_length": h}
    damping = _damping(rng)
    if damping is not None or rng.random() < 0.5:
        out["damping"] = damping
    return out


def random_vehicle(rng: np.random.Generator) -> Any:
    """Draw a valid vehicle: a preset name or 1-4 random axles."""
    if rng.random() < 0.3:
        return str(rng.choice(["foton-dumper", "yang-yau-sprung-mass"]))
    n = int(rng.integers(1, 5))
    axles = []
    for _ in range(n):
        if rng.random() < 0.25:  # sprung mass bearing directly on the deck
            axles.append(
                {
                    "body_mass": float(rng.uniform(500, 8000)),
                    "axle_mass": 0.0,
                    "suspension_stiffness": _log_uniform(rng, 2e5, 3e6),
                    "suspension_damping": float(rng.uniform(0, 1e4)),
                    "tyre_stiffness": None,
                }
            )
        else:
            axles.append(
                {
                    "body_mass": float(rng.uniform(500, 9000)),
                    "axle_mass": float(rng.uniform(200, 900)),
                    "suspension_stiffness": _log_uniform(rng, 2e5, 3e6),
                    "suspension_damping": float(rng.uniform(0, 1e4)),
                    "tyre_stiffness": _log_uniform(rng, 1e6, 4e6),
                    "tyre_damping": float(rng.uniform(0, 1e4)),
                }
            )
    out: dict[str, Any] = {
        "axles": axles,
        "axle_spacing": [round(float(rng.uniform(1.0, 4.0)), 2) for _ in range(n - 1)],
        "cg_height": float(rng.uniform(0.0, 2.0)),
    }
    if rng.random() < 0.3:
        out["engine"] = {"amplitude": float(rng.uniform(0, 2000)), "frequency": 3.0, "phase": 0.5}
    if rng.random() < 0.1:
        out = {"preset": "foton-dumper", "cg_height": 1.0}
    return out


def random_road(rng: np.random.Generator) -> Any:
    """Draw a valid road with few harmonics (or smooth)."""
    r = rng.random()
    if r < 0.2:
        return None
    if r < 0.3:
        return "smooth"
    out: dict[str, Any] = {"harmonics": int(rng.integers(1, 33))}
    if rng.random() < 0.8:
        out["class"] = str(rng.choice(list("ABCDE")))
        if rng.random() < 0.3:
            out["class_value"] = str(rng.choice(["mean", "lower", "upper"]))
    else:
        out["gd"] = _log_uniform(rng, 1e-6, 1e-3)
    if rng.random() < 0.3:
        out["convention"] = str(rng.choice(["iso", "paper-literal", "paper-angular"]))
        if out["convention"] == "paper-angular":
            out["band"] = [0.07, 17.8]
    if rng.random() < 0.3:
        out["waviness"] = float(rng.uniform(1.5, 3.0))
    if rng.random() < 0.2:
        out["patch_length"] = float(rng.uniform(0.0, 0.3))
    return out


def random_solver(rng: np.random.Generator) -> dict[str, Any]:
    """Draw a few valid solver options (the rest default)."""
    out: dict[str, Any] = {"dt": float(rng.choice([5e-4, 1e-3, 2e-3]))}
    if rng.random() < 0.06:  # adaptive and slow: kept cheap
        out["integrator"] = "rk-merson"
        out["rk_rtol"] = 1e-3
        out["modes"] = 1
        return out
    if rng.random() < 0.3:
        out["modes"] = rng.choice(["auto", None, 1, 2, 4])
        out["modes"] = out["modes"] if out["modes"] in ("auto", None) else int(out["modes"])
    if rng.random() < 0.2:
        out["modal_cutoff"] = float(rng.uniform(30, 300))
    for key in ("static_correction", "interaction"):
        if rng.random() < 0.2:
            out[key] = bool(rng.random() < 0.5)
    if rng.random() < 0.15:
        out["initial_state"] = "logic-control"
    if rng.random() < 0.15:
        out["contact"] = "unilateral"
    if rng.random() < 0.2:
        out["backend"] = str(rng.choice(["auto", "numpy", "numba"]))
    return out


def random_simulate(rng: np.random.Generator) -> dict[str, Any]:
    """Draw valid keyword arguments of :func:`vbi_env.simulate` (a short, cheap batch)."""
    bridge = random_bridge(rng)
    out: dict[str, Any] = {
        "bridge": bridge,
        "vehicle": random_vehicle(rng),
        "road": random_road(rng),
        "speed": float(rng.uniform(8.0, 40.0)),
        "seeds": [int(s) for s in rng.integers(0, 2**31, size=rng.integers(1, 4))],
        "record": tuple(
            str(x)
            for x in rng.choice(
                [
                    "deflection",
                    "velocity",
                    "acceleration",
                    "bending_moment",
                    "contact_force",
                    "vehicle",
                    "position",
                    "static_deflection",
                ],
                size=rng.integers(0, 3),
                replace=False,
            )
        ),
        **random_solver(rng),
    }
    if out.get("integrator") == "rk-merson":  # adaptive steps in Python: keep it small
        out["bridge"] = {"spans": [10.0], **_section(rng), "element_length": 2.0}
        out["seeds"] = out["seeds"][:1]
    if rng.random() < 0.4:
        out["approach_length"] = float(rng.uniform(0.0, 5.0))
    if rng.random() < 0.3:
        out["tail_time"] = float(rng.uniform(0.0, 0.3))
    if rng.random() < 0.3:
        out["direction"] = -1
    if rng.random() < 0.3:
        out["chunk_steps"] = int(rng.integers(1, 400))
    if rng.random() < 0.3 and isinstance(bridge, dict) and "spans" in bridge:
        out["monitor"] = [round(0.5 * bridge["spans"][0], 3), round(0.3 * bridge["spans"][0], 3)]
    return out


#: the vehicle kinds of a random traffic: independent axles, rigid bodies, articulated
_TRAFFIC_PRESETS = ("foton-dumper", "yang-yau-sprung-mass", "two-axle-truck", "foton-dumper-rigid")
_TRAFFIC_ARTICULATED = ("hs20-44", "five-axle-semitrailer")


def _traffic_vehicle(rng: np.random.Generator) -> Any:
    """Draw a traffic entry's vehicle: a preset of any kind, random axles or a platoon."""
    kind = rng.choice(["preset", "articulated", "axles", "platoon"], p=[0.4, 0.2, 0.25, 0.15])
    if kind == "preset":
        return str(rng.choice(_TRAFFIC_PRESETS))
    if kind == "articulated":
        return str(rng.choice(_TRAFFIC_ARTICULATED))
    if kind == "axles":
        return random_vehicle(rng)
    n = int(rng.integers(2, 4))
    return {"vehicles": ["foton-dumper"] * n, "headway": float(rng.uniform(2.5, 8.0))}


def random_traffic_entries(rng: np.random.Generator, length: float) -> list[dict[str, Any]]:
    """Draw 1-3 valid traffic entries on a deck of ``length`` (m) in both directions.

    Each front axle starts up to 10 m before its entrance or on the deck's first 80 %, drives
    either way at 5-20 m/s, at constant speed, accelerating (0.5-3 m/s^2) or braking (1-4
    m/s^2, never so hard that it stops before the deck).
    """
    out = []
    for _ in range(int(rng.integers(1, 4))):
        direction = 1 if rng.random() < 0.5 else -1
        speed = float(rng.uniform(5.0, 20.0))
        p0 = float(rng.uniform(-10.0, 0.8 * length))  # along the path: 0 at its entrance
        r = rng.random()
        accel = 0.0 if r < 0.4 else float(rng.uniform(0.5, 3.0) if r < 0.7 else -rng.uniform(1, 4))
        if accel < 0.0 and p0 < 0.0:  # it must reach the deck: braking distance > -p0
            accel = max(accel, -0.9 * speed * speed / (2.0 * -p0))
        entry = {
            "vehicle": _traffic_vehicle(rng),
            "position": round(p0 if direction > 0 else length - p0, 6),
            "speed": direction * speed,
        }
        if accel != 0.0 or rng.random() < 0.3:
            entry["acceleration"] = accel
        out.append(entry)
    return out


#: the records a traffic runs (every one of ``simulate``)
_TRAFFIC_RECORDS = (
    "deflection",
    "bending_moment",
    "contact_force",
    "vehicle",
    "position",
    "static_deflection",
    "vehicle_acceleration",
    "contact_response",
)


def random_traffic(rng: np.random.Generator) -> dict[str, Any]:
    """Draw valid keyword arguments of ``simulate(traffic=...)``: a random mix on a small deck.

    Vehicles of every kind (independent axles, rigid bodies, articulated, platoons) in both
    directions, at constant speed, accelerating or braking, starting before, on or beyond the
    deck; the solver options a traffic takes (Newmark, the equilibrium start).
    """
    n = int(rng.integers(1, 3))
    spans = [round(float(rng.uniform(8.0, 20.0)), 2) for _ in range(n)]
    bridge: dict[str, Any] = {"spans": spans, **_section(rng)}
    bridge["element_length"] = round(min(spans) / int(rng.integers(3, 8)), 3)
    if rng.random() < 0.3:
        bridge["damping"] = _damping(rng)
    solver = random_solver(rng)
    for key in ("integrator", "rk_rtol", "initial_state"):  # a traffic runs Newmark, at rest
        solver.pop(key, None)
    solver["dt"] = 5e-4  # the stiffest of these decks' first modes is near 460 Hz
    out: dict[str, Any] = {
        "bridge": bridge,
        "traffic": random_traffic_entries(rng, sum(spans)),
        "road": random_road(rng),
        "seeds": [int(s) for s in rng.integers(0, 2**31, size=rng.integers(1, 4))],
        "record": tuple(
            str(x) for x in rng.choice(_TRAFFIC_RECORDS, size=rng.integers(0, 3), replace=False)
        ),
        **solver,
    }
    if rng.random() < 0.3:
        out["tail_time"] = float(rng.uniform(0.0, 0.3))
    if rng.random() < 0.3:
        out["monitor"] = [round(0.5 * spans[0], 3), round(0.3 * spans[0], 3)]
    return out


def random_env_kwargs(rng: np.random.Generator, env_id: str) -> dict[str, Any]:
    """Draw valid ``gymnasium.make`` keyword arguments of ``env_id`` with short episodes."""
    if env_id in ACTUATOR_IDS:  # the v1 ids and their v2 ids
        return random_v1_env_kwargs(rng, env_id)
    solver = random_solver(rng)
    dt = solver["dt"]
    steps = int(rng.choice([20, 50, 100, 200]))
    out: dict[str, Any] = {
        "bridge": random_bridge(rng),
        "vehicle": random_vehicle(rng),
        "road": random_road(rng),
        "decision_interval": round(steps * dt, 10),
        "max_episode_time": round(steps * dt * int(rng.integers(1, 4)), 10),
        **solver,
    }
    if rng.random() < 0.4:
        out["approach_length"] = float(rng.uniform(0.0, 10.0))
    if rng.random() < 0.3:
        out["tail_time"] = float(rng.uniform(0.0, 0.3))
    if env_id == CROSSING_ID:
        out["speed"] = float(rng.uniform(5.0, 30.0))
    elif env_id == SPEED_CONTROL_ID:
        lo = float(rng.uniform(3.0, 12.0))
        out["initial_speed_range"] = [lo, lo + float(rng.uniform(0.0, 6.0))]
        out["max_acceleration"] = float(rng.uniform(0.5, 3.0))
        if rng.random() < 0.3:
            out["speed"] = lo
    else:
        lo = float(rng.uniform(12.0, 20.0))
        out["initial_speed_range"] = [lo, lo + float(rng.uniform(0.0, 5.0))]
        out["target_speed"] = float(rng.uniform(2.0, 10.0))
        if rng.random() < 0.3:
            out["target_position"] = float(rng.uniform(0.0, 30.0))
    if rng.random() < 0.3:
        for key in ("progress_weight", "time_weight", "daf_weight", "comfort_weight"):
            if env_id != CROSSING_ID:
                out[key] = float(rng.uniform(0.0, 10.0))
    return out


def random_study(rng: np.random.Generator) -> dict[str, Any]:
    """Draw a valid study dict (``[study]`` and ``[env]`` tables) of a few small cells.

    Some are meeting studies (``study.meeting``) or traffic studies (``study.traffic``).
    """
    pool = [0.0, 4e-6, 16e-6, 64e-6, 256e-6, "D", "E"]
    k = int(rng.integers(1, 4))
    levels = [pool[i] for i in sorted(rng.choice(len(pool), size=k, replace=False))]
    speeds = sorted({round(float(v), 1) for v in rng.uniform(5.0, 30.0, size=rng.integers(1, 3))})
    study: dict[str, Any] = {
        "levels": levels,
        "conventions": str(rng.choice(["iso", "paper-literal", "paper-angular", "all"])),
        "speeds": [f"{v * 3.6:g} km/h" if rng.random() < 0.3 else v for v in speeds],
        "profiles": int(rng.integers(1, 6)),
        "seed": int(rng.integers(0, 1000)),
    }
    if study["conventions"] != "all" and rng.random() < 0.5:
        study["conventions"] = [study["conventions"]]
    env: dict[str, Any] = {
        "bridge": random_bridge(rng),
        "vehicle": random_vehicle(rng),
        "road": {"harmonics": int(rng.integers(4, 64))},
        "dt": float(rng.choice([5e-4, 1e-3])),
    }
    if rng.random() < 0.4:
        env["approach_length"] = float(rng.uniform(0.0, 10.0))
    r = rng.random()
    if r < 0.15:  # two vehicles meeting at midspan of span 1, each alone too (or not)
        study["meeting"] = {
            "vehicles": [_traffic_vehicle(rng), _traffic_vehicle(rng)],
            "points": ["midspan-1"],
            "speed_ratio": float(rng.uniform(0.5, 2.0)),
            "alone": bool(rng.random() < 0.5),
        }
        del env["vehicle"]
    elif r < 0.25:  # one traffic case: vehicles one behind the other from before the deck
        study.pop("speeds")
        study["traffic"] = [
            {"vehicle": _traffic_vehicle(rng), "position": -2.0 - 25.0 * k, "speed": v}
            for k, v in enumerate(rng.uniform(5.0, 20.0, size=rng.integers(1, 3)).tolist())
        ]
        del env["vehicle"]
        env.pop("approach_length", None)
    return {"study": study, "env": env}


#: the rigid-body vehicle presets with a payload model (any payload levels) and without one
#: (payload_levels = [1.0]: an articulated vehicle)
_V1_VEHICLES = ("foton-dumper-rigid", "two-axle-truck")
_V1_ARTICULATED = ("hs20-44", "five-axle-semitrailer")


def random_v1_env_kwargs(rng: np.random.Generator, env_id: str) -> dict[str, Any]:
    """Draw valid ``gymnasium.make`` keyword arguments of a v1 or v2 id with short episodes."""
    solver = random_solver(rng)
    solver.pop("initial_state", None)  # logic-control: independent axles only
    dt = solver["dt"]
    steps = int(rng.choice([20, 50, 100, 200]))
    sub = int(rng.choice([d for d in (1, 5, 10, 20) if steps % d == 0]))
    out: dict[str, Any] = {
        "bridge": random_bridge(rng),
        "road": random_road(rng),
        "decision_interval": round(steps * dt, 10),
        "actuator_interval": round(sub * dt, 10),
        "max_episode_time": round(steps * dt * int(rng.integers(1, 4)), 10),
        **solver,
    }
    if rng.random() < 0.15:
        out["vehicle"] = str(rng.choice(_V1_ARTICULATED))
        out["payload_levels"] = [1.0]
    else:
        vehicle = str(rng.choice(_V1_VEHICLES))
        if rng.random() < 0.2:  # the preset with its own actuator table
            actuator = {"max_jerk": float(rng.choice([2.0, 5.0, math.inf]))}
            out["vehicle"] = {"preset": vehicle, "actuator": actuator}
        else:
            out["vehicle"] = vehicle
        if rng.random() < 0.6:
            grid = [0.0, 0.25, 0.5, 0.75, 1.0]
            k = int(rng.integers(1, 4))
            out["payload_levels"] = [grid[i] for i in sorted(rng.choice(5, k, replace=False))]
    if rng.random() < 0.6:
        k = int(rng.integers(1, 4))
        picks = rng.choice(len(ROAD_CLASSES) - 3, k, replace=False)  # smooth ... E
        out["road_classes"] = [ROAD_CLASSES[int(i)] for i in picks]
    out["approach_length"] = float(rng.uniform(0.0, 10.0))  # the defaults' 30-50 m: long
    if rng.random() < 0.3:
        out["tail_time"] = float(rng.uniform(0.0, 0.3))
    braking = issubclass(ENV_DEFINITIONS[env_id].config_class, BrakingV1Config)
    lo = float(rng.uniform(12.0, 20.0) if braking else rng.uniform(3.0, 12.0))
    out["initial_speed_range"] = [lo, lo + float(rng.uniform(0.0, 5.0))]
    if rng.random() < 0.2:
        out["speed"] = lo
    for key in ("max_acceleration", "max_deceleration"):
        if rng.random() < 0.4:
            out[key] = float(rng.uniform(0.5, 5.0))
    if rng.random() < 0.4:
        out["observation"] = str(rng.choice(OBSERVATION_MODES))
        if out["observation"] == "preview" and rng.random() < 0.5:  # the road ahead's keys
            out["preview_points"] = int(rng.integers(1, 33))
            out["preview_distance"] = float(rng.uniform(0.5, 20.0))
            out["preview_noise"] = float(rng.uniform(0.0, 0.01))
    if rng.random() < 0.2:
        out["sensor_noise"] = float(rng.uniform(0.0, 0.5))
    if rng.random() < 0.2:  # the other speed-floor rule than the id's default
        out["speed_floor"] = str(rng.choice(SPEED_FLOORS))
    weights = ["time_weight", "daf_weight", "comfort_weight", "jerk_weight"]
    weights.append("target_weight" if braking else "speed_limit_weight")
    for key in weights:
        if rng.random() < 0.2:
            out[key] = float(rng.uniform(0.0, 10.0))
    if braking:
        out["target_speed"] = float(rng.uniform(2.0, 10.0))
        if rng.random() < 0.3:
            out["target_position"] = float(rng.uniform(0.0, 20.0))
    elif rng.random() < 0.3:
        out["speed_limit"] = float(rng.uniform(8.0, 20.0))
    return out


def small_bridge() -> dict[str, Any]:
    """Return a 10 m span of 5 elements (the warm-up's)."""
    return {"spans": [10.0], **_section(np.random.default_rng(0)), "element_length": 2.0}


def twelve_metre_span() -> dict[str, Any]:
    """Return a 12 m concrete span on a 1 m mesh (the soak's and the v1 option tests' deck)."""
    return {
        "spans": [12.0],
        "youngs_modulus": 3.5e10,
        "density": 2500.0,
        "area": 0.8,
        "second_moment": 0.1,
        "element_length": 1.0,
    }
