"""Configuration objects and the one validation layer of vbi_env.

Every user-facing configuration (bridge, vehicle, road, solver, scenario) is a frozen dataclass
built with ``from_dict``/``coerce``. Validation happens here, at construction, before any
computation: a bad value raises :class:`ConfigError` (a ``ValueError``) whose message names the
field, the value and what is allowed; an unknown key is rejected with the nearest valid key.

All quantities are SI: metres, kilograms, seconds, newtons, pascals, radians, hertz.
"""

from __future__ import annotations

import difflib
import itertools
import math
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import asdict, dataclass, field, fields, is_dataclass
from typing import Any

import numpy as np

__all__ = [
    "ROAD_CLASSES",
    "AxleConfig",
    "BridgeConfig",
    "ConfigError",
    "DampingConfig",
    "EngineConfig",
    "LinkSlabConfig",
    "RoadConfig",
    "ScenarioConfig",
    "SegmentConfig",
    "SolverConfig",
    "SupportConfig",
    "VehicleConfig",
    "config_to_dict",
]

#: ISO 8608 classes: geometric-mean G_d(n0) in m^3 at n0 = 0.1 cycle/m; limits are x1/2 and x2.
ROAD_CLASSES: dict[str, float] = {letter: 16e-6 * 4**i for i, letter in enumerate("ABCDEFGH")}


class ConfigError(ValueError):
    """Invalid configuration: the message names the field, the value and what is allowed."""


#: Accepted range ``(low, high, unit)`` of each physical input (SI, both ends included). Wide
#: enough for any real bridge or vehicle and for laboratory models; narrow enough that no
#: matrix can overflow or lose all precision (docs/robustness.md).
RANGES: dict[str, tuple[float, float, str]] = {
    "length": (1e-3, 5e3, "m"),  # spans, segments, link slab
    "element_length": (1e-3, 5e3, "m"),
    "youngs_modulus": (1e5, 1e13, "Pa"),
    "density": (1.0, 1e5, "kg/m^3"),
    "area": (1e-8, 1e3, "m^2"),
    "second_moment": (1e-16, 1e4, "m^4"),
    "height": (1e-3, 100.0, "m"),
    "vertical_stiffness": (1.0, 1e16, "N/m"),  # or inf: a rigid pin
    "rotational_stiffness": (0.0, 1e16, "N m/rad"),  # or inf: a clamp
    "mass_coeff": (0.0, 1e4, "1/s"),
    "stiffness_coeff": (0.0, 10.0, "s"),
    "body_mass": (1e-3, 1e7, "kg"),
    "axle_mass": (0.0, 1e7, "kg"),
    "spring_stiffness": (1.0, 1e12, "N/m"),  # suspension, tyre
    "spring_damping": (0.0, 1e9, "N s/m"),
    "axle_spacing": (1e-3, 100.0, "m"),
    "cg_height": (0.0, 20.0, "m"),
    "engine_amplitude": (0.0, 1e8, "N"),
    "engine_frequency": (0.0, 1e4, "Hz"),
    "gd": (0.0, 1.0, "m^3"),
    "band": (1e-4, 20.0, "cycle/m"),  # x 2 pi in rad/m for the paper-angular convention
    "patch_length": (0.0, 10.0, "m"),
    "dt": (1e-7, 1.0, "s"),
    "approach_length": (0.0, 1e4, "m"),
    "tail_time": (0.0, 1e4, "s"),
}

#: Largest FE mesh (elements): the dense eigen-analysis takes 10-30 s at this size.
MAX_ELEMENTS = 1000
#: Most axles of a vehicle.
MAX_AXLES = 100
#: Most retained modes (the FE model has 2 x (elements + 1) DOFs at most).
MAX_MODES = 2 * (MAX_ELEMENTS + 1)


# --------------------------------------------------------------------------------------------
# primitive checks
# --------------------------------------------------------------------------------------------


def fail(path: str, value: Any, allowed: str) -> None:
    """Raise a :class:`ConfigError` in the package's standard wording."""
    raise ConfigError(f"{path} = {value!r} is not allowed: {allowed}")


def check_keys(data: Mapping[str, Any], allowed: Iterable[str], path: str) -> None:
    """Reject unknown keys, suggesting the nearest valid one."""
    if not isinstance(data, Mapping):
        fail(path, data, "expected a mapping (dict) of settings")
    allowed = list(allowed)
    for key in data:
        if key not in allowed:
            near = difflib.get_close_matches(str(key), allowed, n=1, cutoff=0.5)
            hint = f"; did you mean {near[0]!r}?" if near else ""
            raise ConfigError(
                f"unknown key {key!r} in {path}{hint} Valid keys: {', '.join(sorted(allowed))}"
            )


def _same_choice(value: Any, choice: Any) -> bool:
    """``value == choice`` without surprises: no bool for a number, no array truth values."""
    if isinstance(value, bool | np.bool_) != isinstance(choice, bool):
        return False
    if isinstance(value, str) != isinstance(choice, str):
        return False
    if not isinstance(value, str | int | float | np.generic) or isinstance(value, complex):
        return value is choice
    try:
        return bool(value == choice)
    except (TypeError, ValueError):  # pragma: no cover
        return False


