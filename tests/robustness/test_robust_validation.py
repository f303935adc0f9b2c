"""Validation audit: every field of every config object rejects bad values with a
``ConfigError`` (a ``ValueError``) naming the field, the value and what is allowed; unknown keys
get the nearest valid key; cross-field inconsistencies are caught; every error comes before any
simulation starts (and before the FE model is built, for the config checks)."""

from __future__ import annotations

import copy
import importlib
import math
import re
import warnings
from typing import Any

import gymnasium as gym
import numpy as np
import pytest

import vbi_env
from vbi_env import fuzz
from vbi_env.config import (
    MAX_ELEMENTS,
    RANGES,
    BridgeConfig,
    ConfigError,
    RoadConfig,
    ScenarioConfig,
    SolverConfig,
    VehicleConfig,
    config_to_dict,
)
from vbi_env.core import DtWarning, RoadModel, RoadProfile
from vbi_env.envs import task as envs_task
from vbi_env.envs.config import BrakingConfig, CrossingConfig, SpeedControlConfig
from vbi_env.envs.spec import (
    BRAKING_ID,
    CROSSING_ID,
    ENV_DEFINITIONS,
    SPEED_CONTROL_ID,
    V0_IDS,
    V1_IDS,
)

IDS = V0_IDS
SEC = {"youngs_modulus": 3e10, "density": 2500.0, "area": 1.0, "second_moment": 0.5}
BRIDGE = {"spans": [20.0], **SEC, "element_length": 1.0}
TWO_SPANS = {"spans": [20.0, 20.0], **SEC, "element_length": 1.0, "link_slab": {"length": 1.4}}
GENERAL = {
    "segments": [{"length": 20.0, **SEC}],
    "supports": [0.0, {"x": 20.0, "vertical_stiffness": 1e9, "rotational_stiffness": 0.0}],
    "element_length": 1.0,
}
ZONE = {"position": 5.0, "length": 2.0, "stiffness_reduction": 0.3, "mass_change": 0.1}
DAMAGED = {**BRIDGE, "damage": [ZONE, {**ZONE, "position": 15.0}]}
AXLE = {
    "body_mass": 5000.0,
    "axle_mass": 500.0,
    "suspension_stiffness": 1e6,
    "suspension_damping": 5e3,
    "tyre_stiffness": 3e6,
    "tyre_damping": 5e3,
}
VEHICLE = {
    "axles": [AXLE, dict(AXLE)],
    "axle_spacing": [3.0],
    "cg_height": 1.2,
    "engine": {"amplitude": 100.0, "frequency": 3.0, "phase": 0.0},
}
ROAD = {"gd": 1e-5, "band": [0.05, 2.0], "harmonics": 16, "waviness": 2.0, "patch_length": 0.1}

NOT_REAL = ["1.0", None, [], {}, 1j, True, object(), np.array([1.0, 2.0])]
NOT_FINITE = [math.nan, math.inf, -math.inf, np.float64("nan"), 10**400]


def assert_rejected(fn, field: str, value: Any = None) -> str:
    """``fn()`` raises ConfigError naming ``field`` (and ``value``) in the standard wording."""
    with pytest.raises(ConfigError) as info:
        fn()
    msg = str(info.value)
    assert isinstance(info.value, ValueError)
    assert field in msg, (field, msg)
    assert "is not allowed:" in msg or "unknown key" in msg, msg
    if value is not None and isinstance(value, float) and math.isfinite(value):
        assert repr(value) in msg or f"{value:g}" in msg, (value, msg)
    return msg


def _set(data: dict, path: tuple, value: Any) -> dict:
    out = copy.deepcopy(data)
    obj = out
    for p in path[:-1]:
        obj = obj[p]
    obj[path[-1]] = value
    return out


def _typo(key: str) -> str:
    """Swap the last two letters (or drop the last of a doubled pair)."""
    return key[:-1] if key[-1] == key[-2] else key[:-2] + key[-1] + key[-2]


def _name(prefix: str, path: tuple) -> str:
    out = prefix
    for p in path:
        out += f"[{p}]" if isinstance(p, int) else f".{p}"
    return out


# ------------------------------------------------------------------------------------------
# numeric fields: wrong type, non-finite, out of range
# ------------------------------------------------------------------------------------------

