"""The drive-by data set's declaration: :class:`DrivebyConfig`, its scenarios and cells.

A drive-by data set is a grid of damage scenarios x vehicles x road roughness levels x speeds
on one bridge, each cell run with ``profiles`` road seeds (common random numbers: seed
``seed + j`` is the same road shape, and the same sensor noise, in every cell). A damage
scenario is the undamaged bridge (severity 0) or one zone of reduced flexural rigidity
(docs/model.md §11) of length ``damage_length`` centred at a fraction of span
``damage_span``; the scenarios are the undamaged bridge (when 0 is among the severities) and
every location x non-zero severity. A smooth road without sensor noise is deterministic, so
its cells hold one crossing (seed ``seed``) whatever ``profiles`` says.

The keys are declared once each (:func:`vbi_env.config.declare.param`) and checked by the
generic pass, then by :meth:`DrivebyConfig.validate_cells`, which builds every scenario's
bridge and plans every cell's crossing: a bad value is a
:class:`~vbi_env.errors.ConfigError` naming ``driveby.<key>``, the value and what is allowed,
before anything runs. SI units: m, s, m/s, m^3 (G_d(n0)), Hz.
"""

from __future__ import annotations

import copy
import difflib
import hashlib
import math
import warnings
from collections.abc import Mapping
from dataclasses import dataclass
from functools import lru_cache
from typing import Any

from vbi_env.config import BridgeConfig, RoadConfig
from vbi_env.config.canonical import canonical_json
from vbi_env.config.declare import config_to_dict, declared, keys_of, param, validate_declared
from vbi_env.config.rigid_vehicle import coerce_vehicle
from vbi_env.core import DtWarning, RoadModel, build_bridge, build_model, plan_crossing
from vbi_env.core.response import NOISY_RECORDS
from vbi_env.errors import ConfigError, check_keys, check_real, check_sequence, fail
from vbi_env.presets import VEHICLE_PRESETS
from vbi_env.study.presets import DRIVEBY_PRESETS, DRIVEBY_QUICK_PROFILES, DRIVEBY_VEHICLES
from vbi_env.study.values import check_levels, check_name, check_speeds, unique

__all__ = [
    "DRIVEBY_FORMAT",
    "DRIVEBY_PRESETS",
    "DrivebyCell",
    "DrivebyConfig",
    "Scenario",
    "coerce_driveby",
    "driveby_preset",
    "is_driveby_preset",
]

#: Version of the data set's layout (the chunk files' keys); part of the hash.
DRIVEBY_FORMAT = 1
#: The solver backend of every drive-by crossing: records run on the numpy path only.
DRIVEBY_BACKEND = "numpy"
#: Upper bounds: crossings per cell and in a data set.
MAX_PROFILES = 100_000
MAX_CROSSINGS = 10_000_000


@lru_cache(maxsize=16)
def _span_ranges(cfg: BridgeConfig) -> tuple[tuple[float, float], ...]:
    """(start, end) of each span of a bridge on its deck (m)."""
    return tuple(tuple(map(float, s)) for s in build_bridge(cfg).span_ranges)


def _check_bridge(path: str, value: Any) -> Any:
    """Check a bridge preset name or table without damage zones (the scenarios add them)."""
    if not isinstance(value, str | Mapping):
        fail(path, value, "must be a bridge preset name or a bridge table")
    cfg = BridgeConfig.coerce(copy.deepcopy(value), path)
    if cfg.damage:
        fail(
            f"{path}.damage",
            [config_to_dict(z) for z in cfg.damage],
            "must be empty: the data set's damage scenarios set the damage (damage_span, "
            "damage_locations, damage_length, severities, mass_change)",
        )
    return copy.deepcopy(value) if isinstance(value, str) else copy.deepcopy(dict(value))


