"""The key declarations themselves: every key has a doc, a unit, a default that passes its own
check, and every declared range is enforced with an error naming the key."""

from __future__ import annotations

import math
import re

import pytest

from vbi_env import presets
from vbi_env.config import (
    AxleConfig,
    BridgeConfig,
    DamageZoneConfig,
    DampingConfig,
    EngineConfig,
    LinkSlabConfig,
    RoadConfig,
    ScenarioConfig,
    SegmentConfig,
    SolverConfig,
    SupportConfig,
    VehicleConfig,
)
from vbi_env.config.declare import (
    NO_UNIT,
    REQUIRED,
    declared,
    defaults_of,
    describe,
    keys_of,
)
from vbi_env.config.platoon import coerce_platoon
from vbi_env.config.rigid_vehicle import (
    ActuatorConfig,
    BodyConfig,
    RigidAxleConfig,
    RigidVehicleConfig,
    TrailerConfig,
)
from vbi_env.envs.config import BrakingConfig, CrossingConfig, SpeedControlConfig
from vbi_env.errors import ConfigError
from vbi_env.presets import vehicle_preset
from vbi_env.study.config import STUDY_KEYS, StudyConfig

ENV_CLASSES = (CrossingConfig, SpeedControlConfig, BrakingConfig)
CLASSES = (
    BridgeConfig,
    DampingConfig,
    LinkSlabConfig,
    SegmentConfig,
    SupportConfig,
    DamageZoneConfig,
    VehicleConfig,
    AxleConfig,
    EngineConfig,
    RigidVehicleConfig,
    BodyConfig,
    TrailerConfig,
    RigidAxleConfig,
    ActuatorConfig,
    RoadConfig,
    SolverConfig,
    ScenarioConfig,
    *ENV_CLASSES,
    StudyConfig,
)
#: SI units a key may carry (NO_UNIT: dimensionless or not a number).
UNITS = {
    NO_UNIT,
    "m",
    "m/s",
    "m/s^2",
    "m/s^3",
    "s",
    "Hz",
    "rad",
    "cycle/m",
    "kg",
    "kg/m^3",
    "kg m^2",
    "m^2",
    "m^3",
    "m^4",
    "Pa",
    "N",
    "N/m",
    "N s/m",
    "N m/rad",
    "N m",
    "1/s",
}

SEGMENT = {"length": 10.0, "youngs_modulus": 3e10, "density": 2500.0, "area": 1.0}
SEGMENT["second_moment"] = 0.5


def _keys(cls):
    return [(cls, d) for d in declared(cls)]


ALL = [pair for cls in CLASSES for pair in _keys(cls)]


def _id(pair):
    return f"{pair[0].__name__}.{pair[1].key}"


@pytest.mark.parametrize("pair", ALL, ids=_id)
def test_every_key_has_a_one_line_doc_a_unit_and_describes_what_is_allowed(pair):
    _, d = pair
    p = d.param
    assert p.doc and "\n" not in p.doc
    assert p.unit in UNITS, f"unit {p.unit!r}: an SI unit or NO_UNIT"
    if p.kind in ("real", "int") and p.unit == NO_UNIT:
        assert "weight" in d.key or d.key in {
            "ratio",
            "waviness",
            "rk_rtol",
            "rk_atol",
            "harmonics",
            "profiles",
            "seed",
            "chunk_size",
            "first_axle",
            "rolling_resistance",
            "stiffness_reduction",
            "mass_change",
        }, f"{d.key}: a number without a unit must be dimensionless"
    assert p.describe_allowed()
    assert p.describe_default()


@pytest.mark.parametrize("pair", [p for p in ALL if p[1].param.default is not REQUIRED], ids=_id)
def test_every_default_passes_its_own_check(pair):
    _, d = pair
    if d.param.checked_here:
        d.param.validate(f"test.{d.key}", d.param.default)


def test_the_defaults_build_every_table_that_has_defaults_for_all_its_keys():
    assert SolverConfig.coerce(defaults_of(SolverConfig)) == SolverConfig()
    assert ScenarioConfig.coerce(defaults_of(ScenarioConfig)) == ScenarioConfig()
    assert RoadConfig.coerce(defaults_of(RoadConfig)) == RoadConfig()
    assert LinkSlabConfig.coerce(defaults_of(LinkSlabConfig)) == LinkSlabConfig()
    assert DampingConfig.coerce(defaults_of(DampingConfig)) == DampingConfig()
    assert EngineConfig.coerce(defaults_of(EngineConfig), 2).amplitude == (0.0, 0.0)
    assert SupportConfig.coerce({"x": 0.0, **defaults_of(SupportConfig)}, "s") == SupportConfig(0.0)
    for cls in ENV_CLASSES:
        assert cls.default_config() == defaults_of(cls)
        assert set(cls.default_config()) == set(keys_of(cls))
        cls.from_kwargs()
    assert set(STUDY_KEYS) == {"preset", *keys_of(StudyConfig)}


def _bad_values(p):
    """Values just outside the declared range of a number."""
    out = []
    if p.low is not None:
        out.append(p.low if p.low_open else p.low - max(1.0, abs(p.low)))
    if p.high is not None and not p.allow_inf:
        out.append(p.high if p.high_open else p.high + max(1.0, abs(p.high)))
    elif p.high is not None:
        out.append(p.high * 10.0)
    return [int(v) if p.kind == "int" and float(v).is_integer() else v for v in out]


RANGED = [pair for pair in ALL if pair[1].param.low is not None or pair[1].param.high is not None]


