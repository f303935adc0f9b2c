"""Configuration of the Gymnasium environments: defaults, user overrides, validation.

Each environment id has a frozen config dataclass with a :meth:`~CrossingConfig.default_config`
classmethod (a plain dict of every key and its default, highway-env style). The keyword
arguments of ``gymnasium.make(id, **kwargs)`` are merged over it and validated at once, in the
env's constructor: an unknown key or a bad value raises :class:`~vbi_env.config.ConfigError`
(a ``ValueError``) naming the key, the value and what is allowed.

Keys shared by every id (INTERFACE.md): ``bridge``, ``vehicle``, ``road`` (preset name, dict or
config object), ``speed`` (m/s), ``approach_length`` (m), ``tail_time`` (s), ``monitor`` (m),
``decision_interval`` (s), ``max_episode_time`` (s) and the solver keys ``dt`` (s),
``integrator``, ``modes``, ``modal_cutoff`` (Hz), ``static_correction``, ``interaction``,
``initial_state``, ``contact``, ``rk_rtol``, ``rk_atol`` (:class:`vbi_env.config.SolverConfig`).
The control tasks add their own keys (speeds in m/s, accelerations in m/s^2, positions in m,
dimensionless reward weights). All quantities are SI.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import asdict, dataclass, fields
from typing import Any, ClassVar

from vbi_env.config import (
    BridgeConfig,
    RoadConfig,
    ScenarioConfig,
    SolverConfig,
    VehicleConfig,
    check_keys,
    check_nonnegative,
    check_positive,
    check_real,
    check_sequence,
    config_to_dict,
    fail,
)

__all__ = [
    "SOLVER_KEYS",
    "BrakingConfig",
    "CrossingConfig",
    "SpeedControlConfig",
]

#: Keys of :class:`vbi_env.config.SolverConfig` accepted directly by every env.
SOLVER_KEYS: tuple[str, ...] = tuple(f.name for f in fields(SolverConfig))

_SOLVER_DEFAULTS: dict[str, Any] = asdict(SolverConfig())

#: Most integrator steps per ``step`` call (``decision_interval / dt``).
MAX_STEPS_PER_DECISION = 100_000
#: Largest reward weight (dimensionless): keeps every reward finite.
MAX_WEIGHT = 1e6
#: Largest acceleration command (m/s^2), 10 g.
MAX_ACCELERATION = 100.0
#: Largest speed of an env (m/s): 360 km/h.
MAX_SPEED = 100.0


def _check_range(path: str, value: Any, unit: str) -> tuple[float, float]:
    """A [low, high] pair of positive numbers with low <= high."""
    items = check_sequence(path, value, min_len=2)
    if len(items) != 2:
        fail(path, value, f"must be a pair [low, high] ({unit})")
    lo = _check_speed(f"{path}[0]", items[0])
    hi = _check_speed(f"{path}[1]", items[1])
    if hi < lo:
        fail(path, [lo, hi], f"must be increasing: [low, high] with low <= high ({unit})")
    return (lo, hi)


def _check_optional_positive(path: str, value: Any, unit: str) -> float | None:
    return None if value is None else check_positive(path, value, unit)


def _check_speed(path: str, value: Any) -> float:
    """A speed in (0, MAX_SPEED] m/s."""
    return check_real(path, value, low=0.0, low_open=True, high=MAX_SPEED, unit="m/s")


def _check_weight(path: str, value: Any) -> float:
    """A reward weight in [0, MAX_WEIGHT]."""
    return check_real(path, value, low=0.0, high=MAX_WEIGHT)


def _check_acceleration(path: str, value: Any) -> float:
    """An acceleration bound in (0, MAX_ACCELERATION] m/s^2."""
    return check_real(path, value, low=0.0, low_open=True, high=MAX_ACCELERATION, unit="m/s^2")


@dataclass(frozen=True, kw_only=True)
class CrossingConfig:
    """``vbi/Crossing-v0``: one fixed-speed crossing (Monte Carlo impact-factor rollouts).

    ``speed`` (m/s) is the constant speed; the truck's front axle starts ``approach_length`` (m)
    before the deck and the episode ends ``tail_time`` (s) after the last axle leaves it.
    ``decision_interval`` (s) is the simulated time per ``step`` (a whole multiple of ``dt``).
    """

    env_id: ClassVar[str] = "vbi/Crossing-v0"
    controlled: ClassVar[bool] = False

    bridge: BridgeConfig
    vehicle: VehicleConfig
    road: RoadConfig
    solver: SolverConfig
    speed: float | None
    approach_length: float
    tail_time: float
    monitor: tuple[float, ...] | None
    decision_interval: float
    max_episode_time: float | None

    # ------------------------------------------------------------------ defaults
    @classmethod
    def default_config(cls) -> dict[str, Any]:
        """Every accepted key with its default value (plain, TOML/JSON-friendly values)."""
        return {
            "bridge": "nguyen-tri-phuong",
            "vehicle": "foton-dumper",
            "road": None,
            "speed": 10.0,
            "approach_length": 0.0,
            "tail_time": 0.0,
            "monitor": None,
            "decision_interval": 0.1,
            "max_episode_time": None,
            **_SOLVER_DEFAULTS,
        }

    @classmethod
    def from_kwargs(cls, **kwargs: Any) -> CrossingConfig:
        """Merge ``kwargs`` over :meth:`default_config` and validate (raises ConfigError)."""
        defaults = cls.default_config()
        check_keys(kwargs, defaults, cls.env_id)
        data = {**defaults, **kwargs}
        return cls(**cls._validate(data))

    @classmethod
    def _validate(cls, data: Mapping[str, Any]) -> dict[str, Any]:
        path = cls.env_id
        solver = SolverConfig.coerce({k: data[k] for k in SOLVER_KEYS}, path)
        speed = data["speed"]
        if speed is None and not cls.controlled:
            fail(f"{path}.speed", speed, "must be a positive number (m/s)")
        scenario = ScenarioConfig.coerce(
            {
                "speed": 10.0 if speed is None else speed,
                "approach_length": data["approach_length"],
                "tail_time": data["tail_time"],
                "monitor": data["monitor"],
            },
            path,
        )
        interval = check_positive(f"{path}.decision_interval", data["decision_interval"], "s")
        steps = round(interval / solver.dt)
        if steps < 1 or abs(steps * solver.dt - interval) > 1e-9 * max(1.0, interval):
            fail(
                f"{path}.decision_interval",
                data["decision_interval"],
                f"must be a whole multiple (>= 1) of dt = {solver.dt:g} s",
            )
        if steps > MAX_STEPS_PER_DECISION:
            fail(
                f"{path}.decision_interval",
                data["decision_interval"],
                f"must be at most {MAX_STEPS_PER_DECISION} steps of dt = {solver.dt:g} s",
            )
        return {
            "bridge": BridgeConfig.coerce(data["bridge"]),
            "vehicle": VehicleConfig.coerce(data["vehicle"]),
            "road": RoadConfig.coerce(data["road"]),
            "solver": solver,
            "speed": None if speed is None else _check_speed(f"{path}.speed", scenario.speed),
            "approach_length": scenario.approach_length,
            "tail_time": scenario.tail_time,
            "monitor": scenario.monitor,
            "decision_interval": interval,
            "max_episode_time": _check_optional_positive(
                f"{path}.max_episode_time", data["max_episode_time"], "s"
            ),
        }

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
        """The flat, plain-valued configuration (the keys ``gymnasium.make`` accepts)."""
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
                out[f.name] = config_to_dict(value)
        return out


@dataclass(frozen=True, kw_only=True)
class _ControlConfig(CrossingConfig):
    """Keys shared by the control tasks."""

    controlled: ClassVar[bool] = True

    initial_speed_range: tuple[float, float]
    min_speed: float
    max_deceleration: float
    progress_weight: float
    time_weight: float
    daf_weight: float
    comfort_weight: float

    @classmethod
    def default_config(cls) -> dict[str, Any]:
        return {
            **super().default_config(),
            "road": "A",
            "speed": None,
            "min_speed": 2.0,
            "progress_weight": 1.0,
            "time_weight": 1.0,
            "daf_weight": 10.0,
            "comfort_weight": 1.0,
        }

    @classmethod
    def _validate(cls, data: Mapping[str, Any]) -> dict[str, Any]:
        path = cls.env_id
        out = super()._validate(data)
        out["initial_speed_range"] = _check_range(
            f"{path}.initial_speed_range", data["initial_speed_range"], "m/s"
        )
        out["min_speed"] = _check_speed(f"{path}.min_speed", data["min_speed"])
        out["max_deceleration"] = _check_acceleration(
            f"{path}.max_deceleration", data["max_deceleration"]
        )
        for key in ("progress_weight", "time_weight", "daf_weight", "comfort_weight"):
            out[key] = _check_weight(f"{path}.{key}", data[key])
        return out

    @staticmethod
    def _check_speeds_within(path: str, out: dict[str, Any], low: float, high: float) -> None:
        """The initial speeds (a fixed ``speed``, else the range) must lie in [low, high] m/s."""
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

    The action maps linearly onto [-``max_deceleration``, ``max_acceleration``] (m/s^2); the
    command is clipped so the speed stays in [``min_speed``, ``max_speed``] (m/s). Exceeding
    ``speed_limit`` (m/s) is penalised. The initial speed is drawn uniformly from
    ``initial_speed_range`` (m/s) unless ``speed`` fixes it.
    """

    env_id: ClassVar[str] = "vbi/SpeedControl-v0"

    max_speed: float
    speed_limit: float
    max_acceleration: float
    speed_limit_weight: float

    @classmethod
    def default_config(cls) -> dict[str, Any]:
        return {
            **super().default_config(),
            "approach_length": 50.0,
            "initial_speed_range": [8.0, 16.0],
            "max_speed": 25.0,
            "speed_limit": 50.0 / 3.6,
            "max_acceleration": 1.5,
            "max_deceleration": 3.0,
            "speed_limit_weight": 5.0,
        }

    @classmethod
    def _validate(cls, data: Mapping[str, Any]) -> dict[str, Any]:
        path = cls.env_id
        out = super()._validate(data)
        out["max_speed"] = _check_speed(f"{path}.max_speed", data["max_speed"])
        if out["max_speed"] <= out["min_speed"]:
            fail(f"{path}.max_speed", out["max_speed"], "must be > min_speed")
        out["speed_limit"] = _check_speed(f"{path}.speed_limit", data["speed_limit"])
        out["max_acceleration"] = _check_acceleration(
            f"{path}.max_acceleration", data["max_acceleration"]
        )
        out["speed_limit_weight"] = _check_weight(
            f"{path}.speed_limit_weight", data["speed_limit_weight"]
        )
        cls._check_speeds_within(path, out, out["min_speed"], out["max_speed"])
        return out

    @property
    def max_travel_speed(self) -> float:
        return self.max_speed

    @property
    def reference_speed(self) -> float:
        """Speed (m/s) of the reference crossing time of the time penalty: the speed limit."""
        return self.speed_limit


