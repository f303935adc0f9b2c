"""Configuration objects and the one validation layer of vbi_env.

Every user-facing configuration (bridge, vehicle, road, solver, scenario) is a frozen dataclass
built with ``coerce``. Its keys are declared once each, with default, unit, allowed values and
a one-line doc (:mod:`vbi_env.config.declare`, which says how to add a key or a table);
validation is one generic pass over the declarations plus each class's cross-field rules, at
construction, before any computation: a bad value raises :class:`ConfigError` (a
``ValueError``) whose message names the field, the value and what is allowed; an unknown key is
rejected with the nearest valid key.

Modules: :mod:`~vbi_env.config.declare` (the declarations and the generic pass),
:mod:`~vbi_env.config.ranges` (the shared ranges of physical quantities and model-size
limits), :mod:`~vbi_env.config.bridge`, :mod:`~vbi_env.config.vehicle`,
:mod:`~vbi_env.config.road`, :mod:`~vbi_env.config.solver` (solver and scenario),
:mod:`~vbi_env.config.rigid_vehicle` (rigid-body vehicles and their actuators),
:mod:`~vbi_env.config.payload` (a rigid-body truck at a payload fraction). The error and the
primitive checks live in :mod:`vbi_env.errors`.

All quantities are SI: metres, kilograms, seconds, newtons, pascals, radians, hertz.
"""

from vbi_env.config.bridge import (
    BridgeConfig,
    DamageZoneConfig,
    DampingConfig,
    LinkSlabConfig,
    SegmentConfig,
    SupportConfig,
)
from vbi_env.config.declare import config_to_dict
from vbi_env.config.ranges import MAX_AXLES, MAX_ELEMENTS, MAX_MODES, RANGES, check_quantity
from vbi_env.config.rigid_vehicle import (
    ActuatorConfig,
    BodyConfig,
    RigidAxleConfig,
    RigidVehicleConfig,
    TrailerConfig,
    coerce_vehicle,
)
from vbi_env.config.road import CLASS_VALUES, ROAD_CLASSES, ROAD_CONVENTIONS, RoadConfig
from vbi_env.config.solver import (
    BACKENDS,
    CONTACTS,
    INITIAL_STATES,
    INTEGRATORS,
    ScenarioConfig,
    SolverConfig,
)
from vbi_env.config.vehicle import AxleConfig, EngineConfig, VehicleConfig
from vbi_env.errors import (
    ConfigError,
    check_choice,
    check_int,
    check_keys,
    check_nonnegative,
    check_positive,
    check_real,
    check_sequence,
    fail,
)

__all__ = [
    "BACKENDS",
    "CLASS_VALUES",
    "CONTACTS",
    "INITIAL_STATES",
    "INTEGRATORS",
    "MAX_AXLES",
    "MAX_ELEMENTS",
    "MAX_MODES",
    "RANGES",
    "ROAD_CLASSES",
    "ROAD_CONVENTIONS",
    "ActuatorConfig",
    "AxleConfig",
    "BodyConfig",
    "BridgeConfig",
    "ConfigError",
    "DamageZoneConfig",
    "DampingConfig",
    "EngineConfig",
    "LinkSlabConfig",
    "RigidAxleConfig",
    "RigidVehicleConfig",
    "RoadConfig",
    "ScenarioConfig",
    "SegmentConfig",
    "SolverConfig",
    "SupportConfig",
    "TrailerConfig",
    "VehicleConfig",
    "check_choice",
    "check_int",
    "check_keys",
    "check_nonnegative",
    "check_positive",
    "check_quantity",
    "check_real",
    "check_sequence",
    "coerce_vehicle",
    "config_to_dict",
    "fail",
]
