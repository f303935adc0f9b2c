"""Several vehicles on the deck, one behind the other: a platoon (docs/model.md §10).

A platoon is a vehicle table ``{"vehicles": [...], "headway": [...]}``: ``vehicles`` the
independent-axle vehicles front to rear (preset names, tables or configs, the vehicle library
included), ``headway`` the n - 1 gaps (m) from the rear axle of each to the front axle of the
next (one number: every gap), all in one lane at one speed. It goes wherever a vehicle goes
(``vbi_env.simulate(vehicle=...)``, the ``vehicle`` key of ``vbi/Crossing-v0``, a study's
``[env.vehicle]``). Independent two-mass axles couple only through the deck, so a platoon is
one vehicle whose axle list is the members' axle lists end to end, the axle spacings joined by
the headways (:attr:`PlatoonConfig.combined`); its front axle is its first vehicle's front
axle. Each axle keeps the index of its vehicle (:attr:`PlatoonConfig.axle_vehicle`), so every
per-axle quantity (static load, tyre force, smallest tyre force) stays attributable.

A rigid-body vehicle (docs/model.md §6) is refused in a platoon: its body couples its axles
through a mass matrix and pitch, and the members' bodies would need block-diagonal DOFs that
the core's rigid-body vehicle does not assemble.
"""

from __future__ import annotations

import copy
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

from vbi_env.config.ranges import MAX_AXLES, Range
from vbi_env.config.vehicle import EngineConfig, VehicleConfig, is_rigid, shown_vehicle
from vbi_env.errors import check_keys, check_real, check_sequence, fail

__all__ = [
    "HEADWAY",
    "PLATOON_KEYS",
    "PlatoonConfig",
    "check_platoons",
    "coerce_platoon",
    "is_platoon",
    "platoon_label",
    "with_headway",
]

#: Accepted headway (rear axle of a vehicle to the front axle of the next, m). The lower end is
#: two trucks bumper to bumper: a rear overhang of about 1.2 m behind the last axle and a front
#: overhang of about 1.3 m ahead of the first axle (a 6x4 dumper; an assumption); a shorter
#: gap would overlap the bodies. The upper end keeps a platoon on a road table of sane size.
HEADWAY = Range(2.5, 1e3, "m")
#: Keys of a platoon table.
PLATOON_KEYS = ("vehicles", "headway")


def is_platoon(data: Any) -> bool:
    """Tell whether a vehicle setting is a platoon (a table with ``vehicles``, or its config)."""
    return isinstance(data, PlatoonConfig) or (isinstance(data, Mapping) and "vehicles" in data)


def with_headway(vehicle: Any, headway: Any, path: str = "headway") -> Any:
    """Return the vehicle setting of a list of vehicles and its headways: the platoon table.

    ``vehicle=[v1, v2, ...]`` with ``headway=[h1, ...]`` (m) is the same as
    ``vehicle={"vehicles": [v1, v2, ...], "headway": [h1, ...]}``; with ``headway=None`` the
    setting is returned unchanged (a list is then refused where it is checked). A headway
    beside anything but a list of vehicles raises ConfigError naming ``path``.
    """
    if headway is None:
        return vehicle
    if isinstance(vehicle, list | tuple):
        return {"vehicles": list(vehicle), "headway": headway}
    fail(
        path,
        headway,
        "only with a list of vehicles (vehicle=[v1, v2, ...]); a platoon table carries its "
        "own 'headway'",
    )


