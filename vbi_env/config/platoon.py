"""Several vehicles on the deck, one behind the other: a platoon (docs/model.md §10).

``vehicle`` may be a list of vehicles (preset names, tables or configs of independent-axle
vehicles) with ``headway``: the n - 1 gaps (m) from the rear axle of each vehicle to the front
axle of the next, all in the same lane at the same speed. Independent two-mass axles couple
only through the deck, so a platoon is one vehicle whose axle list is the members' axle lists
end to end, the axle spacings joined by the headways (:attr:`PlatoonConfig.combined`); the
front axle of the platoon is its first vehicle's front axle. Each axle keeps the index of its
vehicle (:attr:`PlatoonConfig.axle_vehicle`), so every per-axle quantity (static load, tyre
force, smallest tyre force) stays attributable to its truck.

A rigid-body vehicle (docs/model.md §6) is refused in a platoon: its body couples its axles
through a mass matrix and pitch, and the members' bodies would need block-diagonal DOFs that
the core's rigid-body vehicle does not assemble.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

from vbi_env.config.ranges import MAX_AXLES, Range
from vbi_env.config.rigid_vehicle import RigidVehicleConfig, coerce_vehicle, is_rigid
from vbi_env.config.vehicle import PlatoonConfig, VehicleConfig
from vbi_env.errors import check_real, check_sequence, fail

__all__ = ["HEADWAY", "PlatoonConfig", "coerce_platoon", "is_vehicle_list"]  # PlatoonConfig:
# declared in vbi_env.config.vehicle (beside VehicleConfig, which coerce_vehicle passes through)

#: Accepted headway (rear axle of a vehicle to the front axle of the next, m). The lower end is
#: two trucks bumper to bumper: a rear overhang of about 1.2 m behind the last axle and a front
#: overhang of about 1.3 m ahead of the first axle (a 6x4 dumper; an assumption); a shorter
#: gap would overlap the bodies. The upper end keeps a platoon on a road table of sane size.
HEADWAY = Range(2.5, 1e3, "m")


def is_vehicle_list(value: Any) -> bool:
    """Tell whether a ``vehicle`` setting is a list of vehicles (a platoon) rather than one."""
    return isinstance(value, list | tuple)


def coerce_platoon(
    vehicle: Any, headway: Any = None, path: str = "vehicle", headway_path: str = "headway"
) -> VehicleConfig | RigidVehicleConfig | PlatoonConfig:
    """Check a ``vehicle`` setting and its ``headway``: one vehicle, or a list (a platoon).

    Parameters
    ----------
    vehicle : Any
        One vehicle (preset name, table, config, None: the paper's truck) or a list of
        independent-axle vehicles, front to rear.
    headway : float, sequence of float or None
        With a list of n vehicles: the n - 1 gaps (m), rear axle to the next front axle, in
        :data:`HEADWAY`; one number is every gap. None (or an empty list) with one vehicle.
    path, headway_path : str
        Names of the two settings, for the messages.

    Returns
    -------
    VehicleConfig, RigidVehicleConfig or PlatoonConfig
        One vehicle's config (a list of one vehicle is that vehicle), else the platoon.

    Raises
    ------
    ConfigError
        An empty list, an unknown preset or bad table in it (named by its index), a rigid-body
        vehicle in a list, more than :data:`~vbi_env.config.MAX_AXLES` axles in all, a headway
        with one vehicle, the wrong number of headways, or a headway outside :data:`HEADWAY`
        (one that overlaps two vehicles).
    """
    if isinstance(vehicle, PlatoonConfig):
        return vehicle
    if not is_vehicle_list(vehicle):
        if headway is not None and not (is_vehicle_list(headway) and len(headway) == 0):
            fail(
                headway_path,
                headway,
                "must be None with one vehicle: give `vehicle` as a list of vehicles (a "
                "platoon) to set the gaps between them",
            )
        return coerce_vehicle(vehicle, path)
    items = check_sequence(path, vehicle, min_len=1)
    members = []
    for i, v in enumerate(items):
        where = f"{path}[{i}]"
        if isinstance(v, RigidVehicleConfig) or (v is not None and is_rigid(v, where)):
            name = v if isinstance(v, str) else getattr(v, "name", "a table with a 'body' key")
            fail(
                where,
                name,
                "a rigid-body vehicle cannot run in a platoon (its body DOFs would need a "
                "block-diagonal assembly the core does not make); use independent-axle "
                "vehicles such as 'foton-dumper'",
            )
        members.append(VehicleConfig.coerce(v, where))
    n = len(members)
    gaps = _headways(headway, n, headway_path)
    total = sum(m.n_axles for m in members)
    if total > MAX_AXLES:
        fail(path, f"[{n} vehicles, {total} axles]", f"at most {MAX_AXLES} axles in all")
    freqs = sorted({m.engine.frequency for m in members if any(a > 0 for a in m.engine.amplitude)})
    if len(freqs) > 1:
        fail(
            f"{path}[...].engine.frequency",
            freqs,
            "the vehicles of a platoon with engine excitation must share one frequency (Hz)",
        )
    if n == 1:
        return members[0]
    return PlatoonConfig(vehicles=tuple(members), headway=gaps)


def _headways(headway: Any, n: int, path: str) -> tuple[float, ...]:
    """Check the n - 1 headways (m) of n vehicles: a number (every gap) or a list."""
    low, high, unit = HEADWAY

    def check(where: str, value: Any) -> float:
        gap = check_real(where, value, unit=unit)
        if not low <= gap <= high:
            fail(
                where,
                value,
                f"must be in [{low:g}, {high:g}] {unit} (rear axle to the next front axle; "
                f"below {low:g} m two vehicles overlap)",
            )
        return gap

    if n == 1:
        if headway is None or (is_vehicle_list(headway) and len(headway) == 0):
            return ()
        fail(path, headway, "must be None or [] for a single vehicle (no gap to set)")
    if headway is None:
        fail(path, headway, f"must give the {n - 1} gap(s) (m) between the {n} vehicles")
    if isinstance(headway, str | bytes | Mapping) or not is_vehicle_list(headway):
        return (check(path, headway),) * (n - 1)
    if len(headway) != n - 1:
        fail(
            path,
            list(headway),
            f"must be a number or a list of {n - 1} gap(s) (m) for {n} vehicles, "
            "rear axle to the next front axle",
        )
    return tuple(check(f"{path}[{i}]", v) for i, v in enumerate(headway))
