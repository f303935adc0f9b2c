"""Configuration of the actuator control tasks: the v1 ids and their v2 ids (``actuator`` drive).

The v1 tasks drive a rigid-body truck (docs/model.md §6) through its longitudinal actuator and
draw the road class, the payload fraction and the initial speed of every episode from the
distributions set here (docs/model.md §9, v1). Keys are declared once each with
:func:`~vbi_env.config.declare.param`, as the v0 keys (:mod:`vbi_env.envs.config`); the v0
keys the v1 tasks share (bridge, road band, solver, approach, tail, monitors, decision
interval, episode time) keep their declarations. The v2 ids (:class:`SpeedControlV2Config`,
:class:`BrakingV2Config`) are their v1 ids with ``speed_floor = "release"``: the speed-floor
governor (docs/model.md §9.1).
"""

from __future__ import annotations

import itertools
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any, ClassVar

from vbi_env import presets
from vbi_env.config.declare import NO_UNIT, inherit, param
from vbi_env.config.payload import PAYLOADS, PayloadConfig
from vbi_env.config.rigid_vehicle import RigidVehicleConfig, is_rigid
from vbi_env.config.vehicle import shown_vehicle
from vbi_env.envs.config import (
    MAX_ACCELERATION,
    MAX_SPEED,
    MAX_WEIGHT,
    BrakingConfig,
    CrossingConfig,
    _check_speed_range,
    _ControlConfig,
    check_target_speed,
)
from vbi_env.errors import check_real, check_sequence, fail

__all__ = [
    "MAX_PREVIEW_POINTS",
    "OBSERVATION_MODES",
    "ROAD_CLASSES",
    "SPEED_FLOORS",
    "BrakingV1Config",
    "BrakingV2Config",
    "SpeedControlV1Config",
    "SpeedControlV2Config",
]

#: The road classes an episode may draw ("smooth" or an ISO 8608 letter).
ROAD_CLASSES: tuple[str, ...] = ("smooth", "A", "B", "C", "D", "E", "F", "G", "H")
#: The observation modes of the v1 tasks.
OBSERVATION_MODES: tuple[str, ...] = ("full", "onboard", "preview")
#: Most road-preview points of the ``"preview"`` observation.
MAX_PREVIEW_POINTS = 64
#: Longest road preview (m).
MAX_PREVIEW_DISTANCE = 50.0
#: Largest road-preview noise (m).
MAX_PREVIEW_NOISE = 0.1
#: What happens at ``min_speed``: "clip" the acceleration (v1), or "release" the brake (v2).
SPEED_FLOORS: tuple[str, ...] = ("clip", "release")
#: Most distinct payload levels of ``payload_levels`` (one coupled model each).
MAX_PAYLOAD_LEVELS = 8

_SPEED = {"unit": "m/s", "low": 0.0, "low_open": True, "high": MAX_SPEED}
_ACCELERATION = {"unit": "m/s^2", "low": 0.0, "low_open": True, "high": MAX_ACCELERATION}
_WEIGHT = {"unit": NO_UNIT, "low": 0.0, "high": MAX_WEIGHT}


def _rigid_vehicle(path: str, value: Any) -> RigidVehicleConfig:
    """Check the ``vehicle`` key of a v1 id: a rigid-body vehicle (preset name, table, config)."""
    if value is None or not is_rigid(value, path):
        fail(
            path,
            shown_vehicle(value),
            "an independent-axle vehicle: the v1 ids take rigid-body vehicles with an actuator "
            "(e.g. 'foton-dumper-rigid', 'two-axle-truck', 'hs20-44'); the v0 ids take "
            "independent-axle ones",
        )
    return RigidVehicleConfig.coerce(value, path)


def _check_road_classes(path: str, value: Any) -> tuple[str, ...]:
    """Check a non-empty list of distinct road classes (letters 'A'..'H' or 'smooth')."""
    items = check_sequence(path, value, min_len=1)
    out = []
    for i, item in enumerate(items):
        if item not in ROAD_CLASSES:
            fail(f"{path}[{i}]", item, f"must be one of {', '.join(map(repr, ROAD_CLASSES))}")
        if item in out:
            fail(f"{path}[{i}]", item, "must not repeat a class")
        out.append(str(item))
    return tuple(out)


