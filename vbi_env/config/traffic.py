"""Traffic: several vehicles on the deck, each with its own start, speed and acceleration.

``simulate(traffic=[{"vehicle": ..., "position": x0, "speed": v, "acceleration": a}, ...])``
(docs/model.md §13). Each entry is one vehicle of any kind (independent axles, a rigid body,
an articulated vehicle, or a platoon table: several independent-axle vehicles at one speed)
with

- ``position`` x0 (m): the deck coordinate of its front axle at t = 0 (measured from the deck
  start, the x of ``bridge.supports``; on the deck or beyond either end);
- ``speed`` v (m/s, signed, nonzero): v > 0 drives towards increasing x, v < 0 towards x = 0,
  the vehicle facing its direction of travel (its front axle leads), as ``direction = -1``;
- ``acceleration`` a (m/s^2, default 0) along the direction of travel (a < 0 brakes), constant
  from t = 0, with the stop rule of docs/model.md §7 (a braking vehicle stops and stays).

What needs the deck (whether a vehicle ever reaches it, the run's length) is checked when the
model is planned (:func:`vbi_env.core.traffic.plan_traffic`); here the entries' keys, types
and values.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

from vbi_env.config.platoon import PlatoonConfig
from vbi_env.config.ranges import MAX_AXLES, Range
from vbi_env.config.rigid_vehicle import RigidVehicleConfig, coerce_vehicle
from vbi_env.config.vehicle import VehicleConfig
from vbi_env.errors import check_keys, check_real, check_sequence, fail

__all__ = [
    "TRAFFIC_ACCELERATION",
    "TRAFFIC_KEYS",
    "TRAFFIC_POSITION",
    "TRAFFIC_SPEED",
    "TrafficConfig",
    "TrafficEntryConfig",
    "coerce_traffic",
]

#: Keys of a traffic entry (``acceleration`` optional, default 0).
TRAFFIC_KEYS = ("vehicle", "position", "speed", "acceleration")
#: Accepted magnitude of an entry's speed (m/s; the sign gives the direction, 0 is refused).
TRAFFIC_SPEED = Range(0.01, 100.0, "m/s")
#: Accepted acceleration along the direction of travel (m/s^2; a truck brakes at up to ~8).
TRAFFIC_ACCELERATION = Range(-10.0, 10.0, "m/s^2")
#: Accepted start position of a front axle (deck coordinate, m).
TRAFFIC_POSITION = Range(-1e4, 1e4, "m")

AnyVehicleConfig = VehicleConfig | RigidVehicleConfig | PlatoonConfig


@dataclass(frozen=True)
class TrafficEntryConfig:
    """One vehicle of a traffic: what it is, where it starts, how it moves (SI units).

    Attributes
    ----------
    vehicle : VehicleConfig, RigidVehicleConfig or PlatoonConfig
        The vehicle (a platoon: its members at one speed, docs/model.md §10).
    position : float
        Deck coordinate of its front axle at t = 0 (m).
    speed : float
        Signed speed at t = 0 (m/s): > 0 towards increasing x, < 0 towards x = 0.
    acceleration : float
        Constant acceleration along the direction of travel (m/s^2, < 0 brakes).
    """

    vehicle: AnyVehicleConfig
    position: float
    speed: float
    acceleration: float = 0.0

    @property
    def direction(self) -> int:
        """+1 towards increasing deck x, -1 towards x = 0."""
        return 1 if self.speed > 0 else -1

    @property
    def speed_magnitude(self) -> float:
        """|speed| (m/s)."""
        return abs(self.speed)

    @property
    def rigid(self) -> bool:
        """Whether the vehicle is a rigid-body (or articulated) vehicle."""
        return isinstance(self.vehicle, RigidVehicleConfig)


@dataclass(frozen=True)
class TrafficConfig:
    """The vehicles of a traffic case, in the order given (hashable: a model cache key).

    Attributes
    ----------
    entries : tuple of TrafficEntryConfig
        One or more vehicles.
    """

    entries: tuple[TrafficEntryConfig, ...]

    @property
    def n_entries(self) -> int:
        """Number of entries (a platoon table counts once)."""
        return len(self.entries)

    @property
    def n_axles(self) -> int:
        """Axles of every vehicle."""
        return sum(e.vehicle.n_axles for e in self.entries)

    @property
    def name(self) -> str:
        """A label: the vehicles' names joined by ``|``."""
        return "|".join(e.vehicle.name for e in self.entries)