#: (coerce, base dict, prefix, path, a value below the range or None, one above or None)
NUMERIC_FIELDS = [
    (BridgeConfig.coerce, BRIDGE, "bridge", ("spans", 0), 0.0, 1e4),
    (BridgeConfig.coerce, BRIDGE, "bridge", ("youngs_modulus",), -1.0, 1e14),
    (BridgeConfig.coerce, BRIDGE, "bridge", ("density",), 0.0, 1e6),
    (BridgeConfig.coerce, BRIDGE, "bridge", ("area",), 0.0, 1e4),
    (BridgeConfig.coerce, BRIDGE, "bridge", ("second_moment",), 0.0, 1e5),
    (BridgeConfig.coerce, BRIDGE, "bridge", ("element_length",), 0.0, None),
    (BridgeConfig.coerce, BRIDGE, "bridge", ("support_vertical_stiffness",), 0.0, 1e17),
    (BridgeConfig.coerce, BRIDGE, "bridge", ("support_rotational_stiffness",), -1.0, 1e17),
    (BridgeConfig.coerce, TWO_SPANS, "bridge", ("link_slab", "length"), 0.0, 1e4),
    (BridgeConfig.coerce, TWO_SPANS, "bridge", ("link_slab", "area"), 0.0, 1e4),
    (BridgeConfig.coerce, TWO_SPANS, "bridge", ("link_slab", "second_moment"), 0.0, 1e5),
    (BridgeConfig.coerce, TWO_SPANS, "bridge", ("link_slab", "height"), 0.0, 1e3),
    (BridgeConfig.coerce, TWO_SPANS, "bridge", ("link_slab", "youngs_modulus"), 0.0, 1e14),
    (BridgeConfig.coerce, TWO_SPANS, "bridge", ("link_slab", "density"), 0.0, 1e6),
    (BridgeConfig.coerce, GENERAL, "bridge", ("segments", 0, "length"), 0.0, 1e4),
    (BridgeConfig.coerce, GENERAL, "bridge", ("segments", 0, "youngs_modulus"), 0.0, 1e14),
    (BridgeConfig.coerce, GENERAL, "bridge", ("segments", 0, "density"), 0.0, 1e6),
    (BridgeConfig.coerce, GENERAL, "bridge", ("segments", 0, "area"), 0.0, 1e4),
    (BridgeConfig.coerce, GENERAL, "bridge", ("segments", 0, "second_moment"), 0.0, 1e5),
    (BridgeConfig.coerce, GENERAL, "bridge", ("supports", 1, "x"), -1.0, 21.0),
    (BridgeConfig.coerce, GENERAL, "bridge", ("supports", 1, "vertical_stiffness"), 0.0, 1e17),
    (BridgeConfig.coerce, GENERAL, "bridge", ("supports", 1, "rotational_stiffness"), -1.0, 1e17),
    (BridgeConfig.coerce, DAMAGED, "bridge", ("damage", 1, "position"), -1.0, None),
    (BridgeConfig.coerce, DAMAGED, "bridge", ("damage", 1, "length"), 0.0, 1e4),
    (BridgeConfig.coerce, DAMAGED, "bridge", ("damage", 1, "stiffness_reduction"), -1.0, 1.0),
    (BridgeConfig.coerce, DAMAGED, "bridge", ("damage", 1, "mass_change"), -1.0, 1e3),
    (VehicleConfig.coerce, VEHICLE, "vehicle", ("axles", 1, "body_mass"), 0.0, 1e8),
    (VehicleConfig.coerce, VEHICLE, "vehicle", ("axles", 1, "axle_mass"), -1.0, 1e8),
    (VehicleConfig.coerce, VEHICLE, "vehicle", ("axles", 1, "suspension_stiffness"), 0.0, 1e13),
    (VehicleConfig.coerce, VEHICLE, "vehicle", ("axles", 1, "suspension_damping"), -1.0, 1e10),
    (VehicleConfig.coerce, VEHICLE, "vehicle", ("axles", 1, "tyre_stiffness"), 0.0, 1e13),
    (VehicleConfig.coerce, VEHICLE, "vehicle", ("axles", 1, "tyre_damping"), -1.0, 1e10),
    (VehicleConfig.coerce, VEHICLE, "vehicle", ("axle_spacing", 0), 0.0, 1e3),
    (VehicleConfig.coerce, VEHICLE, "vehicle", ("cg_height",), -1.0, 1e3),
    (VehicleConfig.coerce, VEHICLE, "vehicle", ("engine", "amplitude"), -1.0, 1e9),
    (VehicleConfig.coerce, VEHICLE, "vehicle", ("engine", "frequency"), -1.0, 1e5),
    (VehicleConfig.coerce, VEHICLE, "vehicle", ("engine", "phase"), None, None),
    (RoadConfig.coerce, ROAD, "road", ("gd",), -1.0, 2.0),
    (RoadConfig.coerce, ROAD, "road", ("band", 0), 0.0, None),
    (RoadConfig.coerce, ROAD, "road", ("band", 1), None, 1e3),
    (RoadConfig.coerce, ROAD, "road", ("harmonics",), 0, 10**6),
    (RoadConfig.coerce, ROAD, "road", ("waviness",), -1.0, 6.0),
    (RoadConfig.coerce, ROAD, "road", ("patch_length",), -1.0, 100.0),
    (SolverConfig.coerce, {}, "solver", ("dt",), 0.0, 2.0),
    (SolverConfig.coerce, {}, "solver", ("modal_cutoff",), 0.0, None),
    (SolverConfig.coerce, {}, "solver", ("rk_rtol",), 0.0, 1.0),
    (SolverConfig.coerce, {}, "solver", ("rk_atol",), 0.0, 2.0),
    (SolverConfig.coerce, {}, "solver", ("modes",), 0, None),
    (ScenarioConfig.coerce, {}, "scenario", ("speed",), 0.0, None),
    (ScenarioConfig.coerce, {}, "scenario", ("approach_length",), -1.0, 1e5),
    (ScenarioConfig.coerce, {}, "scenario", ("tail_time",), -1.0, 1e5),
    (ScenarioConfig.coerce, {"monitor": [5.0]}, "scenario", ("monitor", 0), -1.0, None),
]