def check_choice(path: str, value: Any, choices: Sequence[Any]) -> Any:
    """Value must be one of ``choices``; returns the matching choice itself."""
    for choice in choices:
        if _same_choice(value, choice):
            return choice
    near = (
        difflib.get_close_matches(str(value), [str(c) for c in choices], n=1, cutoff=0.5)
        if isinstance(value, str)
        else []
    )
    hint = f" (did you mean {near[0]!r}?)" if near else ""
    fail(path, value, f"must be one of {', '.join(repr(c) for c in choices)}{hint}")


def check_real(
    path: str,
    value: Any,
    *,
    low: float | None = None,
    high: float | None = None,
    low_open: bool = False,
    high_open: bool = False,
    allow_inf: bool = False,
    unit: str = "",
) -> float:
    """A real number in a range; booleans and non-finite values are rejected."""
    unit_txt = f" ({unit})" if unit else ""
    numpy_real = isinstance(value, np.integer | np.floating)
    python_real = isinstance(value, int | float) and not isinstance(value, bool | complex)
    if not (numpy_real or python_real):
        fail(path, value, f"must be a real number{unit_txt}")
    try:
        value = float(value)
    except OverflowError:  # an int beyond the float range
        fail(path, value, f"must be a finite real number{unit_txt}")
    if math.isnan(value) or (math.isinf(value) and not allow_inf):
        fail(path, value, f"must be a finite real number{unit_txt}")
    rng = []
    if low is not None:
        rng.append(f"{'>' if low_open else '>='} {low:g}")
        if value < low or (low_open and value == low):
            fail(path, value, f"must be {' and '.join(rng)}{unit_txt}")
    if high is not None:
        rng.append(f"{'<' if high_open else '<='} {high:g}")
        if value > high or (high_open and value == high):
            fail(path, value, f"must be {' and '.join(rng)}{unit_txt}")
    return value


def check_quantity(path: str, value: Any, name: str, *, allow_inf: bool = False) -> float:
    """A real number within ``RANGES[name]`` (``inf`` too when ``allow_inf``)."""
    low, high, unit = RANGES[name]
    value = check_real(path, value, low=low, allow_inf=allow_inf, unit=unit)
    if math.isinf(value):
        return value
    if value > high:
        fail(
            path,
            value,
            f"must be >= {low:g} and <= {high:g}"
            + (" (or inf)" if allow_inf else "")
            + f" ({unit})",
        )
    return value


def check_positive(path: str, value: Any, unit: str = "", allow_inf: bool = False) -> float:
    return check_real(path, value, low=0.0, low_open=True, unit=unit, allow_inf=allow_inf)


def check_nonnegative(path: str, value: Any, unit: str = "", allow_inf: bool = False) -> float:
    return check_real(path, value, low=0.0, unit=unit, allow_inf=allow_inf)


def check_int(path: str, value: Any, *, low: int | None = None, high: int | None = None) -> int:
    if isinstance(value, bool):
        fail(path, value, "must be an integer")
    if isinstance(value, np.integer):
        value = int(value)
    if isinstance(value, float | np.floating) and float(value).is_integer():
        value = int(value)
    if not isinstance(value, int):
        fail(path, value, "must be an integer")
    if low is not None and value < low:
        fail(path, value, f"must be an integer >= {low}")
    if high is not None and value > high:
        fail(path, value, f"must be an integer <= {high}")
    return value


def check_sequence(path: str, value: Any, *, min_len: int = 0) -> list[Any]:
    """A list (any finite iterable but a string, bytes, mapping, set or 0-d array)."""
    if (
        isinstance(value, str | bytes | Mapping | set | frozenset)
        or not isinstance(value, Iterable)
        or (isinstance(value, np.ndarray) and value.ndim == 0)
    ):
        fail(path, value, "must be a list")
    try:
        items = list(value)
    except TypeError:  # pragma: no cover
        fail(path, value, "must be a list")
    if len(items) < min_len:
        fail(path, value, f"must be a list with at least {min_len} item(s)")
    return items


def _per_item(path: str, value: Any, n: int, check, **kw) -> tuple[float, ...]:
    """A scalar broadcast to ``n`` items, or a list of exactly ``n`` items."""
    if isinstance(value, str | bytes | Mapping) or not isinstance(value, Iterable):
        return tuple(check(path, value, **kw) for _ in range(n))
    if isinstance(value, np.ndarray) and value.ndim == 0:
        return tuple(check(path, value[()], **kw) for _ in range(n))
    items = list(value)
    if len(items) != n:
        fail(path, value, f"must be a number or a list of {n} numbers (one per span)")
    return tuple(check(f"{path}[{i}]", v, **kw) for i, v in enumerate(items))


def _or0(value: Any) -> Any:
    """``None`` (not given) reads as 0."""
    return 0.0 if value is None else value


def _as_tuple(value: Any) -> tuple | None:
    """A list/tuple as a tuple (anything else: None), for comparisons without array surprises."""
    return tuple(value) if isinstance(value, list | tuple) else None