def _check_payload_levels(path: str, value: Any) -> tuple[float, ...]:
    """Check a non-empty increasing list of at most MAX_PAYLOAD_LEVELS fractions in [0, 1]."""
    items = check_sequence(path, value, min_len=1)
    if len(items) > MAX_PAYLOAD_LEVELS:
        fail(path, value, f"must hold at most {MAX_PAYLOAD_LEVELS} fractions (one model each)")
    out = [check_real(f"{path}[{i}]", v, low=0.0, high=1.0) for i, v in enumerate(items)]
    if any(b <= a for a, b in itertools.pairwise(out)):
        fail(path, out, "must be strictly increasing fractions in [0, 1]")
    return tuple(out)


def _check_payload(path: str, value: Any) -> PayloadConfig | None:
    """Check None (the vehicle preset's payload) or a payload table."""
    if value is None:
        return None
    if not isinstance(value, Mapping | PayloadConfig):
        fail(path, value, "must be None or a table of payload keys (rated_mass, cg_position, ...)")
    return PayloadConfig.coerce(value, path)


@dataclass(frozen=True, kw_only=True)
class _ActuatorControlConfig(CrossingConfig):
    """Keys shared by the v1 control tasks."""

    controlled: ClassVar[bool] = True

    vehicle: RigidVehicleConfig = param(
        presets.DEFAULT_RIGID_VEHICLE,
        doc="the rigid-body vehicle (laden: payload fraction 1), with its `actuator` table",
        kind="rule",
        check=_rigid_vehicle,
        allowed="a rigid-body vehicle: a preset name, a table with 'body' or a RigidVehicleConfig",
        dataclass_default=False,
    )
    road: Any = inherit(
        CrossingConfig,
        "road",
        default="A",
        doc="road band and harmonics; its class is replaced by each episode's `road_classes` draw",
        dataclass_default=False,
    )
    road_classes: tuple[str, ...] = param(
        ["A", "B", "C", "D"],
        doc="road classes an episode draws from, uniformly (ISO 8608; 'smooth' too)",
        kind="rule",
        check=_check_road_classes,
        allowed="a list of distinct 'smooth', 'A' ... 'H'",
        dataclass_default=False,
    )
    payload_levels: tuple[float, ...] = param(
        [0.0, 0.5, 1.0],
        doc="payload fractions of the rated load an episode draws from, uniformly",
        kind="rule",
        check=_check_payload_levels,
        allowed=f"increasing fractions in [0, 1], at most {MAX_PAYLOAD_LEVELS}",
        dataclass_default=False,
    )
    payload: PayloadConfig | None = param(
        None,
        doc="the payload block at the rated load (None: the vehicle preset's, "
        "vbi_env.config.payload.PAYLOADS)",
        kind="rule",
        check=_check_payload,
        allowed="None or a table of payload keys",
        dataclass_default=False,
    )
    speed: float | None = inherit(CrossingConfig, "speed", default=None, dataclass_default=False)
    initial_speed_range: tuple[float, float] = param(
        doc="range of the initial speed, drawn uniformly (unless `speed` fixes it)",
        kind="rule",
        check=_check_speed_range,
        allowed="[low, high] within [min_speed, max_speed], low <= high",
        **_SPEED,
    )
    min_speed: float = inherit(_ControlConfig, "min_speed", dataclass_default=False)
    speed_floor: str = param(
        "clip",
        doc="at `min_speed`: 'clip' the achieved acceleration (the brakes stay applied); "
        "'release': the governor releases the brakes and the drive holds the speed",
        choices=SPEED_FLOORS,
        dataclass_default=False,
        omit_default=True,
    )
    max_speed: float = param(
        25.0,
        doc="the speed never exceeds this (the achieved acceleration is limited)",
        allowed="(0, 100], > min_speed",
        dataclass_default=False,
        **_SPEED,
    )
    max_acceleration: float = param(
        doc="requested acceleration at action +1", dataclass_default=False, **_ACCELERATION
    )
    max_deceleration: float = param(
        doc="requested deceleration at action -1", dataclass_default=False, **_ACCELERATION
    )
    actuator_interval: float = param(
        0.02,
        doc="actuator sub-interval: the achieved acceleration is held this long",
        unit="s",
        low=0.0,
        low_open=True,
        allowed="(0, decision_interval], a multiple of dt dividing decision_interval",
        dataclass_default=False,
    )
    observation: str = param(
        "full",
        doc="'full': deck, vehicle and actuator state; 'onboard': what the truck measures; "
        "'preview': onboard plus the road profile ahead",
        choices=OBSERVATION_MODES,
        dataclass_default=False,
    )
    preview_points: int = param(
        16,
        doc="'preview': road elevations measured ahead of the front axle, evenly spaced, "
        "the last at `preview_distance`",
        kind="int",
        low=1,
        high=MAX_PREVIEW_POINTS,
        dataclass_default=False,
        omit_default=True,
    )
    preview_distance: float = param(
        8.0,
        doc="'preview': how far ahead of the front axle the road is measured",
        unit="m",
        low=0.0,
        low_open=True,
        high=MAX_PREVIEW_DISTANCE,
        dataclass_default=False,
        omit_default=True,
    )
    preview_noise: float = param(
        0.001,
        doc="'preview': std of the Gaussian error of each measured road elevation",
        unit="m",
        low=0.0,
        high=MAX_PREVIEW_NOISE,
        dataclass_default=False,
        omit_default=True,
    )
    sensor_noise: float = param(
        0.0,
        doc="std of the Gaussian noise added to each observation entry, in units of its scale",
        low=0.0,
        high=10.0,
        dataclass_default=False,
    )
    time_weight: float = param(
        1.0, doc="reward weight of the time penalty", dataclass_default=False, **_WEIGHT
    )
    daf_weight: float = param(
        10.0,
        doc="reward weight of the growth of the running impact factor",
        dataclass_default=False,
        **_WEIGHT,
    )
    comfort_weight: float = param(
        1.0,
        doc="reward weight of the vertical body accelerations",
        dataclass_default=False,
        **_WEIGHT,
    )
    jerk_weight: float = param(
        1.0,
        doc="reward weight of the changes of the longitudinal acceleration",
        dataclass_default=False,
        **_WEIGHT,
    )

    @classmethod
    def _check_rules(cls, path: str, out: dict[str, Any], data: Mapping[str, Any]) -> None:
        """v0's rules, the speed bounds, the actuator interval and the payload model."""
        super()._check_rules(path, out, data)
        if out["max_speed"] <= out["min_speed"]:
            fail(f"{path}.max_speed", out["max_speed"], "must be > min_speed")
        _ControlConfig._check_speeds_within(path, out, out["min_speed"], out["max_speed"])
        dt, interval = out["solver"].dt, out["decision_interval"]
        h = out["actuator_interval"]
        steps = round(h / dt)
        subs = round(interval / h) if h > 0 else 0
        if (
            steps < 1
            or abs(steps * dt - h) > 1e-9 * max(1.0, h)
            or subs < 1
            or abs(subs * h - interval) > 1e-9 * max(1.0, interval)
        ):
            fail(
                f"{path}.actuator_interval",
                data["actuator_interval"],
                f"must be a whole multiple of dt = {dt:g} s that divides decision_interval = "
                f"{interval:g} s",
            )
        levels = out["payload_levels"]
        vehicle = out["vehicle"]
        if levels != (1.0,):
            if vehicle.trailer is not None:
                fail(
                    f"{path}.payload_levels",
                    list(levels),
                    "must be [1.0] for an articulated vehicle (no payload model for a trailer)",
                )
            if out["payload"] is None and vehicle.name not in PAYLOADS:
                fail(
                    f"{path}.payload",
                    None,
                    f"must be a payload table for vehicle {vehicle.name!r} (presets with one: "
                    f"{', '.join(PAYLOADS)}), or set payload_levels = [1.0]",
                )

    # ------------------------------------------------------------------ derived values
    @property
    def payload_model(self) -> PayloadConfig | None:
        """The payload block (the ``payload`` table, else the preset's; None without one)."""
        if self.payload is not None:
            return self.payload
        table = PAYLOADS.get(self.vehicle.name)
        return None if table is None else PayloadConfig.coerce(table)

    @property
    def max_travel_speed(self) -> float:
        """Highest speed the truck can reach in an episode (m/s): ``max_speed``."""
        return self.max_speed

    @property
    def initial_speeds(self) -> tuple[float, float]:
        """The [low, high] range the initial speed is drawn from (m/s)."""
        if self.speed is not None:
            return (self.speed, self.speed)
        return self.initial_speed_range

    @property
    def actuator_steps(self) -> int:
        """Integrator steps of dt per actuator sub-interval."""
        return round(self.actuator_interval / self.solver.dt)