def _field_id(case) -> str:
    return _name(case[2], case[3])


@pytest.mark.parametrize("case", NUMERIC_FIELDS, ids=_field_id)
def test_every_numeric_field_rejects_bad_values(case):
    coerce, base, prefix, path, low, high = case
    coerce(copy.deepcopy(base))  # the base is valid
    field = _name(prefix, path)
    optional = path in {("modes",), ("engine", "amplitude"), ("engine", "phase")}
    for bad in NOT_REAL + NOT_FINITE:
        if bad is None and (optional or path[-1] in {"youngs_modulus", "density"}):
            continue  # None means "default"/"from the spans" there
        if isinstance(bad, np.ndarray) and path[-1] in {"amplitude", "phase"}:
            continue  # per-axle lists
        rigid = str(path[-1]).endswith(("vertical_stiffness", "rotational_stiffness"))
        if rigid and isinstance(bad, float) and bad == math.inf:
            continue  # inf: a rigid pin / a clamp
        if bad is None and path[-1] == "tyre_damping":
            continue  # None: no tyre damping
        assert_rejected(lambda b=bad: coerce(_set(base, path, b)), field)
    for bad in (low, high):
        if bad is not None:
            assert_rejected(lambda b=bad: coerce(_set(base, path, b)), field, bad)


def test_numpy_scalars_are_accepted_and_converted():
    cfg = BridgeConfig.coerce(
        {**BRIDGE, "spans": np.array([20.0]), "density": np.float32(2500.0), "area": np.int64(1)}
    )
    assert cfg.spans == (20.0,) and cfg.density == (2500.0,) and cfg.area == (1.0,)
    assert type(cfg.spans[0]) is float and type(cfg.area[0]) is float
    solver = SolverConfig.coerce({"modes": np.int64(4), "interaction": np.bool_(False)})
    assert solver.modes == 4 and solver.interaction is False
    assert ScenarioConfig.coerce({"direction": np.int64(-1)}).direction == -1
    # a 0-d array is a scalar (it was iterated and crashed with TypeError)
    assert BridgeConfig.coerce({**BRIDGE, "density": np.array(2500.0)}).density == (2500.0,)


@pytest.mark.parametrize(
    ("coerce", "data", "field"),
    [
        (SolverConfig.coerce, {"modes": np.array([1, 2])}, "solver.modes"),  # was: ambiguous
        (SolverConfig.coerce, {"modes": "all"}, "solver.modes"),
        (SolverConfig.coerce, {"integrator": np.array(["newmark"])}, "solver.integrator"),
        (SolverConfig.coerce, {"interaction": 1}, "solver.interaction"),
        (SolverConfig.coerce, {"static_correction": "yes"}, "solver.static_correction"),
        (SolverConfig.coerce, {"backend": "cuda"}, "solver.backend"),
        (SolverConfig.coerce, {"contact": ["linear"]}, "solver.contact"),
        (ScenarioConfig.coerce, {"direction": True}, "scenario.direction"),  # was accepted
        (ScenarioConfig.coerce, {"direction": np.array([1, 1])}, "scenario.direction"),
        (ScenarioConfig.coerce, {"direction": 0}, "scenario.direction"),
        (ScenarioConfig.coerce, {"monitor": []}, "scenario.monitor"),
        (ScenarioConfig.coerce, {"monitor": "10"}, "scenario.monitor"),
        (ScenarioConfig.coerce, {"monitor": {5.0}}, "scenario.monitor"),
        (RoadConfig.coerce, {"class": "Z"}, "road.class"),
        (RoadConfig.coerce, {"class": 3}, "road.class"),
        (RoadConfig.coerce, {"class": "A", "class_value": "max"}, "road.class_value"),
        (RoadConfig.coerce, {"gd": 1e-5, "convention": "ISO"}, "road.convention"),
        (RoadConfig.coerce, {"gd": 1e-5, "band": [0.1]}, "road.band"),
        (RoadConfig.coerce, {"gd": 1e-5, "band": np.array(0.1)}, "road.band"),
        (RoadConfig.coerce, {"gd": 1e-5, "harmonics": 2.5}, "road.harmonics"),
        (RoadConfig.coerce, 5, "road"),
        (VehicleConfig.coerce, {**VEHICLE, "name": 3}, "vehicle.name"),
        (VehicleConfig.coerce, {**VEHICLE, "axles": {"a": AXLE}}, "vehicle.axles"),
        (
            VehicleConfig.coerce,
            {**VEHICLE, "axles": [AXLE] * 101, "axle_spacing": [1.0] * 100},
            "vehicle.axles",
        ),
        (
            VehicleConfig.coerce,
            {**VEHICLE, "engine": {"amplitude": [1.0, 2.0, 3.0]}},
            "vehicle.engine.amplitude",
        ),
        (VehicleConfig.coerce, "truck", "vehicle"),
        (BridgeConfig.coerce, {**BRIDGE, "name": None}, "bridge.name"),
        (BridgeConfig.coerce, {**BRIDGE, "spans": 20.0}, "bridge.spans"),
        (BridgeConfig.coerce, {**BRIDGE, "youngs_modulus": [3e10, 3e10]}, "bridge.youngs_modulus"),
        (
            BridgeConfig.coerce,
            {**BRIDGE, "damping": {"ratio": 0.02, "modes": [1]}},
            "bridge.damping.modes",
        ),
        (
            BridgeConfig.coerce,
            {**BRIDGE, "damping": {"ratio": 0.02, "modes": [2, 2]}},
            "bridge.damping.modes",
        ),
        (BridgeConfig.coerce, {**BRIDGE, "damping": "light"}, "bridge.damping"),
        (
            BridgeConfig.coerce,
            {**TWO_SPANS, "link_slab": {"supports": "middle"}},
            "bridge.link_slab.supports",
        ),
        (BridgeConfig.coerce, {**GENERAL, "segments": np.array([1.0])}, "bridge.segments"),
        (BridgeConfig.coerce, "nguyen", "bridge"),
    ],
)
def test_choices_flags_lists_and_names_are_checked(coerce, data, field):
    assert_rejected(lambda: coerce(data), field)