def config_to_dict(obj: Any) -> Any:
    """A plain (TOML/JSON-friendly) representation of a config object."""
    if is_dataclass(obj):
        out = {}
        for f in fields(obj):
            key = f.metadata.get("key", f.name)
            out[key] = config_to_dict(getattr(obj, f.name))
        return out
    if isinstance(obj, tuple | list):
        return [config_to_dict(v) for v in obj]
    return obj


def _known_keys(cls) -> list[str]:
    return [f.metadata.get("key", f.name) for f in fields(cls)]


# --------------------------------------------------------------------------------------------
# bridge
# --------------------------------------------------------------------------------------------


def _given(value: Any) -> bool:
    """A setting is given: not None and not an empty list/tuple (arrays never compared)."""
    if value is None:
        return False
    if isinstance(value, list | tuple):
        return len(value) > 0
    return True


def _deck_position(path: str, value: Any) -> float:
    """A position on the deck (m, >= 0); rounding noise below 0 (> -1e-9 m) reads as 0."""
    x = check_real(path, value, unit="m")
    return 0.0 if -1e-9 < x < 0.0 else check_nonnegative(path, x, "m")


def _check_mesh_size(path: str, element_length: float, lengths: list[float], breaks: int) -> None:
    """The mesh (about sum(length / element_length) elements) must stay within MAX_ELEMENTS."""
    n = sum(math.ceil(length / element_length - 1e-9) for length in lengths) + 2 * breaks
    if n > MAX_ELEMENTS:
        fail(
            f"{path}.element_length",
            element_length,
            f"gives a mesh of about {n} elements over {sum(lengths):g} m; at most {MAX_ELEMENTS} "
            "are allowed (the dense eigen-analysis grows as the cube): use longer elements",
        )


@dataclass(frozen=True)
class DampingConfig:
    """Rayleigh damping C = mass_coeff*M + stiffness_coeff*K.

    Either ``ratio`` (fraction of critical, in [0, 1)) matched on two ``modes`` (1-based), or
    ``mass_coeff`` (1/s) and ``stiffness_coeff`` (s) given directly (the paper's literal
    beta, theta reading), or ``ratio = 0`` for no damping.
    """

    ratio: float | None = 0.027
    modes: tuple[int, int] = (1, 2)
    mass_coeff: float | None = None
    stiffness_coeff: float | None = None

    @classmethod
    def coerce(cls, data: Any, path: str = "bridge.damping") -> DampingConfig:
        if isinstance(data, cls):
            return data
        if data is None:
            return cls(ratio=0.0)
        check_keys(data, ["ratio", "modes", "mass_coeff", "stiffness_coeff"], path)
        has_ratio = data.get("ratio") is not None
        has_coeff = data.get("mass_coeff") is not None or data.get("stiffness_coeff") is not None
        if has_ratio and has_coeff:
            fail(
                path, dict(data), "give either 'ratio' (with 'modes') or the coefficients, not both"
            )
        if not has_ratio and not has_coeff:
            fail(path, dict(data), "give 'ratio' (with 'modes'), or 'mass_coeff'/'stiffness_coeff'")
        if has_coeff:
            modes = data.get("modes")
            # the default (1, 2) is what config_to_dict writes back: harmless
            if modes is not None and _as_tuple(modes) != (1, 2):
                fail(f"{path}.modes", modes, "only used together with 'ratio'")
            a = check_quantity(f"{path}.mass_coeff", _or0(data.get("mass_coeff")), "mass_coeff")
            b = check_quantity(
                f"{path}.stiffness_coeff", _or0(data.get("stiffness_coeff")), "stiffness_coeff"
            )
            return cls(ratio=None, modes=(1, 2), mass_coeff=a, stiffness_coeff=b)
        ratio = check_real(f"{path}.ratio", data["ratio"], low=0.0, high=1.0, high_open=True)
        modes = check_sequence(f"{path}.modes", data.get("modes", (1, 2)), min_len=2)
        if len(modes) != 2:
            fail(f"{path}.modes", data.get("modes"), "must be a list of two mode numbers")
        m1 = check_int(f"{path}.modes[0]", modes[0], low=1)
        m2 = check_int(f"{path}.modes[1]", modes[1], low=1)
        if m1 == m2:
            fail(f"{path}.modes", modes, "must name two different modes")
        return cls(ratio=ratio, modes=(m1, m2))


@dataclass(frozen=True)
class LinkSlabConfig:
    """A flexible link slab joining consecutive spans (paper Table 2, MODEL.md Sec. 1).

    ``supports``: ``"span-ends"`` pins each span at both of its own ends (the link slab hangs
    between two support lines); ``"centre"`` puts a single pin under the link-slab centre.
    ``youngs_modulus``/``density`` default to the spans' values.
    """

    length: float = 1.4
    area: float = 0.15
    second_moment: float = 0.28e-3
    height: float = 0.15
    youngs_modulus: float | None = None
    density: float | None = None
    supports: str = "span-ends"

    @classmethod
    def coerce(cls, data: Any, path: str = "bridge.link_slab") -> LinkSlabConfig | None:
        if data is None or isinstance(data, cls):
            return data
        check_keys(data, _known_keys(cls), path)
        d = {**asdict(cls()), **dict(data)}
        return cls(
            length=check_quantity(f"{path}.length", d["length"], "length"),
            area=check_quantity(f"{path}.area", d["area"], "area"),
            second_moment=check_quantity(
                f"{path}.second_moment", d["second_moment"], "second_moment"
            ),
            height=check_quantity(f"{path}.height", d["height"], "height"),
            youngs_modulus=None
            if d["youngs_modulus"] is None
            else check_quantity(f"{path}.youngs_modulus", d["youngs_modulus"], "youngs_modulus"),
            density=None
            if d["density"] is None
            else check_quantity(f"{path}.density", d["density"], "density"),
            supports=check_choice(f"{path}.supports", d["supports"], ("span-ends", "centre")),
        )