def _check_fractions(path: str, value: Any) -> tuple[float, ...]:
    """Distinct fractions of a span in (0, 1)."""
    items = check_sequence(path, value, min_len=1)
    out = tuple(
        check_real(f"{path}[{i}]", v, low=0.0, high=1.0, low_open=True, high_open=True)
        for i, v in enumerate(items)
    )
    unique(path, list(out), "location")
    return out


def _check_severities(path: str, value: Any) -> tuple[float, ...]:
    """Distinct stiffness reductions in [0, 1) (0: the undamaged bridge)."""
    items = check_sequence(path, value, min_len=1)
    out = tuple(
        check_real(f"{path}[{i}]", v, low=0.0, high=1.0, high_open=True)
        for i, v in enumerate(items)
    )
    unique(path, list(out), "severity")
    return out


def vehicle_names() -> list[str]:
    """Every vehicle name a data set accepts: its own (``cart``), then the library's."""
    return [*DRIVEBY_VEHICLES, *VEHICLE_PRESETS]


def _check_vehicles(path: str, value: Any) -> tuple[str, ...]:
    """Distinct vehicle names: the data set's own (``cart``) or the library's presets."""
    if isinstance(value, str):
        value = [value]
    items = check_sequence(path, value, min_len=1)
    names = vehicle_names()
    for i, v in enumerate(items):
        if not isinstance(v, str) or v not in names:
            near = difflib.get_close_matches(str(v), names, n=1, cutoff=0.4)
            hint = f" (did you mean {near[0]!r}?)" if near else ""
            fail(
                f"{path}[{i}]",
                v,
                f"must be a vehicle name{hint}: {', '.join(names)} (a platoon or a table is "
                "not a data set vehicle)",
            )
    unique(path, list(items), "vehicle")
    return tuple(items)


def _check_noise(path: str, value: Any) -> dict[str, float]:
    """``{history: sigma}``: one standard deviation >= 0 per drive-by history."""
    if not isinstance(value, Mapping):
        fail(
            path,
            value,
            f"must be a table {{history: standard deviation}} with histories from "
            f"{', '.join(NOISY_RECORDS)}, or None",
        )
    check_keys(value, NOISY_RECORDS, path)
    out = {}
    for name, sigma in value.items():
        unit = "m/s^2" if name == "vehicle_acceleration" else "m"
        if isinstance(sigma, list | tuple):
            fail(
                f"{path}[{name!r}]",
                sigma,
                "must be one number >= 0 (the data set's vehicles have different numbers of "
                "channels, so one sigma serves every channel)",
            )
        out[str(name)] = check_real(f"{path}[{name!r}]", sigma, low=0.0, unit=unit)
    return out


@dataclass(frozen=True)
class Scenario:
    """One damage scenario: the undamaged bridge or one zone of reduced EI.

    Attributes
    ----------
    index : int
        Position in :attr:`DrivebyConfig.scenarios`.
    severity : float
        Stiffness reduction r of the zone (EI -> (1 - r) EI); 0 for the undamaged bridge.
    fraction : float
        Zone centre as a fraction of the damaged span (nan: undamaged).
    position : float
        Zone centre on the deck (m, from the deck start; nan: undamaged).
    length : float
        Zone length (m; 0: undamaged).
    mass_change : float
        Fractional change of the mass per length in the zone (0: undamaged).
    """

    index: int
    severity: float
    fraction: float
    position: float
    length: float
    mass_change: float

    @property
    def damaged(self) -> bool:
        """The scenario has a damaged zone."""
        return self.severity > 0.0 or self.mass_change != 0.0

    def label(self) -> str:
        """``"undamaged"`` or ``"r=0.3 at 0.5 L"``."""
        if not self.damaged:
            return "undamaged"
        return f"r={self.severity:g} at {self.fraction:g} L"

    def damage(self) -> list[dict[str, float]]:
        """Return the ``bridge.damage`` list of the scenario (docs/model.md §11)."""
        if not self.damaged:
            return []
        return [
            {
                "position": self.position,
                "length": self.length,
                "stiffness_reduction": self.severity,
                "mass_change": self.mass_change,
            }
        ]