# ------------------------------------------------------------------------------------------
# unknown keys
# ------------------------------------------------------------------------------------------

#: (coerce, base, the mapping to add the key to (path), its valid keys' source)
KEY_LEVELS = [
    (BridgeConfig.coerce, BRIDGE, ()),
    (BridgeConfig.coerce, TWO_SPANS, ("link_slab",)),
    (BridgeConfig.coerce, {**BRIDGE, "damping": {"ratio": 0.02}}, ("damping",)),
    (BridgeConfig.coerce, GENERAL, ("segments", 0)),
    (BridgeConfig.coerce, GENERAL, ("supports", 1)),
    (BridgeConfig.coerce, DAMAGED, ("damage", 1)),
    (VehicleConfig.coerce, VEHICLE, ()),
    (VehicleConfig.coerce, VEHICLE, ("axles", 0)),
    (VehicleConfig.coerce, VEHICLE, ("engine",)),
    (RoadConfig.coerce, ROAD, ()),
    (SolverConfig.coerce, {"dt": 1e-3, "integrator": "newmark", "modal_cutoff": 90.0}, ()),
    (ScenarioConfig.coerce, {"speed": 10.0}, ()),
]


@pytest.mark.parametrize(("coerce", "base", "path"), KEY_LEVELS, ids=lambda v: str(v)[:40])
def test_typos_of_every_key_suggest_the_key(coerce, base, path):
    target = base
    for p in path:
        target = target[p]
    for key in list(target):
        if len(key) < 4:
            continue
        typo = _typo(key)
        data = copy.deepcopy(base)
        obj = data
        for p in path:
            obj = obj[p]
        obj[typo] = obj.pop(key)
        msg = assert_rejected(lambda d=data: coerce(d), typo)
        assert f"did you mean {key!r}" in msg, msg


@pytest.mark.parametrize("env_id", IDS)
def test_typos_of_every_env_key_suggest_the_key(env_id):
    defaults = gym.make(env_id).unwrapped.default_config()
    assert len([k for k in defaults if len(k) >= 4]) >= 10  # the loop below checks something
    for key in defaults:
        if len(key) < 4:
            continue
        typo = _typo(key)
        msg = assert_rejected(lambda t=typo, k=key: gym.make(env_id, **{t: defaults[k]}), typo)
        assert f"did you mean {key!r}" in msg, msg
    msg = assert_rejected(lambda: vbi_env.simulate(sped=3.0), "sped")
    assert "did you mean 'speed'" in msg


# ------------------------------------------------------------------------------------------
# env configs: every key
# ------------------------------------------------------------------------------------------

ENV_CLASSES = {
    CROSSING_ID: CrossingConfig,
    SPEED_CONTROL_ID: SpeedControlConfig,
    BRAKING_ID: BrakingConfig,
}
#: keys that take None / objects / choices, tested elsewhere
NON_NUMERIC = {
    "bridge",
    "vehicle",
    "road",
    "integrator",
    "modes",
    "static_correction",
    "interaction",
    "initial_state",
    "contact",
    "backend",
    "monitor",
    "initial_speed_range",
}


@pytest.mark.parametrize("env_id", IDS)
def test_every_numeric_env_key_rejects_bad_values(env_id):
    cls = ENV_CLASSES[env_id]
    defaults = cls.default_config()
    for key, value in defaults.items():
        if key in NON_NUMERIC:
            continue
        field = f"{env_id}.{key}"
        for bad in (math.nan, math.inf, "1", [1.0], True, -1.0, 1e300):
            if bad == 1e300 and key in {"max_episode_time", "modal_cutoff", "target_position"}:
                continue  # no upper bound of their own
            if bad == 1e300 and key == "speed":
                continue  # the control tasks check it against max_speed; Crossing has none
            msg = assert_rejected(lambda b=bad, k=key: cls.from_kwargs(**{k: b}), key)
            assert field in msg or key in msg, msg
        if value is None:
            cls.from_kwargs(**{key: None})  # None is a documented value there