@dataclass(frozen=True)
class SegmentConfig:
    """A deck segment of uniform section, for general bridges (``bridge.segments``)."""

    length: float
    youngs_modulus: float
    density: float
    area: float
    second_moment: float

    @classmethod
    def coerce(cls, data: Any, path: str) -> SegmentConfig:
        if isinstance(data, cls):
            return data
        check_keys(data, _known_keys(cls), path)
        missing = [k for k in _known_keys(cls) if k not in data]
        if missing:
            fail(path, dict(data), f"missing key(s) {', '.join(missing)}")
        return cls(
            length=check_quantity(f"{path}.length", data["length"], "length"),
            youngs_modulus=check_quantity(
                f"{path}.youngs_modulus", data["youngs_modulus"], "youngs_modulus"
            ),
            density=check_quantity(f"{path}.density", data["density"], "density"),
            area=check_quantity(f"{path}.area", data["area"], "area"),
            second_moment=check_quantity(
                f"{path}.second_moment", data["second_moment"], "second_moment"
            ),
        )


@dataclass(frozen=True)
class SupportConfig:
    """A support line at ``x`` (m from the deck start).

    ``vertical_stiffness`` (N/m): ``inf`` is a rigid pin. ``rotational_stiffness`` (N m/rad):
    0 is free rotation, ``inf`` a clamp.
    """

    x: float
    vertical_stiffness: float = math.inf
    rotational_stiffness: float = 0.0

    @classmethod
    def coerce(cls, data: Any, path: str) -> SupportConfig:
        if isinstance(data, cls):
            return data
        if isinstance(data, int | float) and not isinstance(data, bool):
            return cls(x=_deck_position(path, data))
        check_keys(data, _known_keys(cls), path)
        if "x" not in data:
            fail(path, dict(data), "missing key 'x' (support position, m)")
        return cls(
            x=_deck_position(f"{path}.x", data["x"]),
            vertical_stiffness=check_quantity(
                f"{path}.vertical_stiffness",
                data.get("vertical_stiffness", math.inf),
                "vertical_stiffness",
                allow_inf=True,
            ),
            rotational_stiffness=check_quantity(
                f"{path}.rotational_stiffness",
                data.get("rotational_stiffness", 0.0),
                "rotational_stiffness",
                allow_inf=True,
            ),
        )


_BRIDGE_KEYS = [
    "name",
    "spans",
    "youngs_modulus",
    "density",
    "area",
    "second_moment",
    "link_slab",
    "element_length",
    "damping",
    "support_vertical_stiffness",
    "support_rotational_stiffness",
    "segments",
    "supports",
]