@pytest.mark.parametrize("pair", RANGED, ids=_id)
def test_a_value_outside_a_declared_range_is_refused_naming_the_key(pair):
    _, d = pair
    for bad in _bad_values(d.param):
        with pytest.raises(ConfigError, match=rf"test\.{d.key}(\[0\])? = "):
            d.param.check_number(f"test.{d.key}", bad)
            if d.param.checked_here:
                d.param.validate(f"test.{d.key}", bad)
        if d.param.checked_here:
            with pytest.raises(ConfigError, match=rf"test\.{d.key} = "):
                d.param.validate(f"test.{d.key}", bad)


def _bridge(key, bad):
    data = presets.bridge_preset("nguyen-tri-phuong")
    data[key] = [bad, 22.35] if key == "spans" else bad
    return lambda: BridgeConfig.coerce(data)


def _damage(key, bad):
    zone = {"position": 10.0, "length": 2.0, "stiffness_reduction": 0.3, key: bad}
    data = {**presets.bridge_preset("simply-supported"), "damage": [zone]}
    return lambda: BridgeConfig.coerce(data)


def _vehicle(key, bad):
    data = presets.vehicle_preset("foton-dumper")
    data[key] = [bad, 1.35] if key == "axle_spacing" else bad
    return lambda: VehicleConfig.coerce(data)


def _axle(key, bad):
    data = {**presets.vehicle_preset("foton-dumper")["axles"][0], key: bad}
    return lambda: AxleConfig.coerce(data, "axle")


def _road(key, bad):
    if key == "band":
        p = RoadConfig.__dataclass_fields__["band"].metadata["param"]
        value = [bad, 2.0] if bad < p.low else [0.011, bad]
        return lambda: RoadConfig.coerce({"gd": 1e-5, "band": value})
    return lambda: RoadConfig.coerce({key: bad})


def _rigid(table):
    """A rigid-body vehicle preset with one key of one of its tables set to a bad value."""

    def build(key, bad):
        data = presets.vehicle_preset("foton-dumper-rigid")
        if table == "axles":
            data["axles"][0] = {**data["axles"][0], key: bad}
        elif table == "trailer":
            data = presets.vehicle_preset("hs20-44")
            data["trailer"] = {**data["trailer"], key: bad}
        elif table is None:
            data[key] = bad
        else:
            data[table] = {**(data.get(table) or {}), key: bad}
        return lambda: RigidVehicleConfig.coerce(data)

    return build


BUILDERS = {
    RigidVehicleConfig: _rigid(None),
    BodyConfig: _rigid("body"),
    TrailerConfig: _rigid("trailer"),
    RigidAxleConfig: _rigid("axles"),
    ActuatorConfig: _rigid("actuator"),
    BridgeConfig: _bridge,
    DamageZoneConfig: _damage,
    VehicleConfig: _vehicle,
    AxleConfig: _axle,
    RoadConfig: _road,
    DampingConfig: lambda k, b: lambda: DampingConfig.coerce({k: b}),
    LinkSlabConfig: lambda k, b: lambda: LinkSlabConfig.coerce({k: b}),
    SegmentConfig: lambda k, b: lambda: SegmentConfig.coerce({**SEGMENT, k: b}, "segment"),
    SupportConfig: lambda k, b: lambda: SupportConfig.coerce({"x": 0.0, k: b}, "support"),
    EngineConfig: lambda k, b: lambda: EngineConfig.coerce({"frequency": 1.0, k: b}, 3),
    SolverConfig: lambda k, b: lambda: SolverConfig.coerce({k: b}),
    ScenarioConfig: lambda k, b: lambda: ScenarioConfig.coerce({k: b}),
    StudyConfig: lambda k, b: lambda: StudyConfig.from_dict({"study": {k: b}}),
}


def _env(cls):
    return lambda key, bad: lambda: cls.from_kwargs(**{key: bad})


BUILDERS.update({cls: _env(cls) for cls in ENV_CLASSES})


@pytest.mark.parametrize("pair", RANGED, ids=_id)
def test_each_config_class_refuses_a_value_outside_a_declared_range(pair):
    """End to end: through the class's own construction, the error names the key."""
    cls, d = pair
    if d.key == "initial_speed_range":  # a pair: each item has the range
        bads = [[b, 20.0] for b in _bad_values(d.param)]
    else:
        bads = _bad_values(d.param)
    for bad in bads:
        with pytest.raises(ConfigError, match=rf"\.?{d.key}(\[[01]\])? = "):
            BUILDERS[cls](d.key, bad)()


def test_the_docs_rows_follow_the_declarations():
    rows = {r.key: r for r in describe(SpeedControlConfig)}
    assert set(rows) == set(keys_of(SpeedControlConfig))
    assert rows["approach_length"].default == "50.0" and rows["approach_length"].unit == "m"
    assert rows["dt"].allowed == "[1e-07, 1]"
    assert rows["speed"].unit == "m/s" and rows["speed"].default == "None"
    assert math.isinf(BridgeConfig().support_vertical_stiffness)


@pytest.mark.parametrize(
    ("vehicle", "shown"),
    [
        ("two-axle-truck", "two-axle-truck"),
        ({"preset": "two-axle-truck"}, "[a config dict of preset 'two-axle-truck']"),
        ({**vehicle_preset("hs20-44"), "name": "mine"}, "[a config dict named 'mine']"),
    ],
)
def test_a_refused_platoon_member_is_named_as_given(vehicle, shown):
    """A rigid-body truck in a platoon is refused naming what was passed (a preset name, or a
    dict by its name or preset), never as another string."""
    with pytest.raises(ConfigError, match=re.escape(f"vehicle.vehicles[1] = {shown!r}")):
        coerce_platoon({"vehicles": ["foton-dumper", vehicle], "headway": 5.0})