@pytest.mark.parametrize("env_id", IDS)
def test_env_limits_on_decisions_weights_and_accelerations(env_id):
    cls = ENV_CLASSES[env_id]
    assert_rejected(
        lambda: cls.from_kwargs(dt=1e-5, decision_interval=1.5), f"{env_id}.decision_interval"
    )
    if env_id == CROSSING_ID:
        return
    assert_rejected(lambda: cls.from_kwargs(daf_weight=1e7), f"{env_id}.daf_weight")
    assert_rejected(lambda: cls.from_kwargs(max_deceleration=1e3), f"{env_id}.max_deceleration")
    if env_id == SPEED_CONTROL_ID:
        assert_rejected(lambda: cls.from_kwargs(max_acceleration=1e3), "max_acceleration")
        assert_rejected(lambda: cls.from_kwargs(speed_limit_weight=1e300), "speed_limit_weight")
    else:
        assert_rejected(lambda: cls.from_kwargs(target_weight=1e300), "target_weight")


# ------------------------------------------------------------------------------------------
# cross-field consistency
# ------------------------------------------------------------------------------------------

CROSS = [
    (BridgeConfig.coerce, {**BRIDGE, "damping": {"ratio": 0.02, "mass_coeff": 0.1}}, "not both"),
    (BridgeConfig.coerce, {**BRIDGE, "damping": {"mass_coeff": 0.1, "modes": [2, 3]}}, "modes"),
    (BridgeConfig.coerce, {**BRIDGE, "link_slab": {"length": 1.0}}, "two spans"),
    (BridgeConfig.coerce, {**BRIDGE, "element_length": 25.0}, "shortest span"),
    (BridgeConfig.coerce, {**GENERAL, "spans": [20.0]}, "not used with 'segments'"),
    (BridgeConfig.coerce, {**GENERAL, "support_vertical_stiffness": 1e9}, "each support"),
    (BridgeConfig.coerce, {**GENERAL, "supports": [0.0, 0.0]}, "distinct"),
    (BridgeConfig.coerce, {**GENERAL, "supports": [0.0, 30.0]}, "on the deck"),
    (BridgeConfig.coerce, {**GENERAL, "supports": []}, "needs supports"),
    (BridgeConfig.coerce, {**GENERAL, "supports": [10.0]}, "mechanism"),
    (BridgeConfig.coerce, {**BRIDGE, "spans": [600.0, 600.0]}, f"at most {MAX_ELEMENTS}"),
    (BridgeConfig.coerce, {**BRIDGE, "element_length": 0.001}, f"at most {MAX_ELEMENTS}"),
    (BridgeConfig.coerce, {**BRIDGE, "damage": [ZONE, ZONE]}, "overlaps bridge.damage[0]"),
    (BridgeConfig.coerce, {**BRIDGE, "damage": [{**ZONE, "position": 19.5}]}, "on the deck"),
    (BridgeConfig.coerce, {**GENERAL, "damage": [{**ZONE, "position": 0.5}]}, "[0, 20] m"),
    (VehicleConfig.coerce, {"axles": [{**AXLE, "tyre_stiffness": None}]}, "tyre stiffness"),
    (VehicleConfig.coerce, {"axles": [{**AXLE, "axle_mass": 0.0}]}, "axle_mass"),
    (
        VehicleConfig.coerce,
        {"axles": [{**AXLE, "axle_mass": 0.0, "tyre_stiffness": None, "tyre_damping": 5.0}]},
        "tyre_damping",
    ),
    (VehicleConfig.coerce, {"axles": [AXLE, AXLE], "axle_spacing": []}, "axle_spacing"),
    (VehicleConfig.coerce, {"axles": [AXLE], "engine": {"amplitude": 10.0}}, "frequency"),
    (RoadConfig.coerce, {"class": "A", "gd": 1e-5}, "not both"),
    (RoadConfig.coerce, {"gd": 1e-5, "band": [2.0, 1.0]}, "increasing"),
    (RoadConfig.coerce, {"gd": 1e-5, "band": [0.1, 50.0]}, "road.band[1]"),
    (RoadConfig.coerce, {"gd": 1e-5, "band": [1e-6, 2.0]}, "road.band[0]"),
]


@pytest.mark.parametrize(("coerce", "data", "match"), CROSS, ids=lambda v: str(v)[:50])
def test_cross_field_inconsistencies(coerce, data, match):
    with pytest.raises(ConfigError, match=re.escape(match)):
        coerce(data)


def test_angular_band_limit_is_in_rad_per_m():
    hi = 2 * math.pi * RANGES["band"][1]
    RoadConfig.coerce({"gd": 1e-5, "band": [0.07, hi], "convention": "paper-angular"})
    assert_rejected(
        lambda: RoadConfig.coerce({"gd": 1e-5, "band": [0.07, 1.01 * hi]}), "road.band[1]"
    )