@dataclass(frozen=True)
class BridgeConfig:
    """A bridge deck of Euler-Bernoulli beam segments on supports.

    Shorthand: ``spans`` (m) with section properties (a number, or one per span) and an
    optional ``link_slab`` between consecutive spans (``None``: a continuous deck). General
    form: explicit ``segments`` and ``supports``. Units: E in Pa, density kg/m^3, area m^2,
    second moment m^4, lengths m.
    """

    name: str = "custom"
    spans: tuple[float, ...] = ()
    youngs_modulus: tuple[float, ...] = ()
    density: tuple[float, ...] = ()
    area: tuple[float, ...] = ()
    second_moment: tuple[float, ...] = ()
    link_slab: LinkSlabConfig | None = None
    element_length: float = 0.5
    damping: DampingConfig = field(default_factory=DampingConfig)
    support_vertical_stiffness: float = math.inf
    support_rotational_stiffness: float = 0.0
    segments: tuple[SegmentConfig, ...] = ()
    supports: tuple[SupportConfig, ...] = ()

    @classmethod
    def coerce(cls, data: Any, path: str = "bridge") -> BridgeConfig:
        """Build from a preset name, a dict (merged over a preset if it has ``preset``) or self."""
        from vbi_env import presets

        if isinstance(data, cls):
            return data
        if data is None:
            data = presets.DEFAULT_BRIDGE
        if isinstance(data, str):
            data = presets.bridge_preset(data, path)
        check_keys(data, [*_BRIDGE_KEYS, "preset"], path)
        if "preset" in data:
            base = presets.bridge_preset(data["preset"], f"{path}.preset")
            data = {**base, **{k: v for k, v in data.items() if k != "preset"}}
        general = _given(data.get("segments"))
        element_length = check_positive(
            f"{path}.element_length", data.get("element_length", 0.5), "m"
        )
        damping = DampingConfig.coerce(data.get("damping", {"ratio": 0.027}), f"{path}.damping")
        kv = check_quantity(
            f"{path}.support_vertical_stiffness",
            data.get("support_vertical_stiffness", math.inf),
            "vertical_stiffness",
            allow_inf=True,
        )
        kr = check_quantity(
            f"{path}.support_rotational_stiffness",
            data.get("support_rotational_stiffness", 0.0),
            "rotational_stiffness",
            allow_inf=True,
        )
        name = data.get("name", "custom")
        if not isinstance(name, str):
            fail(f"{path}.name", name, "must be a string")
        if general:
            for key in ("spans", "link_slab", "youngs_modulus", "density", "area", "second_moment"):
                if _given(data.get(key)):
                    fail(f"{path}.{key}", data[key], "not used with 'segments'; give one or other")
            for key, default in (
                ("support_vertical_stiffness", math.inf),
                ("support_rotational_stiffness", 0.0),
            ):
                value = data.get(key, default)
                if not (isinstance(value, int | float) and value == default):
                    fail(
                        f"{path}.{key}",
                        data[key],
                        "not used with 'segments': give each support's stiffness in 'supports'",
                    )
            segs = tuple(
                SegmentConfig.coerce(s, f"{path}.segments[{i}]")
                for i, s in enumerate(
                    check_sequence(f"{path}.segments", data["segments"], min_len=1)
                )
            )
            sups = tuple(
                SupportConfig.coerce(s, f"{path}.supports[{i}]")
                for i, s in enumerate(check_sequence(f"{path}.supports", data.get("supports", ())))
            )
            total = sum(s.length for s in segs)
            for i, s in enumerate(sups):
                if s.x > total + 1e-9:
                    fail(
                        f"{path}.supports[{i}].x", s.x, f"must lie on the deck, in [0, {total:g}] m"
                    )
            xs = sorted(s.x for s in sups)
            if any(abs(a - b) < 1e-9 for a, b in itertools.pairwise(xs)):
                fail(f"{path}.supports", [s.x for s in sups], "support positions must be distinct")
            bays = [b - a for a, b in itertools.pairwise(xs)] or [total]
            if element_length > min(bays):
                fail(
                    f"{path}.element_length",
                    element_length,
                    f"must not be longer than the shortest span between supports ({min(bays):g} m)",
                )
            _check_mesh_size(path, element_length, [s.length for s in segs], len(sups))
            cfg = cls(
                name=name,
                element_length=element_length,
                damping=damping,
                support_vertical_stiffness=kv,
                support_rotational_stiffness=kr,
                segments=segs,
                supports=sups,
            )
            cfg._check_support_count(path)
            return cfg
        if "spans" not in data:
            fail(path, dict(data), "give 'spans' (list of span lengths, m) or 'segments'")
        spans = tuple(
            check_quantity(f"{path}.spans[{i}]", v, "length")
            for i, v in enumerate(check_sequence(f"{path}.spans", data["spans"], min_len=1))
        )
        n = len(spans)
        props = {}
        for key in ("youngs_modulus", "density", "area", "second_moment"):
            if key not in data:
                fail(path, "(missing)", f"key {key!r} ({RANGES[key][2]}) is required with 'spans'")
            props[key] = _per_item(f"{path}.{key}", data[key], n, check_quantity, name=key)
        for i, span in enumerate(spans):
            if element_length > span:
                fail(
                    f"{path}.element_length",
                    element_length,
                    f"must not be longer than the shortest span ({span:g} m, span {i + 1})",
                )
        link = LinkSlabConfig.coerce(data.get("link_slab"), f"{path}.link_slab")
        if link is not None and n < 2:
            fail(f"{path}.link_slab", data.get("link_slab"), "needs at least two spans (or None)")
        lengths = [*spans, *([link.length] * (n - 1) if link is not None else [])]
        _check_mesh_size(path, element_length, lengths, 2 * n)
        return cls(
            name=name,
            spans=spans,
            link_slab=link,
            element_length=element_length,
            damping=damping,
            support_vertical_stiffness=kv,
            support_rotational_stiffness=kr,
            **props,
        )

    def _check_support_count(self, path: str) -> None:
        """A general-form bridge must be restrained: two support lines, or one that also
        restrains rotation (a clamp or rotational spring), else the deck is a mechanism."""
        if not self.supports:
            fail(f"{path}.supports", [], "a bridge needs supports (at least two pins)")
        if len(self.supports) == 1 and self.supports[0].rotational_stiffness == 0.0:
            fail(
                f"{path}.supports",
                [config_to_dict(s) for s in self.supports],
                "one support line that is free to rotate leaves the deck a mechanism: add a "
                "second support or a rotational_stiffness (inf for a clamp)",
            )


# --------------------------------------------------------------------------------------------
# vehicle
# --------------------------------------------------------------------------------------------