@dataclass(frozen=True, kw_only=True)
class SpeedControlV1Config(_ActuatorControlConfig):
    """``vbi/SpeedControl-v1``: a requested acceleration through the truck's actuator."""

    env_id: ClassVar[str] = "vbi/SpeedControl-v1"

    approach_length: float = inherit(
        CrossingConfig, "approach_length", default=50.0, dataclass_default=False
    )
    initial_speed_range: tuple[float, float] = inherit(
        _ActuatorControlConfig, "initial_speed_range", default=[8.0, 16.0], dataclass_default=False
    )
    max_acceleration: float = inherit(
        _ActuatorControlConfig, "max_acceleration", default=1.5, dataclass_default=False
    )
    max_deceleration: float = inherit(
        _ActuatorControlConfig, "max_deceleration", default=3.0, dataclass_default=False
    )
    speed_limit: float = param(
        50.0 / 3.6,
        doc="exceeding it is penalised; its crossing time is the time penalty's reference",
        shown_default="13.8889 (50 km/h)",
        dataclass_default=False,
        **_SPEED,
    )
    speed_limit_weight: float = param(
        5.0, doc="reward weight of speeding", dataclass_default=False, **_WEIGHT
    )

    @property
    def reference_speed(self) -> float:
        """Speed (m/s) of the reference crossing time of the time penalty: the speed limit."""
        return self.speed_limit