def test_a_support_within_rounding_of_a_segment_end_is_on_it():
    """Rounding noise (a mirrored deck's L - x) neither fails nor leaves a sliver element."""
    seg = {"length": 10.0, **SEC}
    L = 10.0 + 10.0
    noisy = {
        "segments": [seg, seg],
        "supports": [-1e-13, 10.0 + 2e-12, L - 3e-13],
        "element_length": 1.0,
    }
    clean = {"segments": [seg, seg], "supports": [0.0, 10.0, L], "element_length": 1.0}
    a, b = vbi_env.build_bridge(noisy), vbi_env.build_bridge(clean)
    assert len(a.element_length) == len(b.element_length)
    assert a.element_length.min() > 0.8
    np.testing.assert_allclose(a.natural_frequencies(3), b.natural_frequencies(3), rtol=1e-9)


def test_sliver_elements_and_ill_conditioned_meshes_are_refused():
    sliver = {
        "segments": [{"length": 7.921, **SEC}],
        "supports": [0.0, 7.92],
        "element_length": 2.64,
    }
    assert_rejected(lambda: vbi_env.build_bridge(sliver), "bridge.element_length")
    # a quarter point close to a segment end is dropped instead of making a sliver element
    near = {
        "segments": [{"length": 10.0, **SEC}, {"length": 10.02, **SEC}],
        "supports": [0.0, 20.02],
        "element_length": 0.5,
    }
    b = vbi_env.build_bridge(near)
    assert b.element_length.min() > 0.2
    exact = (math.pi / 20.02) ** 2 * math.sqrt(3e10 * 0.5 / 2500.0) / (2 * math.pi)
    assert b.natural_frequencies(1)[0] == pytest.approx(exact, rel=1e-4)


def test_an_ill_conditioned_mesh_is_refused_by_the_eigen_check(monkeypatch):
    """The backstop behind the sliver check: eigenvalues spread beyond double precision."""
    import vbi_env.core.bridge as bridge_mod

    monkeypatch.setattr(bridge_mod, "MIN_ELEMENT_FRACTION", 0.0)
    sliver = {
        "segments": [{"length": 7.921, **SEC}],
        "supports": [0.0, 7.92],
        "element_length": 2.64,
    }
    msg = assert_rejected(lambda: vbi_env.build_bridge(sliver).natural_frequencies(1), "bridge")
    assert "ill-conditioned" in msg


def test_config_round_trips_through_plain_dicts():
    """config_to_dict -> coerce gives the same config (failed for coefficient damping)."""
    rng = np.random.default_rng(7)
    damped = {**BRIDGE, "damping": {"mass_coeff": 0.2, "stiffness_coeff": 1e-4}}
    cfg = BridgeConfig.coerce(damped)
    assert BridgeConfig.coerce(config_to_dict(cfg)) == cfg
    for _ in range(60):
        for coerce, make in (
            (BridgeConfig.coerce, fuzz.random_bridge),
            (VehicleConfig.coerce, fuzz.random_vehicle),
            (RoadConfig.coerce, fuzz.random_road),
        ):
            cfg = coerce(make(rng))
            assert coerce(config_to_dict(cfg)) == cfg
        solver = SolverConfig.coerce(fuzz.random_solver(rng))
        assert SolverConfig.coerce(config_to_dict(solver)) == solver
    v1 = {i: ENV_DEFINITIONS[i].config_class for i in V1_IDS}
    for env_id, cls in {**ENV_CLASSES, **v1}.items():
        for _ in range(10):
            cfg = cls.from_kwargs(**fuzz.random_env_kwargs(rng, env_id))
            assert cls.from_kwargs(**cfg.to_dict()) == cfg


# ------------------------------------------------------------------------------------------
# simulate's own arguments
# ------------------------------------------------------------------------------------------


def _profile(road=None, **change) -> RoadProfile:
    model = RoadModel(RoadConfig.coerce(road or {"class": "B", "harmonics": 8}))
    p = model.sample(np.random.default_rng(0))
    kw = {"wavenumbers": p.wavenumbers, "amplitudes": p.amplitudes, "phases": p.phases, **change}
    return RoadProfile(**kw)