@dataclass(frozen=True)
class AxleConfig:
    """One axle: a body (sprung) mass on a suspension over an axle (unsprung) mass on a tyre.

    Masses kg, stiffnesses N/m, damping N s/m. An axle with ``axle_mass = 0`` and
    ``tyre_stiffness = None`` is a sprung mass whose suspension bears directly on the deck.
    """

    body_mass: float
    axle_mass: float
    suspension_stiffness: float
    suspension_damping: float
    tyre_stiffness: float | None
    tyre_damping: float | None

    @property
    def degenerate(self) -> bool:
        """True for a sprung mass bearing directly on the deck (no axle mass, no tyre)."""
        return self.tyre_stiffness is None

    @classmethod
    def coerce(cls, data: Any, path: str) -> AxleConfig:
        if isinstance(data, cls):
            return data
        check_keys(data, _known_keys(cls), path)
        for key in ("body_mass", "suspension_stiffness"):
            if key not in data:
                fail(path, dict(data), f"missing key {key!r}")
        body = check_quantity(f"{path}.body_mass", data["body_mass"], "body_mass")
        axle = check_quantity(f"{path}.axle_mass", data.get("axle_mass", 0.0), "axle_mass")
        ks = check_quantity(
            f"{path}.suspension_stiffness", data["suspension_stiffness"], "spring_stiffness"
        )
        cs = check_quantity(
            f"{path}.suspension_damping", data.get("suspension_damping", 0.0), "spring_damping"
        )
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
        kt = check_quantity(f"{path}.tyre_stiffness", kt, "spring_stiffness")
        if axle == 0.0:
            fail(
                f"{path}.axle_mass",
                axle,
                "must be > 0 when a tyre is given (or set tyre_stiffness null for a sprung mass)",
            )
        ct = check_quantity(f"{path}.tyre_damping", 0.0 if ct is None else ct, "spring_damping")
        return cls(body, axle, ks, cs, kt, ct)


@dataclass(frozen=True)
class EngineConfig:
    """Engine excitation G_i sin(2 pi f t + phase_i) on each body mass (paper Eq. 1)."""

    amplitude: tuple[float, ...] = ()
    frequency: float = 0.0
    phase: tuple[float, ...] = ()

    @classmethod
    def coerce(cls, data: Any, n_axles: int, path: str = "vehicle.engine") -> EngineConfig:
        if isinstance(data, cls):
            return data
        if data is None:
            return cls(amplitude=(0.0,) * n_axles, frequency=0.0, phase=(0.0,) * n_axles)
        check_keys(data, ["amplitude", "frequency", "phase"], path)
        amp = _per_item(
            f"{path}.amplitude",
            data.get("amplitude", 0.0),
            n_axles,
            check_quantity,
            name="engine_amplitude",
        )
        freq = check_quantity(f"{path}.frequency", data.get("frequency", 0.0), "engine_frequency")
        phase = _per_item(f"{path}.phase", data.get("phase", 0.0), n_axles, check_real)
        if any(a > 0 for a in amp) and freq == 0.0:
            fail(f"{path}.frequency", freq, "must be > 0 Hz when an amplitude is non-zero")
        return cls(amplitude=amp, frequency=freq, phase=phase)


@dataclass(frozen=True)
class VehicleConfig:
    """An n-axle vehicle of independent two-mass axles (paper Fig. 2, Eqs. 1-2).

    ``axle_spacing`` (m): n-1 distances between consecutive axles, front to rear.
    ``cg_height`` (m): centre-of-gravity height used for braking load transfer (MODEL.md Sec. 2).
    """

    name: str = "custom"
    axles: tuple[AxleConfig, ...] = ()
    axle_spacing: tuple[float, ...] = ()
    engine: EngineConfig = field(default_factory=EngineConfig)
    cg_height: float = 1.5

    @property
    def n_axles(self) -> int:
        return len(self.axles)

    @classmethod
    def coerce(cls, data: Any, path: str = "vehicle") -> VehicleConfig:
        from vbi_env import presets

        if isinstance(data, cls):
            return data
        if data is None:
            data = presets.DEFAULT_VEHICLE
        if isinstance(data, str):
            data = presets.vehicle_preset(data, path)
        check_keys(data, ["name", "axles", "axle_spacing", "engine", "cg_height", "preset"], path)
        if "preset" in data:
            base = presets.vehicle_preset(data["preset"], f"{path}.preset")
            data = {**base, **{k: v for k, v in data.items() if k != "preset"}}
        if "axles" not in data:
            fail(path, dict(data), "missing key 'axles' (list of axle dicts)")
        axle_list = check_sequence(f"{path}.axles", data["axles"], min_len=1)
        if len(axle_list) > MAX_AXLES:
            fail(f"{path}.axles", f"[{len(axle_list)} axles]", f"at most {MAX_AXLES} axles")
        axles = tuple(AxleConfig.coerce(a, f"{path}.axles[{i}]") for i, a in enumerate(axle_list))
        n = len(axles)
        spacing_raw = data.get("axle_spacing", ())
        spacing_list = check_sequence(f"{path}.axle_spacing", spacing_raw)
        if len(spacing_list) != n - 1:
            fail(
                f"{path}.axle_spacing",
                spacing_raw,
                f"must be a list of {n - 1} distance(s) (m) for {n} axle(s)",
            )
        spacing = tuple(
            check_quantity(f"{path}.axle_spacing[{i}]", v, "axle_spacing")
            for i, v in enumerate(spacing_list)
        )
        name = data.get("name", "custom")
        if not isinstance(name, str):
            fail(f"{path}.name", name, "must be a string")
        return cls(
            name=name,
            axles=axles,
            axle_spacing=spacing,
            engine=EngineConfig.coerce(data.get("engine"), n, f"{path}.engine"),
            cg_height=check_quantity(f"{path}.cg_height", data.get("cg_height", 1.5), "cg_height"),
        )