@dataclass(frozen=True)
class DrivebyCell:
    """One cell of the grid: a scenario, a vehicle, a road level and a speed, with its seeds."""

    scenario: Scenario
    vehicle: str
    level: int
    gd: float
    speed: float
    seeds: tuple[int, ...]


@dataclass(frozen=True, eq=True)
class DrivebyConfig:
    """A drive-by data set: damage scenarios x vehicles x road levels x speeds on one bridge.

    Immutable; build it with :meth:`from_dict` or :func:`driveby_preset`. Every key is
    declared below (default, unit, allowed values, doc).
    """

    name: str = param(
        "driveby-custom",
        doc="a label (not part of the hash)",
        kind="rule",
        check=check_name,
        allowed="a non-empty string (stripped)",
    )
    description: str = param("", doc="a description (not part of the hash)", kind="text")
    bridge: Any = param(
        "nguyen-tri-phuong",
        doc="the undamaged bridge",
        kind="rule",
        check=_check_bridge,
        allowed="a bridge preset name or table (docs/envs.md) without damage zones",
    )
    damage_span: int = param(1, doc="span (1-based) the damaged zones lie on", kind="int", low=1)
    damage_locations: tuple[float, ...] = param(
        (0.25, 0.5),
        doc="zone centres, as fractions of the damaged span from its left support",
        kind="rule",
        check=_check_fractions,
        allowed="a list of distinct numbers in (0, 1)",
    )
    damage_length: float = param(2.0, doc="zone length", unit="m", low=0.0, low_open=True)
    severities: tuple[float, ...] = param(
        (0.0, 0.1, 0.2, 0.3),
        doc="stiffness reductions r of the zone (EI -> (1 - r) EI); 0 is the undamaged bridge, "
        "one scenario",
        kind="rule",
        check=_check_severities,
        allowed="a list of distinct numbers in [0, 1)",
    )
    mass_change: float = param(0.0, doc="zone mass change", low=-1.0, low_open=True, high=100.0)
    speeds: tuple[float, ...] = param(
        (2.0, 5.0, 10.0),
        doc="constant vehicle speeds",
        unit="m/s",
        kind="rule",
        check=check_speeds,
        allowed="a list of distinct speeds > 0; strings such as '36 km/h' too",
    )
    levels: tuple[float, ...] = param(
        ("smooth", "A", "B"),
        doc="road roughness levels G_d(n0) (0: smooth road)",
        unit="m^3",
        kind="rule",
        check=check_levels,
        allowed="a list of distinct values >= 0, 'smooth' or 'A' ... 'H' (geometric mean)",
    )
    vehicles: tuple[str, ...] = param(
        ("foton-dumper", "cart"),
        doc="vehicles: the data set's light single-axle 'cart' or a library preset",
        kind="rule",
        check=_check_vehicles,
        allowed="a list of distinct names: 'cart' or a vehicle preset (docs/vehicles.md)",
    )
    profiles: int = param(
        20,
        doc="road seeds per cell (seed + j, the same in every cell; one on a smooth road "
        "without noise)",
        kind="int",
        low=1,
        high=MAX_PROFILES,
    )
    seed: int = param(0, doc="seed of the first road profile", kind="int", low=0)
    record_interval: int = param(10, doc="record every k-th step (1/(k dt) Hz)", kind="int", low=1)
    dt: float = param(1e-3, doc="integrator time step", unit="s", low=0.0, low_open=True)
    approach_length: float = param(0.0, doc="road before the deck", unit="m", low=0.0)
    sensor_noise: dict[str, float] | None = param(
        None,
        doc="Gaussian sensor noise added to the records: {history: sigma} (m/s^2 for "
        "vehicle_acceleration, rad/s^2 on a pitch DOF; m for contact_deflection, "
        "road_elevation)",
        kind="rule",
        check=_check_noise,
        optional=True,
        allowed="a table of 'vehicle_acceleration', 'contact_deflection', 'road_elevation' to a "
        "number >= 0, or None",
    )
    noise_seed: int = param(0, doc="seed of the sensor noise", kind="int", low=0)
    frequencies: int = param(6, doc="FE frequencies stored", kind="int", low=1, high=100)
    chunk_size: int | None = param(
        None,
        doc="crossings per chunk file, the unit of work of resume and Dask (None: up to 100 "
        "seeds of a cell)",
        kind="int",
        low=1,
        optional=True,
    )

    __hash__ = None  # type: ignore[assignment]  (bridge may be a dict)

    # ------------------------------------------------------------------ construction
    @classmethod
    def from_dict(cls, data: Mapping[str, Any], path: str = "driveby") -> DrivebyConfig:
        """Build from a table of keys (a ``preset`` and keys over it too) and validate.

        Parameters
        ----------
        data : Mapping
            :class:`DrivebyConfig` keys, plain values; ``preset`` names a preset of
            :data:`~vbi_env.study.presets.DRIVEBY_PRESETS` to start from.
        path : str
            Name of the source, for the messages.

        Returns
        -------
        DrivebyConfig
            The validated data set, its cells checked (:meth:`validate_cells`).

        Raises
        ------
        ConfigError
            If a key is unknown or a value is not allowed.
        """
        if not isinstance(data, Mapping):
            fail(path, data, "expected a table of drive-by keys")
        check_keys(data, ("preset", *keys_of(cls)), path)
        merged = dict(data)
        if "preset" in merged:
            merged = {**_preset_data(merged.pop("preset"), f"{path}.preset"), **merged}
        cfg = cls(**validate_declared(cls, merged, path))
        cfg.validate_cells(path)
        return cfg

    def to_dict(self) -> dict[str, Any]:
        """Every key with its plain value (:meth:`from_dict` round-trips it)."""
        out: dict[str, Any] = {}
        for d in declared(type(self)):
            value = getattr(self, d.name)
            out[d.key] = list(value) if isinstance(value, tuple) else copy.deepcopy(value)
        return out

    def replace(self, **changes: Any) -> DrivebyConfig:
        """Return a validated copy with ``changes`` (keys, plain values)."""
        check_keys(changes, keys_of(type(self)), "driveby")
        return type(self).from_dict({**self.to_dict(), **changes})

    def quick(self) -> DrivebyConfig:
        """Return the quick version: a preset's ``-quick`` twin, else at most 2 seeds a cell."""
        if self.name.endswith("-quick"):
            return self.replace(profiles=min(self.profiles, DRIVEBY_QUICK_PROFILES))
        if f"{self.name}-quick" in DRIVEBY_PRESETS and self.name in DRIVEBY_PRESETS:
            return driveby_preset(f"{self.name}-quick")
        return self.replace(
            name=f"{self.name}-quick",
            profiles=min(self.profiles, DRIVEBY_QUICK_PROFILES),
            description=f"{self.description} (quick: {DRIVEBY_QUICK_PROFILES} seeds a cell)",
        )

    # ------------------------------------------------------------------ the grid
    @property
    def noisy(self) -> bool:
        """Some record gets sensor noise (sigma > 0)."""
        return bool(self.sensor_noise) and any(s > 0 for s in self.sensor_noise.values())

    def bridge_config(self) -> BridgeConfig:
        """Return the undamaged bridge's config."""
        return BridgeConfig.coerce(copy.deepcopy(self.bridge))

    def span_range(self) -> tuple[float, float]:
        """(start, end) of the damaged span on the deck (m)."""
        spans = _span_ranges(self.bridge_config())
        if self.damage_span > len(spans):
            fail(
                "driveby.damage_span",
                self.damage_span,
                f"must be a span of the bridge, 1 ... {len(spans)}",
            )
        return spans[self.damage_span - 1]

    @property
    def scenarios(self) -> list[Scenario]:
        """The undamaged bridge (if 0 is a severity), then each location x damaged severity."""
        a, b = self.span_range()
        out: list[Scenario] = []
        if 0.0 in self.severities:
            out.append(Scenario(0, 0.0, math.nan, math.nan, 0.0, 0.0))
        for frac in self.damage_locations:
            for r in self.severities:
                if r > 0.0:
                    x = a + frac * (b - a)
                    out.append(Scenario(len(out), r, frac, x, self.damage_length, self.mass_change))
        return out

    def scenario_bridge(self, scenario: Scenario) -> dict[str, Any]:
        """Return the bridge table of a scenario: the bridge with the scenario's zone."""
        base = self.bridge
        table = {"preset": base} if isinstance(base, str) else copy.deepcopy(dict(base))
        damage = scenario.damage()
        if damage:
            table["damage"] = damage
        return table

    def vehicle_table(self, name: str) -> Any:
        """Return ``simulate``'s ``vehicle`` of a vehicle name (a preset name or a table)."""
        return copy.deepcopy(DRIVEBY_VEHICLES[name]) if name in DRIVEBY_VEHICLES else name

    def cell_seeds(self, gd: float) -> tuple[int, ...]:
        """Road seeds of a cell of level ``gd``: one on a smooth road without noise."""
        if gd == 0.0 and not self.noisy:
            return (self.seed,)
        return tuple(range(self.seed, self.seed + self.profiles))

    @property
    def cells(self) -> list[DrivebyCell]:
        """Every cell, scenarios outer, then vehicles, levels and speeds."""
        return [
            DrivebyCell(s, v, i, gd, speed, self.cell_seeds(gd))
            for s in self.scenarios
            for v in self.vehicles
            for i, gd in enumerate(self.levels)
            for speed in self.speeds
        ]

    @property
    def n_crossings(self) -> int:
        """Crossings of the whole data set."""
        return sum(len(c.seeds) for c in self.cells)

    @property
    def sampling_rate(self) -> float:
        """Sampling rate of the records, 1 / (record_interval dt) (Hz)."""
        return 1.0 / (self.record_interval * self.dt)

    def solver(self) -> dict[str, Any]:
        """Return the solver keys of every crossing."""
        return {"dt": self.dt, "backend": DRIVEBY_BACKEND}

    # ------------------------------------------------------------------ identity
    def fingerprint(self) -> dict[str, Any]:
        """Return what the data depend on: the keys but name and description, the configs."""
        keys = self.to_dict()
        for key in ("name", "description"):
            keys.pop(key)
        return {
            "format": DRIVEBY_FORMAT,
            "driveby": keys,
            "bridge": config_to_dict(self.bridge_config()),
            "vehicles": {
                v: config_to_dict(coerce_vehicle(self.vehicle_table(v))) for v in self.vehicles
            },
        }

    @property
    def hash(self) -> str:
        """SHA-256 (hex, 16 chars) of :meth:`fingerprint`: equal hashes, equal data."""
        return hashlib.sha256(
            canonical_json(self.fingerprint(), non_finite="literal").encode()
        ).hexdigest()[:16]

    def validate_cells(self, path: str = "driveby") -> None:
        """Build every scenario's bridge and plan every cell, refusing what would not run.

        Raises
        ------
        ConfigError
            A zone outside its span or refused by the mesh (docs/model.md §11), a time step
            or record interval the model refuses, a crossing too long to plan, or a data set
            too large.
        """
        n = self.n_crossings
        if n > MAX_CROSSINGS:
            fail(
                f"{path}.profiles",
                self.profiles,
                f"the data set would run {n:,} crossings (at most {MAX_CROSSINGS:,})",
            )
        a, b = self.span_range()
        half = self.damage_length / 2.0
        for i, frac in enumerate(self.damage_locations):
            x = a + frac * (b - a)
            if x - half <= a or x + half >= b:
                fail(
                    f"{path}.damage_locations[{i}]",
                    frac,
                    f"the {self.damage_length:g} m zone centred at {x:g} m must lie inside span "
                    f"{self.damage_span} ({a:g} ... {b:g} m)",
                )
        batch = min(self.profiles, self.chunk_size or 100)
        for s in self.scenarios:
            for v in self.vehicles:
                where = f"{path} (scenario {s.label()}, vehicle {v!r})"
                try:
                    model = build_model(
                        self.scenario_bridge(s), self.vehicle_table(v), self.solver()
                    )
                    for gd in self.levels:
                        for speed in self.speeds:
                            with warnings.catch_warnings():
                                warnings.simplefilter("ignore", DtWarning)
                                plan_crossing(
                                    model,
                                    RoadModel(RoadConfig.coerce({"gd": gd})),
                                    speed=speed,
                                    approach_length=self.approach_length,
                                    batch=batch,
                                    path=path,
                                )
                except ConfigError as err:
                    raise ConfigError(f"{where}: {err}") from None
                if self.frequencies > model.bridge.n_modes:
                    fail(
                        f"{path}.frequencies",
                        self.frequencies,
                        f"must be at most the bridge's {model.bridge.n_modes} modes",
                    )

    def describe(self) -> str:
        """One line: name and grid size."""
        return (
            f"{self.name}: {len(self.scenarios)} scenario(s) x {len(self.vehicles)} vehicle(s) "
            f"x {len(self.levels)} level(s) x {len(self.speeds)} speed(s) = "
            f"{self.n_crossings} crossings, records at {self.sampling_rate:g} Hz"
        )