@pytest.mark.parametrize(
    ("kwargs", "field"),
    [
        ({"seeds": 1.5}, "seeds"),
        ({"seeds": [0, -1]}, "seeds[1]"),
        ({"seeds": ["a"]}, "seeds[0]"),
        ({"record": 5}, "record"),  # was: TypeError
        ({"record": [["deflection"]]}, "record[0]"),  # was: TypeError (unhashable)
        ({"record": ("deflections",)}, "record"),
        ({"chunk_steps": 0}, "chunk_steps"),
        ({"chunk_steps": 10**6}, "chunk_steps"),
        ({"progress": 3}, "progress"),  # was: TypeError in the middle of the run
        ({"profiles": []}, "profiles"),
        ({"profiles": [1, 2]}, "profiles[0]"),  # was: AttributeError
        ({"profiles": [_profile()], "seeds": [1]}, "seeds"),  # seeds silently ignored
        (
            {
                "road": {"class": "B", "harmonics": 8},
                "profiles": [_profile(), _profile(wavenumbers=_profile().wavenumbers * 0.9)],
            },
            "profiles[1].wavenumbers",
        ),  # was: the first profile's wavenumbers used for both
        (
            {
                "road": {"class": "B", "harmonics": 8, "band": [0.011, 1.0]},
                "profiles": [_profile()],
            },
            "profiles[0].wavenumbers",
        ),  # too short for the table
        ({"monitor": [0.0]}, "monitor[0]"),  # on a pin: was a silent NaN DAF
        ({"monitor": [5.0, 22.35]}, "monitor[1]"),
        ({"speed": 1e-5}, "speed"),  # 4.6e9 steps: was a MemoryError / a hang
        ({"speed": 1e300}, "speed"),  # crosses in 0 steps: was a silent NaN DAF
        ({"dt": 1e-7}, "speed"),
        ({"direction": 2}, "direction"),
        ({"approach_length": 2e4}, "approach_length"),
        ({"tail_time": -1.0}, "tail_time"),
        ({"modes": 10_000}, "modes"),
        ({"dt": 0.05}, "dt"),
    ],
    # ids without object addresses (a RoadProfile's repr): the same ids in every process, as
    # pytest-xdist's workers need
    ids=lambda v: re.sub(r" at 0x[0-9a-f]+", "", str(v))[:60],
)
def test_bad_simulate_arguments_are_refused_before_it_runs(kwargs, field, monkeypatch):
    sim_mod = importlib.import_module("vbi_env.core.simulate")

    def no_run(*a, **k):
        raise AssertionError("a Simulator was built before the error")

    monkeypatch.setattr(sim_mod, "Simulator", no_run)
    assert_rejected(lambda: vbi_env.simulate("simply-supported", **kwargs), field)


@pytest.mark.filterwarnings("ignore::vbi_env.core.DtWarning")
def test_road_table_memory_is_bounded_before_it_runs(monkeypatch):
    """simulate and the envs refuse it in the one crossing plan (core/plan.py)."""
    plan_mod = importlib.import_module("vbi_env.core.plan")

    monkeypatch.setattr(plan_mod, "MAX_ROAD_TABLE_BYTES", 2**20)
    msg = assert_rejected(
        lambda: vbi_env.simulate("simply-supported", road="A", seeds=list(range(100))),
        "approach_length/tail_time/speed",
    )
    assert "GiB" in msg
    assert_rejected(
        lambda: gym.make(
            SPEED_CONTROL_ID, bridge="simply-supported", max_speed=60.0, tail_time=100.0
        ),
        "approach_length/tail_time/speed",
    )


def test_monitoring_a_free_end_is_refused_and_the_tip_side_works():
    cantilever = {
        "segments": [{"length": 10.0, **SEC}],
        "supports": [{"x": 0.0, "rotational_stiffness": math.inf}],
        "element_length": 1.0,
    }
    assert_rejected(lambda: vbi_env.simulate(cantilever, monitor=[10.0]), "monitor[0]")
    res = vbi_env.simulate(cantilever, monitor=[9.5], record=())
    assert np.isfinite(res.daf_all).all() and np.isfinite(res.daf_moment).all()
    res = vbi_env.simulate(cantilever, record=())  # default monitors (crashed: no spans)
    np.testing.assert_allclose(res.monitor, [5.0, 2.5, 7.5])
    assert np.isfinite(res.daf_all).all()


def test_road_profile_arrays_are_checked():
    p = _profile()
    for kw, field in (
        ({"amplitudes": p.amplitudes[:-1]}, "amplitudes/phases"),
        ({"phases": np.full_like(p.phases, np.nan)}, "phases"),
        ({"wavenumbers": -p.wavenumbers}, "wavenumbers"),
        ({"wavenumbers": []}, "wavenumbers"),
        ({"amplitudes": "x"}, "amplitudes"),
    ):
        with pytest.raises(ValueError, match=re.escape(field)):
            _profile(**kw)


def test_non_uniform_wavenumbers_are_tabulated_exactly():
    """The road table's chirp transform needs equally spaced wavenumbers; other profiles are
    summed exactly (they were tabulated as if equally spaced: a silently wrong road)."""
    from vbi_env.core import RoadTable

    w = np.array([0.5, 0.9, 2.0, 3.1])
    p = RoadProfile(w, [0.01, 0.005, 0.002, 0.001], [0.1, 1.0, 2.0, 3.0])
    table = RoadTable([p], -5.0, 30.0)
    x = np.linspace(-4.0, 29.0, 301)
    r, dr = table.evaluate(x)
    np.testing.assert_allclose(r[0], p.elevation(x), atol=1e-9)
    np.testing.assert_allclose(dr[0], p.slope(x), atol=1e-8)


# ------------------------------------------------------------------------------------------
# errors come before any long computation
# ------------------------------------------------------------------------------------------