# --------------------------------------------------------------------------------------------
# road
# --------------------------------------------------------------------------------------------

ROAD_CONVENTIONS = ("iso", "paper-literal", "paper-angular")


@dataclass(frozen=True)
class RoadConfig:
    """A stochastic road profile after ISO 8608 (paper Sec. III, MODEL.md Sec. 3).

    ``gd``: G_d(n0) in m^3 (0 = smooth), or ``road_class`` (key ``class``) ``"A"``..``"H"``
    with ``class_value`` ``"mean"`` (geometric mean, default), ``"lower"`` or ``"upper"``.
    ``band`` in cycles/m (``"paper-angular"``: rad/m), ``harmonics`` M, ``waviness`` w.
    ``patch_length`` (m): optional tyre-patch moving-average filter (0 = point contact).
    """

    gd: float = 0.0
    road_class: str | None = field(default=None, metadata={"key": "class"})
    class_value: str = "mean"
    waviness: float = 2.0
    band: tuple[float, float] = (0.011, 2.83)
    harmonics: int = 1000
    convention: str = "iso"
    patch_length: float = 0.0

    @property
    def smooth(self) -> bool:
        return self.gd == 0.0

    @classmethod
    def coerce(cls, data: Any, path: str = "road") -> RoadConfig:
        if isinstance(data, cls):
            return data
        if data is None or (isinstance(data, str) and data.lower() == "smooth"):
            return cls()
        if isinstance(data, str):
            data = {"class": data}
        keys = [*_known_keys(cls)]
        check_keys(data, keys, path)
        letter = data.get("class")
        class_value = check_choice(
            f"{path}.class_value", data.get("class_value", "mean"), ("mean", "lower", "upper")
        )
        if letter is not None:
            if not isinstance(letter, str) or letter.upper() not in ROAD_CLASSES:
                fail(f"{path}.class", letter, f"must be one of {', '.join(ROAD_CLASSES)}")
            letter = letter.upper()
            gd = ROAD_CLASSES[letter] * {"mean": 1.0, "lower": 0.5, "upper": 2.0}[class_value]
            # a gd that is the class's own value is the same setting (config_to_dict writes both)
            if "gd" in data and not (
                isinstance(data["gd"], int | float) and math.isclose(data["gd"], gd, rel_tol=1e-12)
            ):
                fail(
                    path,
                    dict(data),
                    f"give either 'class' or 'gd', not both (class {letter} {class_value} "
                    f"has gd = {gd:g} m^3)",
                )
        else:
            gd = check_quantity(f"{path}.gd", data.get("gd", 0.0), "gd")
        band = check_sequence(f"{path}.band", data.get("band", (0.011, 2.83)), min_len=2)
        if len(band) != 2:
            fail(f"{path}.band", data.get("band"), "must be [low, high]")
        convention = check_choice(
            f"{path}.convention", data.get("convention", "iso"), ROAD_CONVENTIONS
        )
        b_lo, b_hi, unit = RANGES["band"]
        if convention == "paper-angular":
            b_lo, b_hi, unit = 2 * math.pi * b_lo, 2 * math.pi * b_hi, "rad/m"
        lo, hi = (
            check_real(f"{path}.band[{i}]", v, low=b_lo, high=b_hi, unit=unit)
            for i, v in enumerate(band)
        )
        if hi <= lo:
            fail(f"{path}.band", [lo, hi], "must be increasing: [low, high] with low < high")
        return cls(
            gd=gd,
            road_class=letter,
            class_value=class_value,
            waviness=check_real(f"{path}.waviness", data.get("waviness", 2.0), low=0.0, high=5.0),
            band=(lo, hi),
            harmonics=check_int(
                f"{path}.harmonics", data.get("harmonics", 1000), low=1, high=200_000
            ),
            convention=convention,
            patch_length=check_quantity(
                f"{path}.patch_length", data.get("patch_length", 0.0), "patch_length"
            ),
        )


# --------------------------------------------------------------------------------------------
# solver and scenario
# --------------------------------------------------------------------------------------------

INTEGRATORS = ("newmark", "rk-merson")
INITIAL_STATES = ("equilibrium", "logic-control")
CONTACTS = ("linear", "unilateral")
BACKENDS = ("auto", "numpy", "numba")


