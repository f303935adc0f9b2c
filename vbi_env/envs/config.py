"""Configuration of the Gymnasium environments: one declaration per key, user overrides, rules.

Each environment id has a frozen config dataclass whose keys are declared once each with
:func:`~vbi_env.config.declare.param` (default, unit, allowed values, doc); a task that only
changes a shared key's default re-declares it with :func:`~vbi_env.config.declare.inherit`.
:meth:`~CrossingConfig.default_config` (a plain dict of every key and its default,
highway-env style) and the key tables of ``docs/envs.md`` come from the declarations. The
keyword arguments of ``gymnasium.make(id, **kwargs)`` are merged over the defaults and
validated at once, in the env's constructor (the generic pass over the declarations, then the
cross-field rules of each class): an unknown key or a bad value raises
:class:`~vbi_env.errors.ConfigError` (a ``ValueError``) naming the key, the value and what is
allowed.

Every id takes the solver keys (:class:`vbi_env.config.SolverConfig`) directly, besides its
own. All quantities are SI (docs/model.md §9).
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass, fields
from typing import Any, ClassVar

from vbi_env import presets
from vbi_env.config import (
    BridgeConfig,
    RoadConfig,
    ScenarioConfig,
    SolverConfig,
    VehicleConfig,
    config_to_dict,
)
from vbi_env.config.declare import (
    NO_UNIT,
    defaults_of,
    flatten,
    flattened,
    inherit,
    keys_of,
    param,
    validate_declared,
)
from vbi_env.config.platoon import PlatoonConfig, coerce_platoon, is_platoon
from vbi_env.config.rigid_vehicle import RigidVehicleConfig, is_rigid
from vbi_env.config.vehicle import shown_vehicle
from vbi_env.errors import check_keys, check_real, check_sequence, fail

__all__ = [
    "SOLVER_KEYS",
    "BrakingConfig",
    "CrossingConfig",
    "SpeedControlConfig",
]

#: Keys of :class:`vbi_env.config.SolverConfig` accepted directly by every env.
SOLVER_KEYS: tuple[str, ...] = tuple(keys_of(SolverConfig))

#: Most integrator steps per ``step`` call (``decision_interval / dt``).
MAX_STEPS_PER_DECISION = 100_000
#: Largest reward weight (dimensionless): keeps every reward finite.
MAX_WEIGHT = 1e6
#: Largest acceleration command (m/s^2), 10 g.
MAX_ACCELERATION = 100.0
#: Largest speed of an env (m/s): 360 km/h.
MAX_SPEED = 100.0

#: The range of every speed key of the envs: (0, MAX_SPEED] m/s.
_SPEED = {"unit": "m/s", "low": 0.0, "low_open": True, "high": MAX_SPEED}
#: The range of every acceleration bound: (0, MAX_ACCELERATION] m/s^2.
_ACCELERATION = {"unit": "m/s^2", "low": 0.0, "low_open": True, "high": MAX_ACCELERATION}
#: The range of every reward weight: [0, MAX_WEIGHT], dimensionless.
_WEIGHT = {"unit": NO_UNIT, "low": 0.0, "high": MAX_WEIGHT}


def _table(cls: type):
    """Return the check of a key holding a whole config (preset name, dict or object).

    The check is the table's own ``coerce``, whose messages name the table itself
    (``bridge.spans``, not the env id).
    """
    return lambda path, value: cls.coerce(value)


def _crossing_vehicle(path: str, value: Any) -> VehicleConfig | RigidVehicleConfig | PlatoonConfig:
    """Check the ``vehicle`` key of ``vbi/Crossing-v0``: one vehicle of any kind, or a platoon.

    An independent-axle vehicle (:class:`~vbi_env.config.VehicleConfig`), a rigid-body one (a
    table with a ``body`` key or such a preset, :class:`~vbi_env.config.rigid_vehicle.
    RigidVehicleConfig`, docs/model.md §6) at the env's fixed speed, or a platoon table
    (``{"vehicles": [...], "headway": [...]}``, docs/model.md §10) checked by
    :func:`~vbi_env.config.platoon.coerce_platoon`. The same vehicles as
    :func:`vbi_env.simulate`.
    """
    if is_platoon(value):
        return coerce_platoon(value, "vehicle")
    if isinstance(value, RigidVehicleConfig):
        return value
    if value is not None and not isinstance(value, VehicleConfig) and is_rigid(value):
        return RigidVehicleConfig.coerce(value)
    return VehicleConfig.coerce(value)


def _independent_axle_vehicle(path: str, value: Any) -> VehicleConfig | PlatoonConfig:
    """Check the ``vehicle`` key of the v0 control tasks: an independent-axle vehicle.

    Their action map and ``info["load_transfer"]`` use the quasi-static load transfer of
    independent axles; a rigid-body vehicle is refused with a pointer to the v1 ids, which
    drive one through its actuator. A platoon is checked here and refused by the task's
    rules (one acceleration command for several trucks is not modelled).
    """
    if is_platoon(value):
        return coerce_platoon(value, "vehicle")
    if value is not None and not isinstance(value, VehicleConfig) and is_rigid(value):
        fail(
            path,
            shown_vehicle(value),
            "a rigid-body vehicle: the v0 control tasks take independent-axle vehicles (e.g. "
            "'foton-dumper'), their quasi-static load transfer is that of independent axles; "
            "vbi/SpeedControl-v1 and vbi/Braking-v1 drive rigid-body vehicles, and "
            "vbi/Crossing-v0 and vbi_env.simulate run them at a fixed speed",
        )
    return VehicleConfig.coerce(value)


def _check_speed_range(path: str, value: Any) -> tuple[float, float]:
    """Check a [low, high] pair of speeds in (0, MAX_SPEED] m/s with low <= high."""
    items = check_sequence(path, value, min_len=2)
    if len(items) != 2:
        fail(path, value, "must be a pair [low, high] (m/s)")
    lo, hi = (check_real(f"{path}[{i}]", v, **_SPEED) for i, v in enumerate(items))
    if hi < lo:
        fail(path, [lo, hi], "must be increasing: [low, high] with low <= high (m/s)")
    return (lo, hi)


@dataclass(frozen=True, kw_only=True)
class CrossingConfig:
    """``vbi/Crossing-v0``: one fixed-speed crossing (Monte Carlo impact-factor rollouts)."""

    env_id: ClassVar[str] = "vbi/Crossing-v0"
    controlled: ClassVar[bool] = False

    bridge: BridgeConfig = param(
        presets.DEFAULT_BRIDGE,
        doc="preset name, table of bridge keys or BridgeConfig",
        kind="rule",
        check=_table(BridgeConfig),
        allowed="a bridge preset name, a table or a BridgeConfig",
        dataclass_default=False,
    )
    vehicle: VehicleConfig | RigidVehicleConfig | PlatoonConfig = param(
        presets.DEFAULT_VEHICLE,
        doc="preset name, table of vehicle keys, VehicleConfig or RigidVehicleConfig",
        kind="rule",
        check=_crossing_vehicle,
        allowed="a vehicle preset name, a table or a config: independent-axle or rigid-body "
        "(a table with 'body', e.g. 'two-axle-truck'); a platoon table "
        "{vehicles = [...], headway = [...] (m)} of independent-axle vehicles",
        dataclass_default=False,
    )
    road: RoadConfig = param(
        None,
        doc="road profile: None/'smooth', an ISO class letter (the class's geometric-mean "
        "G_d, e.g. C: 256e-6 m^3, not the upper limit the paper's Table 3 rows use) or a table "
        "of road keys",
        kind="rule",
        check=_table(RoadConfig),
        allowed="None, 'smooth', 'A' ... 'H', a table or a RoadConfig",
        shown_default="None (smooth)",
        dataclass_default=False,
    )
    solver: SolverConfig = flatten(SolverConfig, "the solver keys, given directly")
    speed: float | None = param(
        10.0,
        doc="the constant speed (control tasks: a fixed initial speed; None: drawn from "
        "`initial_speed_range`)",
        optional=True,
        allowed="(0, 100] (None for the control tasks)",
        dataclass_default=False,
        **_SPEED,
    )
    approach_length: float = inherit(ScenarioConfig, "approach_length", dataclass_default=False)
    tail_time: float = inherit(ScenarioConfig, "tail_time", dataclass_default=False)
    monitor: tuple[float, ...] | None = inherit(ScenarioConfig, "monitor", dataclass_default=False)
    decision_interval: float = param(
        0.1,
        doc="simulated time per `step`, a whole multiple of `dt`",
        unit="s",
        low=0.0,
        low_open=True,
        allowed=f"(0, inf), a multiple of dt of at most {MAX_STEPS_PER_DECISION} steps",
        dataclass_default=False,
    )
    max_episode_time: float | None = param(
        None,
        doc="truncate at this simulated time (None: no limit)",
        unit="s",
        low=0.0,
        low_open=True,
        optional=True,
        dataclass_default=False,
    )

    # ------------------------------------------------------------------ defaults
    @classmethod
    def default_config(cls) -> dict[str, Any]:
        """Every accepted key with its default value (plain, TOML/JSON-friendly values)."""
        return defaults_of(cls)

    @classmethod
    def from_kwargs(cls, **kwargs: Any) -> CrossingConfig:
        """Merge ``kwargs`` over :meth:`default_config` and validate (raises ConfigError)."""
        check_keys(kwargs, keys_of(cls), cls.env_id)
        data = {**cls.default_config(), **kwargs}
        return cls(**cls._validate(data))

    @classmethod
    def _validate(cls, data: Mapping[str, Any]) -> dict[str, Any]:
        """Run the generic pass over the declarations (solver first), then the cross rules."""
        path = cls.env_id
        out: dict[str, Any] = {
            name: table.coerce({k: data[k] for k in keys_of(table)}, path)
            for name, table in flattened(cls)
        }
        if data["speed"] is None and not cls.controlled:
            fail(f"{path}.speed", data["speed"], "must be a positive number (m/s)")
        out.update(validate_declared(cls, data, path))
        cls._check_rules(path, out, data)
        return out

    @classmethod
    def _check_rules(cls, path: str, out: dict[str, Any], data: Mapping[str, Any]) -> None:
        """Check the cross-field rules (``out``: the checked values, ``data``: as given).

        ``decision_interval`` must be a whole number of steps of dt; the control tasks drive
        one vehicle (no platoon); a rigid-body vehicle enters the deck at equilibrium (the
        logic-control entry is for independent axles).
        """
        if cls.controlled and isinstance(out["vehicle"], PlatoonConfig):
            fail(
                f"{path}.vehicle",
                {"vehicles": [v.name for v in out["vehicle"].vehicles]},
                "one vehicle: a platoon runs in vbi/Crossing-v0 and vbi_env.simulate (one "
                "acceleration command for several trucks is not modelled)",
            )
        rigid = isinstance(out["vehicle"], RigidVehicleConfig)
        if rigid and out["solver"].initial_state == "logic-control":
            fail(
                f"{path}.initial_state",
                data["initial_state"],
                "must be 'equilibrium' for a rigid-body vehicle: the paper's logic-control "
                "entry is defined for independent axles",
            )
        interval, dt = out["decision_interval"], out["solver"].dt
        steps = round(interval / dt)
        if steps < 1 or abs(steps * dt - interval) > 1e-9 * max(1.0, interval):
            fail(
                f"{path}.decision_interval",
                data["decision_interval"],
                f"must be a whole multiple (>= 1) of dt = {dt:g} s",
            )
        if steps > MAX_STEPS_PER_DECISION:
            fail(
                f"{path}.decision_interval",
                data["decision_interval"],
                f"must be at most {MAX_STEPS_PER_DECISION} steps of dt = {dt:g} s",
            )

    # ------------------------------------------------------------------ derived values
    @property
    def steps_per_decision(self) -> int:
        """Integrator steps of ``dt`` per ``step`` call."""
        return round(self.decision_interval / self.solver.dt)

    @property
    def max_travel_speed(self) -> float:
        """Highest speed the truck can reach in an episode (m/s)."""
        return float(self.speed)

    def to_dict(self) -> dict[str, Any]:
        """Return the flat, plain-valued configuration (the keys ``gymnasium.make`` accepts).

        A key declared with ``omit_default`` is left out while at its default, so that a key
        added to an id later keeps the canonical form (and the config hash) of every config
        that does not use it.
        """
        out: dict[str, Any] = {}
        for f in fields(self):
            value = getattr(self, f.name)
            if f.name == "solver":
                out.update(config_to_dict(value))
            elif f.name == "road":
                road = config_to_dict(value)
                # a class letter and its G_d are one setting; keep the one RoadConfig accepts
                for key in ("gd",) if value.road_class is not None else ("class", "class_value"):
                    road.pop(key)
                out["road"] = road
            else:
                plain = config_to_dict(value)
                declared = f.metadata.get("param")
                omitted = declared is not None and declared.omit_default
                if omitted and plain == config_to_dict(declared.default):
                    continue  # a key added later, at its default: the old canonical form
                out[f.name] = plain
        return out


@dataclass(frozen=True, kw_only=True)
class _ControlConfig(CrossingConfig):
    """Keys shared by the control tasks."""

    controlled: ClassVar[bool] = True

    vehicle: VehicleConfig = inherit(
        CrossingConfig,
        "vehicle",
        doc="preset name, table of vehicle keys or VehicleConfig",
        check=_independent_axle_vehicle,
        allowed="an independent-axle vehicle: a preset name, a table or a VehicleConfig "
        "(rigid-body vehicles: the v1 ids)",
        dataclass_default=False,
    )
    road: RoadConfig = inherit(CrossingConfig, "road", default="A", dataclass_default=False)
    speed: float | None = inherit(CrossingConfig, "speed", default=None, dataclass_default=False)
    initial_speed_range: tuple[float, float] = param(
        doc="range of the initial speed, drawn uniformly (unless `speed` fixes it)",
        kind="rule",
        check=_check_speed_range,
        allowed="[low, high] within [min_speed, max_speed], low <= high",
        **_SPEED,
    )
    min_speed: float = param(
        2.0,
        doc="the speed never falls below this (every episode ends)",
        dataclass_default=False,
        **_SPEED,
    )
    max_deceleration: float = param(
        doc="largest deceleration command", dataclass_default=False, **_ACCELERATION
    )
    progress_weight: float = param(
        1.0, doc="reward weight of progress", dataclass_default=False, **_WEIGHT
    )
    time_weight: float = param(
        1.0, doc="reward weight of the time penalty", dataclass_default=False, **_WEIGHT
    )
    daf_weight: float = param(
        10.0,
        doc="reward weight of the growth of the dynamic amplification",
        dataclass_default=False,
        **_WEIGHT,
    )
    comfort_weight: float = param(
        1.0,
        doc="reward weight of the body accelerations (ride comfort)",
        dataclass_default=False,
        **_WEIGHT,
    )

    @staticmethod
    def _check_speeds_within(path: str, out: dict[str, Any], low: float, high: float) -> None:
        """Check that the initial speeds (a fixed ``speed``, else the range) are in [low, high].

        ``low`` and ``high`` in m/s.
        """
        if out["speed"] is not None:
            if not low <= out["speed"] <= high:
                fail(
                    f"{path}.speed",
                    out["speed"],
                    f"must lie within [min_speed, max_speed] = [{low:g}, {high:g}] m/s "
                    "(or None for a random initial speed)",
                )
            return
        lo, hi = out["initial_speed_range"]
        if lo < low or hi > high:
            fail(
                f"{path}.initial_speed_range",
                [lo, hi],
                f"must lie within [min_speed, max_speed] = [{low:g}, {high:g}] m/s",
            )

    @property
    def initial_speeds(self) -> tuple[float, float]:
        """The [low, high] range the initial speed is drawn from (m/s)."""
        if self.speed is not None:
            return (self.speed, self.speed)
        return self.initial_speed_range


@dataclass(frozen=True, kw_only=True)
class SpeedControlConfig(_ControlConfig):
    """``vbi/SpeedControl-v0``: a longitudinal acceleration command per decision interval.

    The action maps linearly onto [-``max_deceleration``, ``max_acceleration``]; the command is
    clipped so the speed stays in [``min_speed``, ``max_speed``]. Exceeding ``speed_limit`` is
    penalised. The initial speed is drawn uniformly from ``initial_speed_range`` unless
    ``speed`` fixes it.
    """

    env_id: ClassVar[str] = "vbi/SpeedControl-v0"

    approach_length: float = inherit(
        CrossingConfig, "approach_length", default=50.0, dataclass_default=False
    )
    initial_speed_range: tuple[float, float] = inherit(
        _ControlConfig, "initial_speed_range", default=[8.0, 16.0], dataclass_default=False
    )
    max_deceleration: float = inherit(
        _ControlConfig, "max_deceleration", default=3.0, dataclass_default=False
    )
    max_speed: float = param(
        25.0,
        doc="the speed never exceeds this (the command is clipped)",
        allowed="(0, 100], > min_speed",
        dataclass_default=False,
        **_SPEED,
    )
    speed_limit: float = param(
        50.0 / 3.6,
        doc="exceeding it is penalised; its crossing time is the time penalty's reference",
        shown_default="13.8889 (50 km/h)",
        dataclass_default=False,
        **_SPEED,
    )
    max_acceleration: float = param(
        1.5, doc="largest acceleration command", dataclass_default=False, **_ACCELERATION
    )
    speed_limit_weight: float = param(
        5.0, doc="reward weight of speeding", dataclass_default=False, **_WEIGHT
    )

    @classmethod
    def _check_rules(cls, path: str, out: dict[str, Any], data: Mapping[str, Any]) -> None:
        super()._check_rules(path, out, data)
        if out["max_speed"] <= out["min_speed"]:
            fail(f"{path}.max_speed", out["max_speed"], "must be > min_speed")
        cls._check_speeds_within(path, out, out["min_speed"], out["max_speed"])

    @property
    def max_travel_speed(self) -> float:
        """Highest speed the truck can reach in an episode (m/s): ``max_speed``."""
        return self.max_speed

    @property
    def reference_speed(self) -> float:
        """Speed (m/s) of the reference crossing time of the time penalty: the speed limit."""
        return self.speed_limit


def check_target_speed(path: str, out: Mapping[str, Any]) -> None:
    """Raise ConfigError unless a braking task's ``target_speed`` >= its ``min_speed`` (m/s)."""
    if out["target_speed"] < out["min_speed"]:
        fail(
            f"{path}.target_speed",
            out["target_speed"],
            f"must be >= min_speed = {out['min_speed']:g} m/s (else it cannot be met)",
        )


