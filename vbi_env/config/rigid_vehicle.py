"""Rigid-body vehicle configuration: bodies with pitch, axles, actuator (docs/model.md §6).

A vehicle table with a ``body`` key is a rigid-body vehicle (:class:`RigidVehicleConfig`):
``body`` (mass, pitch inertia, centre of gravity), ``axles`` (unsprung mass, suspension and
tyre: no ``body_mass``), ``axle_spacing``, optional ``load_sharing`` groups and ``trailer``
(a semitrailer on a fifth-wheel pin), and the longitudinal ``actuator``. Each key is declared
once (:func:`~vbi_env.config.declare.param`); the rules that tie the tables together (the
centre of gravity inside the wheelbase, the pin ahead of the trailer's axles, ...) are written
out in :meth:`RigidVehicleConfig.coerce`. The parameters of the presets and their sources:
``docs/vehicles.md``.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

from vbi_env import presets
from vbi_env.config.declare import (
    NO_UNIT,
    check_declared,
    coerce_declared,
    keys_of,
    param,
)
from vbi_env.config.platoon import PlatoonConfig, coerce_platoon, is_platoon
from vbi_env.config.ranges import MAX_AXLES, RANGES
from vbi_env.config.vehicle import VehicleConfig, coerce_axles, is_rigid
from vbi_env.errors import check_int, check_keys, check_sequence, fail

__all__ = [
    "ActuatorConfig",
    "BodyConfig",
    "RigidAxleConfig",
    "RigidVehicleConfig",
    "TrailerConfig",
    "coerce_vehicle",
    "is_rigid",
]


@dataclass(frozen=True)
class BodyConfig:
    """The (tractor) body: mass, pitch inertia and centre of gravity."""

    mass: float = param(doc="body (sprung) mass", within=RANGES["body_mass"])
    pitch_inertia: float = param(
        doc="pitch moment of inertia about the centre of gravity", within=RANGES["pitch_inertia"]
    )
    cg_position: float = param(
        doc="centre of gravity, behind the front axle (inside the wheelbase)",
        within=RANGES["vehicle_position"],
    )
    cg_height: float = param(
        doc="centre-of-gravity height above the road", within=RANGES["cg_height"]
    )

    @classmethod
    def coerce(cls, data: Any, path: str = "vehicle.body") -> BodyConfig:
        """Build from a dict or self."""
        return coerce_declared(cls, data, path)


@dataclass(frozen=True)
class TrailerConfig:
    """A semitrailer joined to the body (the tractor) at a fifth-wheel pin."""

    mass: float = param(doc="trailer body mass", within=RANGES["body_mass"])
    pitch_inertia: float = param(
        doc="trailer pitch moment of inertia about its centre of gravity",
        within=RANGES["pitch_inertia"],
    )
    cg_position: float = param(
        doc="trailer centre of gravity, behind the front axle",
        within=RANGES["vehicle_position"],
    )
    cg_height: float = param(doc="trailer centre-of-gravity height", within=RANGES["cg_height"])
    pin_position: float = param(
        doc="fifth-wheel pin, behind the front axle", within=RANGES["vehicle_position"]
    )
    pin_height: float = param(doc="fifth-wheel pin height", within=RANGES["cg_height"])
    first_axle: int = param(
        doc="index (0-based) of the trailer's first axle",
        unit=NO_UNIT,
        kind="int",
        low=2,
        high=MAX_AXLES - 1,
    )

    @classmethod
    def coerce(cls, data: Any, path: str = "vehicle.trailer") -> TrailerConfig | None:
        """Build from a dict, ``None`` (no trailer) or self."""
        if data is None:
            return None
        return coerce_declared(cls, data, path)


@dataclass(frozen=True)
class RigidAxleConfig:
    """One axle of a rigid-body vehicle: an unsprung mass on a suspension and a tyre."""

    axle_mass: float = param(
        doc="axle (unsprung) mass", within=RANGES["axle_mass"], low=0.0, low_open=True
    )
    suspension_stiffness: float = param(
        doc="suspension spring stiffness", within=RANGES["spring_stiffness"]
    )
    suspension_damping: float = param(
        0.0,
        doc="suspension damping coefficient",
        within=RANGES["spring_damping"],
        dataclass_default=False,
    )
    tyre_stiffness: float = param(doc="tyre stiffness", within=RANGES["spring_stiffness"])
    tyre_damping: float = param(
        0.0, doc="tyre damping coefficient", within=RANGES["spring_damping"]
    )

    @classmethod
    def coerce(cls, data: Any, path: str) -> RigidAxleConfig:
        """Build from a dict or self; ``body_mass`` is refused (the body is one mass)."""
        if isinstance(data, cls):
            return data
        if hasattr(data, "get") and "body_mass" in data:
            fail(
                f"{path}.body_mass",
                data["body_mass"],
                "not a key of a rigid-body vehicle's axle: its body mass is vehicle.body.mass "
                "(remove 'body' for independent axles)",
            )
        return coerce_declared(cls, data, path)


@dataclass(frozen=True)
class ActuatorConfig:
    """Longitudinal actuators: lagged drive and brake forces, jerk limit, resistances."""

    drive_time_constant: float = param(
        0.6,
        doc="first-order lag of the drive force",
        unit="s",
        low=0.0,
        low_open=True,
        high=100.0,
    )
    brake_time_constant: float = param(
        0.45,
        doc="first-order lag of the brake force (FMVSS 121: 0.45 s)",
        unit="s",
        low=0.0,
        low_open=True,
        high=100.0,
    )
    max_jerk: float = param(
        5.0,
        doc="rate limit of the requested acceleration (inf: none)",
        unit="m/s^3",
        low=0.0,
        low_open=True,
        high=1e6,
        allow_inf=True,
    )
    rolling_resistance: float = param(
        0.007, doc="rolling-resistance coefficient C_rr", low=0.0, high=0.1
    )
    drag_area: float = param(
        0.0, doc="aerodynamic drag area C_d A (0: no drag)", unit="m^2", low=0.0, high=100.0
    )
    grade: float = param(0.0, doc="road grade, uphill positive", unit="rad", low=-0.3, high=0.3)

    @classmethod
    def coerce(cls, data: Any, path: str = "vehicle.actuator") -> ActuatorConfig:
        """Build from a dict, ``None`` (the defaults) or self."""
        return coerce_declared(cls, {} if data is None else data, path)


def _check_groups(path: str, value: Any, n: int) -> tuple[tuple[int, ...], ...]:
    """Load-sharing groups: lists of >= 2 consecutive axle indices, disjoint."""
    groups = []
    seen: set[int] = set()
    for g, raw in enumerate(check_sequence(path, value)):
        items = check_sequence(f"{path}[{g}]", raw, min_len=2)
        idx = tuple(
            check_int(f"{path}[{g}][{k}]", v, low=0, high=n - 1) for k, v in enumerate(items)
        )
        if list(idx) != list(range(idx[0], idx[0] + len(idx))):
            fail(f"{path}[{g}]", raw, "must list consecutive axle indices, front to rear")
        if seen & set(idx):
            fail(f"{path}[{g}]", raw, "an axle may belong to one load-sharing group only")
        seen |= set(idx)
        groups.append(idx)
    return tuple(groups)


@dataclass(frozen=True)
class RigidVehicleConfig:
    """A rigid-body vehicle (docs/model.md §6).

    A body with bounce and pitch on n axles, optionally a semitrailer on a fifth-wheel pin,
    and its longitudinal actuators.
    """

    name: str = param("custom", doc="a label", kind="text", dataclass_default=False)
    body: BodyConfig = param(doc="the (tractor) body", kind="rule", allowed="a table of body keys")
    axles: tuple[RigidAxleConfig, ...] = param(
        doc="the axles, front to rear",
        kind="rule",
        allowed=f"a list of 2 to {MAX_AXLES} axle tables",
    )
    axle_spacing: tuple[float, ...] = param(
        doc="distances between consecutive axles, front to rear",
        within=RANGES["axle_spacing"],
        kind="rule",
        allowed="a list of n_axles - 1 distances in {range}",
    )
    load_sharing: tuple[tuple[int, ...], ...] = param(
        [],
        doc="groups of consecutive axles on a load-sharing suspension (0-based indices)",
        kind="rule",
        allowed="a list of lists of >= 2 consecutive axle indices",
        factory=tuple,
    )
    trailer: TrailerConfig | None = param(
        None,
        doc="a semitrailer on a fifth-wheel pin (None: a single body)",
        kind="rule",
        allowed="a table of trailer keys, or None",
    )
    actuator: ActuatorConfig = param(
        None,
        doc="longitudinal actuators (None: the defaults)",
        kind="rule",
        allowed="a table of actuator keys, or None",
        factory=ActuatorConfig,
    )

    rigid = True

    @property
    def n_axles(self) -> int:
        """Number of axles."""
        return len(self.axles)

    @classmethod
    def coerce(cls, data: Any, path: str = "vehicle") -> RigidVehicleConfig:
        """Build from a preset name, a dict (merged over a preset if it has ``preset``) or self.

        The cross-table rules follow the generic checks.
        """
        if isinstance(data, cls):
            return data
        if isinstance(data, str):
            data = presets.vehicle_preset(data, path)
        check_keys(data, [*keys_of(cls), "preset"], path)
        if "preset" in data:
            base = presets.vehicle_preset(data["preset"], f"{path}.preset")
            data = {**base, **{k: v for k, v in data.items() if k != "preset"}}
        for key in ("body", "axles"):
            if key not in data:
                fail(path, dict(data), f"missing key {key!r}")
        body = BodyConfig.coerce(data["body"], f"{path}.body")
        axles, spacing = coerce_axles(cls, RigidAxleConfig, data, path, min_axles=2)
        n = len(axles)
        offsets = [0.0]
        for s in spacing:
            offsets.append(offsets[-1] + s)
        trailer = TrailerConfig.coerce(data.get("trailer"), f"{path}.trailer")
        last_body_axle = n - 1
        if trailer is not None:
            first = trailer.first_axle
            if first > n - 1:
                fail(
                    f"{path}.trailer.first_axle",
                    first,
                    f"must be an axle index in [2, {n - 1}]: the tractor keeps >= 2 axles and "
                    "the trailer >= 1",
                )
            last_body_axle = first - 1
            x_first = offsets[first]
            if not 0.0 < trailer.pin_position < x_first:
                fail(
                    f"{path}.trailer.pin_position",
                    trailer.pin_position,
                    f"must lie behind the front axle and ahead of the trailer's first axle: "
                    f"in (0, {x_first:g}) m",
                )
            if not trailer.pin_position < trailer.cg_position < offsets[-1]:
                fail(
                    f"{path}.trailer.cg_position",
                    trailer.cg_position,
                    f"must lie between the pin and the last axle: in "
                    f"({trailer.pin_position:g}, {offsets[-1]:g}) m",
                )
        wheelbase = offsets[last_body_axle]
        if not 0.0 < body.cg_position < wheelbase:
            fail(
                f"{path}.body.cg_position",
                body.cg_position,
                f"must lie inside the body's wheelbase: in (0, {wheelbase:g}) m behind the "
                "front axle",
            )
        groups = _check_groups(f"{path}.load_sharing", data.get("load_sharing", []), n)
        if trailer is not None:
            for g, idx in enumerate(groups):
                if idx[0] < trailer.first_axle <= idx[-1]:
                    fail(
                        f"{path}.load_sharing[{g}]",
                        list(idx),
                        "a load-sharing group may not span tractor and trailer axles",
                    )
        return cls(
            name=check_declared(cls, "name", data.get("name", "custom"), path),
            body=body,
            axles=axles,
            axle_spacing=spacing,
            load_sharing=groups,
            trailer=trailer,
            actuator=ActuatorConfig.coerce(data.get("actuator"), f"{path}.actuator"),
        )


def coerce_vehicle(
    data: Any, path: str = "vehicle"
) -> VehicleConfig | RigidVehicleConfig | PlatoonConfig:
    """Build a vehicle config of any kind.

    :class:`RigidVehicleConfig` for a table with a ``body`` key (or such a preset);
    :class:`~vbi_env.config.platoon.PlatoonConfig` for a table with a ``vehicles`` key
    (several vehicles one behind the other, docs/model.md §10; one vehicle in it is that
    vehicle's config); else :class:`~vbi_env.config.vehicle.VehicleConfig` (independent axles;
    ``None`` is the paper's truck).
    """
    if is_platoon(data):
        return coerce_platoon(data, path)
    if isinstance(data, list | tuple):
        fail(
            path,
            data,
            "one vehicle (a preset name or a table); several vehicles are a table "
            "{'vehicles': [...], 'headway': [...] (m)} (a platoon)",
        )
    if data is not None and is_rigid(data, path):
        return RigidVehicleConfig.coerce(data, path)
    return VehicleConfig.coerce(data, path)