@dataclass(frozen=True)
class PlatoonConfig:
    """Independent-axle vehicles one behind the other, ``headway`` (m) apart, same lane.

    Built and checked by :func:`coerce_platoon` from a table ``{"vehicles": [...],
    "headway": [...]}`` (``config_to_dict`` gives that table back). It offers the attributes of a
    :class:`~vbi_env.config.VehicleConfig` (``axles``, ``axle_spacing``, ``engine``,
    ``cg_height``, ``name``, ``n_axles``) for the combined vehicle, so the core runs it as one
    vehicle, and knows which axles belong to which member.

    Attributes
    ----------
    vehicles : tuple of VehicleConfig
        The members, front to rear (two or more).
    headway : tuple of float
        Rear axle of vehicle k to the front axle of vehicle k + 1 (m), n - 1 of them.
    """

    vehicles: tuple[VehicleConfig, ...]
    headway: tuple[float, ...]

    @property
    def n_vehicles(self) -> int:
        """Number of vehicles."""
        return len(self.vehicles)

    @property
    def combined(self) -> VehicleConfig:
        """The platoon as one vehicle: the axles end to end, spacings joined by the headways."""
        axles, spacing = [], []
        for k, v in enumerate(self.vehicles):
            if k:
                spacing.append(self.headway[k - 1])
            axles.extend(v.axles)
            spacing.extend(v.axle_spacing)
        return VehicleConfig(
            name=self.name,
            axles=tuple(axles),
            axle_spacing=tuple(spacing),
            engine=self.engine,
            cg_height=self.vehicles[0].cg_height,
        )

    @property
    def name(self) -> str:
        """A label: the members' names joined by ``+``."""
        return "+".join(v.name for v in self.vehicles)

    @property
    def axles(self) -> tuple:
        """Every axle, front to rear."""
        return tuple(a for v in self.vehicles for a in v.axles)

    @property
    def axle_spacing(self) -> tuple[float, ...]:
        """Distances between consecutive axles (m), the headways included."""
        return self.combined.axle_spacing

    @property
    def n_axles(self) -> int:
        """Number of axles of the whole platoon."""
        return sum(v.n_axles for v in self.vehicles)

    @property
    def cg_height(self) -> float:
        """The first vehicle's centre-of-gravity height (m); each member keeps its own."""
        return self.vehicles[0].cg_height

    @property
    def engine(self) -> EngineConfig:
        """The members' engine excitations, axle by axle (one frequency, checked)."""
        on = [v.engine.frequency for v in self.vehicles if any(a > 0 for a in v.engine.amplitude)]
        return EngineConfig(
            amplitude=tuple(a for v in self.vehicles for a in v.engine.amplitude),
            frequency=on[0] if on else 0.0,
            phase=tuple(p for v in self.vehicles for p in v.engine.phase),
        )

    @property
    def axle_vehicle(self) -> tuple[int, ...]:
        """Index of the vehicle (0 = the front one) of each axle, front to rear."""
        return tuple(k for k, v in enumerate(self.vehicles) for _ in v.axles)

    @property
    def vehicle_offsets(self) -> tuple[float, ...]:
        """Front axle of each vehicle, behind the platoon's front axle (m)."""
        out, x = [0.0], 0.0
        for k in range(1, self.n_vehicles):
            x += sum(self.vehicles[k - 1].axle_spacing) + self.headway[k - 1]
            out.append(x)
        return tuple(out)