@dataclass(frozen=True, kw_only=True)
class BrakingV1Config(_ActuatorControlConfig):
    """``vbi/Braking-v1``: brake a fast truck to a target speed by a point, through its actuator."""

    env_id: ClassVar[str] = "vbi/Braking-v1"

    approach_length: float = inherit(
        CrossingConfig, "approach_length", default=30.0, dataclass_default=False
    )
    initial_speed_range: tuple[float, float] = inherit(
        _ActuatorControlConfig, "initial_speed_range", default=[18.0, 24.0], dataclass_default=False
    )
    max_acceleration: float = inherit(
        _ActuatorControlConfig, "max_acceleration", default=1.0, dataclass_default=False
    )
    max_deceleration: float = inherit(
        _ActuatorControlConfig, "max_deceleration", default=5.0, dataclass_default=False
    )
    target_speed: float = inherit(BrakingConfig, "target_speed", dataclass_default=False)
    target_position: float | None = inherit(
        BrakingConfig, "target_position", dataclass_default=False
    )
    target_weight: float = inherit(BrakingConfig, "target_weight", dataclass_default=False)

    @classmethod
    def _check_rules(cls, path: str, out: dict[str, Any], data: Mapping[str, Any]) -> None:
        """Check the shared rules plus ``target_speed`` >= ``min_speed``."""
        super()._check_rules(path, out, data)
        check_target_speed(path, out)

    @property
    def reference_speed(self) -> float:
        """Speed (m/s) of the reference crossing time of the time penalty: the target speed."""
        return self.target_speed


_RELEASE = {"default": "release", "omit_default": False, "dataclass_default": False}


@dataclass(frozen=True, kw_only=True)
class SpeedControlV2Config(SpeedControlV1Config):
    """``vbi/SpeedControl-v2``: ``vbi/SpeedControl-v1`` with the speed-floor governor."""

    env_id: ClassVar[str] = "vbi/SpeedControl-v2"

    speed_floor: str = inherit(_ActuatorControlConfig, "speed_floor", **_RELEASE)


@dataclass(frozen=True, kw_only=True)
class BrakingV2Config(BrakingV1Config):
    """``vbi/Braking-v2``: ``vbi/Braking-v1`` with the speed-floor governor."""

    env_id: ClassVar[str] = "vbi/Braking-v2"

    speed_floor: str = inherit(_ActuatorControlConfig, "speed_floor", **_RELEASE)