def coerce_traffic(data: Any, path: str = "traffic") -> TrafficConfig:
    """Check a traffic list ``[{"vehicle": ..., "position": x0, "speed": v, ...}, ...]``.

    Parameters
    ----------
    data : sequence of Mapping, or TrafficConfig
        The entries (keys :data:`TRAFFIC_KEYS`): ``vehicle`` any vehicle setting (a preset
        name, a table, a config, a platoon table); ``position`` (m) in
        :data:`TRAFFIC_POSITION`; ``speed`` (m/s) nonzero with magnitude in
        :data:`TRAFFIC_SPEED`; ``acceleration`` (m/s^2, default 0) in
        :data:`TRAFFIC_ACCELERATION`.
    path : str
        Name of the list, for the messages (``traffic[1].speed``).

    Returns
    -------
    TrafficConfig
        The checked entries.

    Raises
    ------
    ConfigError
        Not a non-empty list, an entry that is not a table, an unknown or missing key, an
        unknown vehicle or a bad vehicle table, a value of the wrong type or outside its
        range, a zero speed, more than :data:`~vbi_env.config.MAX_AXLES` axles in all; the
        message names the entry's index, the key, the value and what is allowed.
    """
    if isinstance(data, TrafficConfig):
        return data
    items = check_sequence(path, data, min_len=1)
    entries = []
    for i, item in enumerate(items):
        where = f"{path}[{i}]"
        if isinstance(item, TrafficEntryConfig):
            entries.append(item)
            continue
        if not isinstance(item, Mapping):
            fail(
                where,
                item,
                "a table {'vehicle': ..., 'position': x0 (m), 'speed': v (m/s), "
                "'acceleration': a (m/s^2, optional)}",
            )
        check_keys(item, TRAFFIC_KEYS, where)
        for key in ("vehicle", "position", "speed"):
            if key not in item:
                fail(f"{where}.{key}", None, f"must be given (a traffic entry needs {key!r})")
        vehicle = coerce_vehicle(item["vehicle"], f"{where}.vehicle")
        low, high, unit = TRAFFIC_POSITION
        position = check_real(f"{where}.position", item["position"], low=low, high=high, unit=unit)
        speed = check_real(f"{where}.speed", item["speed"], unit=TRAFFIC_SPEED.unit)
        if not TRAFFIC_SPEED.low <= abs(speed) <= TRAFFIC_SPEED.high:
            fail(
                f"{where}.speed",
                item["speed"],
                f"must have a magnitude in [{TRAFFIC_SPEED.low:g}, {TRAFFIC_SPEED.high:g}] m/s "
                "(the sign is the direction: > 0 towards increasing deck x, < 0 towards x = 0; "
                "a vehicle at rest is not traffic)",
            )
        low, high, unit = TRAFFIC_ACCELERATION
        accel = check_real(
            f"{where}.acceleration", item.get("acceleration", 0.0), low=low, high=high, unit=unit
        )
        entries.append(
            TrafficEntryConfig(
                vehicle=vehicle, position=position, speed=speed, acceleration=accel + 0.0
            )
        )
    total = sum(e.vehicle.n_axles for e in entries)
    if total > MAX_AXLES:
        fail(path, f"[{len(entries)} vehicles, {total} axles]", f"at most {MAX_AXLES} axles")
    return TrafficConfig(entries=tuple(entries))
