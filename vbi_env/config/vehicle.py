"""Vehicle configuration: independent two-mass axles, engine excitation (docs/model.md §2).

Each key is declared once (:func:`~vbi_env.config.declare.param`); ``coerce`` runs the checks
of the declarations and then the cross-field rules written out below.

Rigid-body vehicles (docs/model.md §6) add their tables here: a ``BodyConfig`` (``mass``,
``pitch_inertia``, ``cg_position``, ``cg_height``) and an ``ActuatorConfig``
(``drive_time_constant``, ``brake_time_constant``, ``max_jerk``), each a frozen dataclass of
:func:`~vbi_env.config.declare.param` fields built by
:func:`~vbi_env.config.declare.coerce_declared` (as
:class:`~vbi_env.config.bridge.LinkSlabConfig`), and one field for each in
:class:`VehicleConfig` (``body: BodyConfig | None = param(None, check=..., ...)``), with the
rules that tie them to the axles (e.g. no ``body_mass`` on an axle of a rigid-body vehicle) in
:meth:`VehicleConfig.coerce`.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

from vbi_env import presets
from vbi_env.config.declare import (
    check_declared,
    generic,
    getter,
    keys_of,
    param,
    param_of,
    per_item,
    validate_declared,
)
from vbi_env.config.ranges import MAX_AXLES, RANGES
from vbi_env.errors import check_keys, check_sequence, fail

__all__ = [
    "AxleConfig",
    "EngineConfig",
    "VehicleConfig",
    "coerce_axles",
    "is_rigid",
    "shown_vehicle",
]


@dataclass(frozen=True)
class AxleConfig:
    """One axle: a body (sprung) mass on a suspension over an axle (unsprung) mass on a tyre.

    An axle with ``axle_mass = 0`` and ``tyre_stiffness = None`` is a sprung mass whose
    suspension bears directly on the deck.
    """

    body_mass: float = param(
        doc="body (sprung) mass carried by the axle", within=RANGES["body_mass"]
    )
    axle_mass: float = param(
        0.0,
        doc="axle (unsprung) mass (0 with tyre_stiffness None: a sprung mass)",
        within=RANGES["axle_mass"],
        dataclass_default=False,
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
    tyre_stiffness: float | None = param(
        None,
        doc="tyre stiffness (None: no tyre, a sprung mass on the deck)",
        within=RANGES["spring_stiffness"],
        optional=True,
        dataclass_default=False,
    )
    tyre_damping: float | None = param(
        None,
        doc="tyre damping coefficient (None with no tyre)",
        within=RANGES["spring_damping"],
        optional=True,
        dataclass_default=False,
    )

    @property
    def degenerate(self) -> bool:
        """True for a sprung mass bearing directly on the deck (no axle mass, no tyre)."""
        return self.tyre_stiffness is None

    @classmethod
    def coerce(cls, data: Any, path: str) -> AxleConfig:
        """Build from a dict or self; rules: a tyre needs an axle mass and vice versa."""
        if isinstance(data, cls):
            return data
        check_keys(data, keys_of(cls), path)
        for key in ("body_mass", "suspension_stiffness"):
            if key not in data:
                fail(path, dict(data), f"missing key {key!r}")
        get = getter(cls, data, path)
        body, axle = get("body_mass"), get("axle_mass")
        ks, cs = get("suspension_stiffness"), get("suspension_damping")
        kt = data.get("tyre_stiffness")
        ct = data.get("tyre_damping")
        if kt is None:
            if axle != 0.0:
                fail(
                    f"{path}.tyre_stiffness",
                    kt,
                    "a tyre stiffness (N/m) is required when axle_mass > 0; "
                    "use axle_mass 0 with tyre_stiffness null for a sprung mass",
                )
            if ct not in (None, 0, 0.0):
                fail(f"{path}.tyre_damping", ct, "must be null when tyre_stiffness is null")
            return cls(body, 0.0, ks, cs, None, None)
        kt = get("tyre_stiffness")
        if axle == 0.0:
            fail(
                f"{path}.axle_mass",
                axle,
                "must be > 0 when a tyre is given (or set tyre_stiffness null for a sprung mass)",
            )
        ct = check_declared(cls, "tyre_damping", 0.0 if ct is None else ct, path)
        return cls(body, axle, ks, cs, kt, ct)


@dataclass(frozen=True)
class EngineConfig:
    """Engine excitation G_i sin(2 pi f t + phase_i) on each body mass (paper Eq. 1)."""

    amplitude: tuple[float, ...] = param(
        0.0,
        doc="force amplitude G_i on each body mass",
        within=RANGES["engine_amplitude"],
        kind="rule",
        allowed="a number in {range}, or one per axle",
        factory=tuple,
    )
    frequency: float = param(
        0.0,
        doc="excitation frequency (> 0 when an amplitude is non-zero)",
        within=RANGES["engine_frequency"],
    )
    phase: tuple[float, ...] = param(
        0.0,
        doc="phase of each axle's excitation",
        unit="rad",
        kind="rule",
        allowed="a real number, or one per axle",
        factory=tuple,
    )

    @classmethod
    def coerce(cls, data: Any, n_axles: int, path: str = "vehicle.engine") -> EngineConfig:
        """Build from a dict (``None``: no excitation) or self, for ``n_axles`` axles."""
        if isinstance(data, cls):
            return data
        if data is None:
            return cls(amplitude=(0.0,) * n_axles, frequency=0.0, phase=(0.0,) * n_axles)
        check_keys(data, keys_of(cls), path)
        amplitude, phase = param_of(cls, "amplitude"), param_of(cls, "phase")
        amp = per_item(
            f"{path}.amplitude",
            data.get("amplitude", amplitude.default),
            n_axles,
            amplitude.check_number,
        )
        values = validate_declared(cls, data, path, names=generic(cls))
        freq = values["frequency"]
        phase = per_item(
            f"{path}.phase", data.get("phase", phase.default), n_axles, phase.check_number
        )
        if any(a > 0 for a in amp) and freq == 0.0:
            fail(f"{path}.frequency", freq, "must be > 0 Hz when an amplitude is non-zero")
        return cls(**values, amplitude=amp, phase=phase)


def coerce_axles(
    cls: type, axle_class: type, data: Any, path: str, *, min_axles: int
) -> tuple[tuple[Any, ...], tuple[float, ...]]:
    """Check a vehicle table's ``axles`` and ``axle_spacing`` (either kind of vehicle).

    Parameters
    ----------
    cls : type
        The vehicle config class (its ``axle_spacing`` declaration checks each distance).
    axle_class : type
        The axle config class (its ``coerce`` checks each axle table).
    data : Mapping
        The vehicle table.
    path : str
        Where the table comes from, for the messages.
    min_axles : int
        Fewest axles allowed.

    Returns
    -------
    tuple
        The axle configs and the n - 1 axle spacings (m, front to rear).

    Raises
    ------
    ConfigError
        Too few or too many axles, a bad axle, or a spacing list of the wrong length or with
        a bad distance.
    """
    axle_list = check_sequence(f"{path}.axles", data["axles"], min_len=min_axles)
    if len(axle_list) > MAX_AXLES:
        fail(f"{path}.axles", f"[{len(axle_list)} axles]", f"at most {MAX_AXLES} axles")
    axles = tuple(axle_class.coerce(a, f"{path}.axles[{i}]") for i, a in enumerate(axle_list))
    n = len(axles)
    spacing_raw = data.get("axle_spacing", ())
    spacing_list = check_sequence(f"{path}.axle_spacing", spacing_raw)
    if len(spacing_list) != n - 1:
        fail(
            f"{path}.axle_spacing",
            spacing_raw,
            f"must be a list of {n - 1} distance(s) (m) for {n} axle(s)",
        )
    spacing_param = param_of(cls, "axle_spacing")
    spacing = tuple(
        spacing_param.check_number(f"{path}.axle_spacing[{i}]", v)
        for i, v in enumerate(spacing_list)
    )
    return axles, spacing


@dataclass(frozen=True)
class VehicleConfig:
    """An n-axle vehicle of independent two-mass axles (paper Fig. 2, Eqs. 1-2)."""

    name: str = param("custom", doc="a label", kind="text")
    axles: tuple[AxleConfig, ...] = param(
        (),
        doc="the axles, front to rear",
        kind="rule",
        allowed=f"a list of 1 to {MAX_AXLES} axle tables",
    )
    axle_spacing: tuple[float, ...] = param(
        (),
        doc="distances between consecutive axles, front to rear",
        within=RANGES["axle_spacing"],
        kind="rule",
        allowed="a list of n_axles - 1 distances in {range}",
    )
    engine: EngineConfig = param(
        None,
        doc="engine excitation on the body masses (None: none)",
        kind="rule",
        allowed="a table of engine keys, or None",
        factory=EngineConfig,
    )
    cg_height: float = param(
        1.5,
        doc="centre-of-gravity height, for the quasi-static load transfer (docs/model.md §2)",
        within=RANGES["cg_height"],
    )

    @property
    def n_axles(self) -> int:
        """Number of axles."""
        return len(self.axles)

    @classmethod
    def coerce(cls, data: Any, path: str = "vehicle") -> VehicleConfig:
        """Build from a preset name, a dict (merged over a preset if it has ``preset``) or self."""
        if isinstance(data, cls):
            return data
        data = presets.resolve(data, presets.vehicle_preset, presets.DEFAULT_VEHICLE, path)
        check_keys(data, [*keys_of(cls), "preset"], path)  # "preset": merged away, but accepted
        if "axles" not in data:
            fail(path, dict(data), "missing key 'axles' (list of axle dicts)")
        values = validate_declared(cls, data, path, names=generic(cls))
        axles, spacing = coerce_axles(cls, AxleConfig, data, path, min_axles=1)
        n = len(axles)
        return cls(
            **values,
            axles=axles,
            axle_spacing=spacing,
            engine=EngineConfig.coerce(data.get("engine"), n, f"{path}.engine"),
        )


def is_rigid(data: Any, path: str = "vehicle") -> bool:
    """Tell whether a vehicle setting (config, preset name, dict) is a rigid-body vehicle.

    It is one when it is a table with a ``body`` key, or a preset whose table has one, or a
    rigid-body vehicle config (:class:`~vbi_env.config.rigid_vehicle.RigidVehicleConfig`,
    which has a ``body``).
    """
    if getattr(data, "body", None) is not None and not hasattr(data, "get"):
        return True
    if isinstance(data, str):
        data = presets.vehicle_preset(data, path)
    if hasattr(data, "get") and "preset" in data and "body" not in data:
        data = presets.vehicle_preset(data["preset"], f"{path}.preset")
    return hasattr(data, "get") and "body" in data


def shown_vehicle(data: Any) -> Any:
    """Name a refused vehicle setting as given, for a message.

    A preset name (or None) as is; a dict or a config by its kind and its ``name`` (or a dict's
    ``preset``), e.g. ``"[a config dict named 'two-axle-truck']"``.
    """
    if data is None or isinstance(data, str):
        return data
    if isinstance(data, Mapping):
        kind = "platoon dict" if "vehicles" in data else "config dict"
        if "name" in data:
            return f"[a {kind} named {data['name']!r}]"
        if "preset" in data:
            return f"[a {kind} of preset {data['preset']!r}]"
        return f"[a {kind}]"
    return f"[a {type(data).__name__} named {getattr(data, 'name', '?')!r}]"