#: config errors of gymnasium.make: raised before the FE model is even built
ENV_CONFIG_ERRORS = [
    (CROSSING_ID, {"bridge": {**BRIDGE, "spans": [math.nan]}}),
    (CROSSING_ID, {"bridge": {**BRIDGE, "element_length": 1e-3}}),
    (CROSSING_ID, {"vehicle": {**VEHICLE, "cg_height": -1.0}}),
    (CROSSING_ID, {"road": {"class": "A", "harmonics": 0}}),
    (CROSSING_ID, {"dt": "0.001"}),
    (CROSSING_ID, {"speed": math.inf}),
    (SPEED_CONTROL_ID, {"initial_speed_range": [10.0, 5.0]}),
    (SPEED_CONTROL_ID, {"max_acceleration": 0.0}),
    (BRAKING_ID, {"target_speed": 0.5}),
    (BRAKING_ID, {"decision_interval": 0.0105}),
]


@pytest.mark.parametrize(("env_id", "kwargs"), ENV_CONFIG_ERRORS, ids=lambda v: str(v)[:50])
def test_env_config_errors_come_before_the_model_is_built(env_id, kwargs, monkeypatch):
    def no_model(*a, **k):
        raise AssertionError("the model was built before the error")

    monkeypatch.setattr(envs_task, "build_model", no_model)
    for make in (
        lambda: gym.make(env_id, **kwargs),
        lambda: gym.make_vec(env_id, 2, vectorization_mode="vector_entry_point", **kwargs),
    ):
        with pytest.raises(ConfigError):
            make()


#: model-level errors (need the FE model): raised before any simulation
ENV_MODEL_ERRORS = [
    (CROSSING_ID, {"dt": 0.05}),
    (CROSSING_ID, {"modes": 10_000}),
    (CROSSING_ID, {"monitor": [100.0]}),
    (SPEED_CONTROL_ID, {"bridge": {**GENERAL, "supports": [10.0]}}),
    (BRAKING_ID, {"target_position": 1e3}),
]


@pytest.mark.parametrize(("env_id", "kwargs"), ENV_MODEL_ERRORS, ids=lambda v: str(v)[:50])
def test_env_model_errors_come_before_any_simulation(env_id, kwargs, monkeypatch):
    def no_sim(*a, **k):
        raise AssertionError("a Simulator was built before the error")

    monkeypatch.setattr(envs_task, "Simulator", no_sim)
    with pytest.raises(ConfigError), warnings.catch_warnings():
        warnings.simplefilter("ignore", DtWarning)
        gym.make(env_id, **kwargs)


# ------------------------------------------------------------------------------------------
# the study layer (vbi_env/study): validated before anything runs
# ------------------------------------------------------------------------------------------


def _study():
    return pytest.importorskip("vbi_env.study.config").StudyConfig


@pytest.mark.parametrize(
    ("data", "field"),
    [
        ({"study": {"sped": 1}}, "sped"),
        ({"study": {"levels": [math.nan]}}, "config.study.levels[0]"),
        ({"study": {"speeds": [math.inf]}}, "config.study.speeds[0]"),
        ({"study": {"speeds": ["fast"]}}, "config.study.speeds[0]"),
        ({"study": {"profiles": 0}}, "config.study.profiles"),
        ({"study": {"conventions": ["isoo"]}}, "config.study.conventions[0]"),
        ({"env": {"dt": math.nan}}, "config.env.dt"),
        ({"env": {"speed": 3}}, "config.env.speed"),
        ({"env": {"approach_length": 1e9}}, "config.env.approach_length"),
    ],
    ids=lambda v: str(v)[:40],
)
def test_study_config_uses_the_same_validation_layer(data, field):
    cls = _study()
    assert_rejected(lambda: cls.from_dict(data).validate_cells(), field)


def test_study_bad_dt_type_is_a_config_error():
    with pytest.raises(ConfigError, match="dt"):
        _study().from_dict({"env": {"dt": []}}).validate_cells()


def test_study_refuses_a_monitor_on_a_support_before_running():
    with pytest.raises(ConfigError, match="monitor"):
        _study().from_dict({"env": {"monitor": [0.0]}}).validate_cells()


def test_study_refuses_a_cell_that_needs_too_many_steps_before_running():
    with pytest.raises(ConfigError, match="speed"):
        _study().from_dict({"study": {"speeds": [1e-6]}}).validate_cells()


def test_study_bounds_the_number_of_profiles():
    with pytest.raises(ConfigError, match="profiles"):
        _study().from_dict({"study": {"profiles": 10**12}}).validate_cells()


@pytest.mark.parametrize(
    ("monitor", "message"),
    [
        ([[], 2.07], r"simulate\.monitor\[0\] = \[\] is not allowed: must be a real number"),
        ([5.0, np.nan], r"simulate\.monitor\[1\] = nan"),
        (True, r"simulate\.monitor = True is not allowed"),
        ([], r"simulate\.monitor = \[\] is not allowed: must be a list with at least 1"),
    ],
)
def test_simulate_monitor_shapes_are_validated(monitor, message):
    """Found by scripts/fuzz.py (seed 13): a nested list reached numpy's own ValueError."""
    with pytest.raises(ConfigError, match=message):
        vbi_env.simulate(monitor=monitor, record=())


@pytest.mark.parametrize("monitor", [np.array(20.0), np.int64(20), np.float64(20.0), 20])
def test_simulate_accepts_a_scalar_monitor_of_any_real_type(monitor):
    assert vbi_env.simulate(monitor=monitor, record=()).daf_all.shape == (1, 1)