@dataclass(frozen=True, kw_only=True)
class BrakingConfig(_ControlConfig):
    """``vbi/Braking-v0``: a braking effort in [0, 1] per decision interval.

    The truck arrives at a speed drawn from ``initial_speed_range`` and must be at or below
    ``target_speed`` when its front axle reaches ``target_position`` (from the deck entrance;
    ``None`` = the deck end). Effort e gives a deceleration e x ``max_deceleration``, reduced
    where needed so the speed stays >= ``min_speed``.
    """

    env_id: ClassVar[str] = "vbi/Braking-v0"

    approach_length: float = inherit(
        CrossingConfig, "approach_length", default=30.0, dataclass_default=False
    )
    initial_speed_range: tuple[float, float] = inherit(
        _ControlConfig, "initial_speed_range", default=[18.0, 24.0], dataclass_default=False
    )
    max_deceleration: float = inherit(
        _ControlConfig, "max_deceleration", default=5.0, dataclass_default=False
    )
    target_speed: float = param(
        8.0,
        doc="speed to reach by the target point",
        allowed="(0, 100], >= min_speed",
        dataclass_default=False,
        **_SPEED,
    )
    target_position: float | None = param(
        None,
        doc="target point, from the deck entrance (None: the deck end)",
        unit="m",
        low=0.0,
        optional=True,
        allowed="[0, L + truck length], or None",
        dataclass_default=False,
    )
    target_weight: float = param(
        10.0, doc="reward weight of missing the target speed", dataclass_default=False, **_WEIGHT
    )

    @classmethod
    def _check_rules(cls, path: str, out: dict[str, Any], data: Mapping[str, Any]) -> None:
        super()._check_rules(path, out, data)
        check_target_speed(path, out)
        cls._check_speeds_within(path, out, out["min_speed"], math.inf)

    @property
    def max_travel_speed(self) -> float:
        """Highest speed the truck can reach in an episode (m/s): the arrival speed."""
        return self.initial_speeds[1]

    @property
    def reference_speed(self) -> float:
        """Speed (m/s) of the reference crossing time of the time penalty: the target speed."""
        return self.target_speed