def coerce_platoon(data: Any, path: str = "vehicle") -> VehicleConfig | PlatoonConfig:
    """Check a platoon table ``{"vehicles": [...], "headway": [...]}``.

    Parameters
    ----------
    data : Mapping or PlatoonConfig
        ``vehicles``: independent-axle vehicles, front to rear (preset names, tables or
        configs); ``headway``: with n vehicles the n - 1 gaps (m) from the rear axle of each to
        the front axle of the next, in :data:`HEADWAY` (one number: every gap; omitted or
        ``[]`` with one vehicle).
    path : str
        Name of the table, for the messages.

    Returns
    -------
    VehicleConfig or PlatoonConfig
        The platoon; a table of one vehicle is that vehicle's config.

    Raises
    ------
    ConfigError
        An unknown key, an empty list, an unknown preset or bad table in it (named by its
        index), a rigid-body vehicle in it, more than :data:`~vbi_env.config.MAX_AXLES` axles
        in all, the wrong number of headways, a headway outside :data:`HEADWAY` (one that
        overlaps two vehicles), or engines of different frequencies.
    """
    if isinstance(data, PlatoonConfig):
        return data
    check_keys(data, PLATOON_KEYS, path)
    items = check_sequence(f"{path}.vehicles", data["vehicles"], min_len=1)
    members = []
    for i, v in enumerate(items):
        where = f"{path}.vehicles[{i}]"
        if is_platoon(v) or (v is not None and is_rigid(v, where)):
            fail(
                where,
                shown_vehicle(v),
                "an independent-axle vehicle (e.g. 'foton-dumper'): a rigid-body vehicle "
                "cannot run in a platoon (its body DOFs would need a block-diagonal assembly "
                "the core does not make), nor can a platoon",
            )
        members.append(VehicleConfig.coerce(v, where))
    n = len(members)
    gaps = _headways(data.get("headway"), n, f"{path}.headway")
    total = sum(m.n_axles for m in members)
    if total > MAX_AXLES:
        fail(f"{path}.vehicles", f"[{n} vehicles, {total} axles]", f"at most {MAX_AXLES} axles")
    freqs = sorted({m.engine.frequency for m in members if any(a > 0 for a in m.engine.amplitude)})
    if len(freqs) > 1:
        fail(
            f"{path}.vehicles[...].engine.frequency",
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

    listed = isinstance(headway, list | tuple)
    if n == 1:
        if headway is None or (listed and len(headway) == 0):
            return ()
        fail(path, headway, "must be omitted or [] for a single vehicle (no gap to set)")
    if headway is None:
        fail(path, headway, f"must give the {n - 1} gap(s) (m) between the {n} vehicles")
    if not listed:
        return (check(path, headway),) * (n - 1)
    if len(headway) != n - 1:
        fail(
            path,
            list(headway),
            f"must be a number or a list of {n - 1} gap(s) (m) for {n} vehicles, "
            "rear axle to the next front axle",
        )
    return tuple(check(f"{path}[{i}]", v) for i, v in enumerate(headway))


def check_platoons(path: str, value: Any) -> tuple[dict[str, Any], ...]:
    """Check a list of distinct platoon tables (a study's ``platoons``), each by coerce_platoon.

    Parameters
    ----------
    path : str
        Name of the key, for the messages.
    value : Any
        A list of platoon tables (a table of one vehicle is that vehicle alone).

    Returns
    -------
    tuple of dict
        The tables, plain (as TOML holds them).
    """
    out = []
    for i, table in enumerate(check_sequence(path, value)):
        if not (isinstance(table, Mapping) and is_platoon(table)):
            fail(f"{path}[{i}]", table, "a platoon table {vehicles = [...], headway = [...] (m)}")
        coerce_platoon(table, f"{path}[{i}]")
        out.append(copy.deepcopy(dict(table)))
    labels = [platoon_label(t) for t in out]
    for i, label in enumerate(labels):
        if labels.index(label) != i:
            fail(f"{path}[{i}]", out[i], f"repeats the platoon {label!r}")
    return tuple(out)


def platoon_label(table: Mapping[str, Any]) -> str:
    """Return a folder-safe label of a platoon table: ``2x-foton-dumper-10m``, ``foton-dumper``.

    The vehicles (``<n>x-<name>`` when they are all the same), then the headways (m).
    """
    cfg = coerce_platoon(table, "platoon")
    members = cfg.vehicles if isinstance(cfg, PlatoonConfig) else (cfg,)
    names = [v.name for v in members]
    who = (
        f"{len(names)}x-{names[0]}" if len(set(names)) == 1 and len(names) > 1 else "+".join(names)
    )
    gaps = cfg.headway if isinstance(cfg, PlatoonConfig) else ()
    if not gaps:
        return who
    if len(set(gaps)) == 1:
        return f"{who}-{gaps[0]:g}m"
    return f"{who}-{'-'.join(f'{g:g}' for g in gaps)}m"