@dataclass(frozen=True, kw_only=True)
class BrakingConfig(_ControlConfig):
    """``vbi/Braking-v0``: a braking effort in [0, 1] per decision interval.

    The truck arrives at a speed drawn from ``initial_speed_range`` (m/s) and must be at or
    below ``target_speed`` (m/s) when its front axle reaches ``target_position`` (m from the
    deck entrance; ``None`` = the deck end). Effort e gives a deceleration e x
    ``max_deceleration`` (m/s^2), reduced where needed so the speed stays >= ``min_speed``.
    """

    env_id: ClassVar[str] = "vbi/Braking-v0"

    target_speed: float
    target_position: float | None
    target_weight: float

    @classmethod
    def default_config(cls) -> dict[str, Any]:
        return {
            **super().default_config(),
            "approach_length": 30.0,
            "initial_speed_range": [18.0, 24.0],
            "max_deceleration": 5.0,
            "target_speed": 8.0,
            "target_position": None,
            "target_weight": 10.0,
        }

    @classmethod
    def _validate(cls, data: Mapping[str, Any]) -> dict[str, Any]:
        path = cls.env_id
        out = super()._validate(data)
        out["target_speed"] = _check_speed(f"{path}.target_speed", data["target_speed"])
        if out["target_speed"] < out["min_speed"]:
            fail(
                f"{path}.target_speed",
                out["target_speed"],
                f"must be >= min_speed = {out['min_speed']:g} m/s (else it cannot be met)",
            )
        tp = data["target_position"]
        out["target_position"] = (
            None if tp is None else check_nonnegative(f"{path}.target_position", tp, "m")
        )
        out["target_weight"] = _check_weight(f"{path}.target_weight", data["target_weight"])
        cls._check_speeds_within(path, out, out["min_speed"], math.inf)
        return out

    @property
    def max_travel_speed(self) -> float:
        return self.initial_speeds[1]

    @property
    def reference_speed(self) -> float:
        """Speed (m/s) of the reference crossing time of the time penalty: the target speed."""
        return self.target_speed