# ---------------------------------------------------------------------------------------------
# presets
# ---------------------------------------------------------------------------------------------


def _preset_data(name: Any, path: str) -> dict[str, Any]:
    if not isinstance(name, str) or name not in DRIVEBY_PRESETS:
        near = difflib.get_close_matches(str(name), list(DRIVEBY_PRESETS), n=1, cutoff=0.4)
        hint = f" (did you mean {near[0]!r}?)" if near else ""
        fail(
            path,
            name,
            f"unknown drive-by preset{hint}; valid presets: {', '.join(DRIVEBY_PRESETS)}",
        )
    return copy.deepcopy(DRIVEBY_PRESETS[name])


def is_driveby_preset(name: Any) -> bool:
    """Tell whether ``name`` is a drive-by preset (``driveby``, ``driveby-quick``, ...)."""
    return isinstance(name, str) and name in DRIVEBY_PRESETS


def driveby_preset(name: str) -> DrivebyConfig:
    """Return the :class:`DrivebyConfig` of a drive-by preset.

    Parameters
    ----------
    name : str
        A key of :data:`~vbi_env.study.presets.DRIVEBY_PRESETS` (``"driveby"``,
        ``"driveby-quick"``, ``"driveby-span"``, ``"driveby-span-quick"``).

    Returns
    -------
    DrivebyConfig
        The validated data set.

    Raises
    ------
    ConfigError
        If ``name`` is not a drive-by preset.
    """
    return DrivebyConfig.from_dict({"preset": name}, path=f"preset {name!r}")


def coerce_driveby(config: Any) -> DrivebyConfig:
    """Return a DrivebyConfig from itself, a preset name or a table of keys."""
    if isinstance(config, DrivebyConfig):
        return config
    if config is None:
        return driveby_preset("driveby")
    if isinstance(config, str):
        return driveby_preset(config)
    if isinstance(config, Mapping):
        return DrivebyConfig.from_dict(config)
    fail("config", config, "must be a DrivebyConfig, a drive-by preset name or a table of keys")
    raise AssertionError  # pragma: no cover