@dataclass(frozen=True)
class SolverConfig:
    """Numerical options of the coupled solver.

    ``dt`` (s): integrator step (Newmark) or output step (RK-Merson).
    ``modes``: ``"auto"`` (modes up to ``modal_cutoff`` Hz), an int K, or ``None`` (full FE).
    ``interaction``: False replaces the vehicle by moving constant axle forces.
    ``initial_state``: ``"equilibrium"`` or the paper's ``"logic-control"`` (Eqs. 3-5).
    ``contact``: ``"linear"`` (lift-off detected) or ``"unilateral"`` (wheels may leave the road;
    Newmark only).
    ``static_correction``: with modal reduction, add the quasi-static response of the dropped
    modes to the monitored deflections and moments (mode-acceleration method).
    ``rk_rtol``/``rk_atol``: RK-Merson error tolerances.
    ``backend``: ``"auto"`` (the compiled kernel of ``vbi-env[fast]`` for small or
    desynchronised batches when numba is installed, numpy otherwise), ``"numpy"`` or
    ``"numba"``. Backends agree to rounding.
    """

    dt: float = 1e-3
    integrator: str = "newmark"
    modes: int | str | None = "auto"
    modal_cutoff: float = 250.0
    static_correction: bool = True
    interaction: bool = True
    initial_state: str = "equilibrium"
    contact: str = "linear"
    rk_rtol: float = 1e-7
    rk_atol: float = 1e-10
    backend: str = "auto"

    @classmethod
    def coerce(cls, data: Any, path: str = "solver") -> SolverConfig:
        if isinstance(data, cls):
            return data
        data = {} if data is None else data
        check_keys(data, _known_keys(cls), path)
        d = {**asdict(cls()), **dict(data)}
        modes = d["modes"]
        if isinstance(modes, str):
            if modes != "auto":
                fail(f"{path}.modes", modes, "must be 'auto', a positive integer or None (full FE)")
            modes = "auto"
        elif modes is not None:
            modes = check_int(f"{path}.modes", modes, low=1, high=MAX_MODES)
        for flag in ("interaction", "static_correction"):
            if not isinstance(d[flag], bool | np.bool_):
                fail(f"{path}.{flag}", d[flag], "must be true or false")
            d[flag] = bool(d[flag])
        integrator = check_choice(f"{path}.integrator", d["integrator"], INTEGRATORS)
        contact = check_choice(f"{path}.contact", d["contact"], CONTACTS)
        if contact == "unilateral" and integrator != "newmark":
            fail(
                f"{path}.contact",
                contact,
                f"'unilateral' contact needs integrator 'newmark' (got {integrator!r}): the "
                "RK-Merson integrator has linear contact only",
            )
        return cls(
            dt=check_quantity(f"{path}.dt", d["dt"], "dt"),
            integrator=integrator,
            modes=modes,
            modal_cutoff=check_positive(f"{path}.modal_cutoff", d["modal_cutoff"], "Hz"),
            static_correction=d["static_correction"],
            interaction=d["interaction"],
            initial_state=check_choice(f"{path}.initial_state", d["initial_state"], INITIAL_STATES),
            contact=contact,
            rk_rtol=check_real(f"{path}.rk_rtol", d["rk_rtol"], low=1e-14, high=1e-2),
            rk_atol=check_real(f"{path}.rk_atol", d["rk_atol"], low=1e-16, high=1.0),
            backend=_check_backend(f"{path}.backend", d["backend"]),
        )


def _check_backend(path: str, value: Any) -> str:
    check_choice(path, value, BACKENDS)
    if value == "numba":
        from vbi_env.core import kernels

        if not kernels.AVAILABLE:
            fail(path, value, "needs numba: pip install 'vbi-env[fast]' (or use 'auto'/'numpy')")
    return value


@dataclass(frozen=True)
class ScenarioConfig:
    """One crossing: ``speed`` (m/s), ``approach_length`` (m of road before the bridge for the
    front axle), ``tail_time`` (s of free vibration after the last axle leaves), ``direction``
    (+1 towards increasing deck x, -1 the reverse), ``monitor`` (x positions on the deck, m;
    ``None`` = default points; the first is the primary point).
    """

    speed: float = 10.0
    approach_length: float = 0.0
    tail_time: float = 0.0
    direction: int = 1
    monitor: tuple[float, ...] | None = None

    @classmethod
    def coerce(cls, data: Any, path: str = "scenario") -> ScenarioConfig:
        if isinstance(data, cls):
            return data
        data = {} if data is None else data
        check_keys(data, _known_keys(cls), path)
        d = {**asdict(cls()), **dict(data)}
        mon = d["monitor"]
        if mon is not None:
            if isinstance(mon, np.ndarray) and mon.ndim == 0:
                mon = mon[()]
            if isinstance(mon, int | float | np.integer | np.floating) and not isinstance(
                mon, bool | np.bool_
            ):
                mon = [mon]
            mon = tuple(
                check_nonnegative(f"{path}.monitor[{i}]", v, "m")
                for i, v in enumerate(check_sequence(f"{path}.monitor", mon, min_len=1))
            )
        return cls(
            speed=check_positive(f"{path}.speed", d["speed"], "m/s"),
            approach_length=check_quantity(
                f"{path}.approach_length", d["approach_length"], "approach_length"
            ),
            tail_time=check_quantity(f"{path}.tail_time", d["tail_time"], "tail_time"),
            direction=check_choice(f"{path}.direction", d["direction"], (1, -1)),
            monitor=mon,
        )
