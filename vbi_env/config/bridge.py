"""Bridge configuration: the deck, its supports, its damping (docs/model.md §1).

Each key is declared once (:func:`~vbi_env.config.declare.param`); ``coerce`` runs the generic
pass over the declarations and then the cross-field rules written out below.
"""

from __future__ import annotations

import itertools
import math
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

from vbi_env import presets
from vbi_env.config.declare import (
    check_declared,
    coerce_declared,
    config_to_dict,
    generic,
    keys_of,
    param,
    param_of,
    per_item,
    validate_declared,
)
from vbi_env.config.ranges import MAX_ELEMENTS, RANGES
from vbi_env.errors import (
    check_int,
    check_keys,
    check_nonnegative,
    check_real,
    check_sequence,
    fail,
)

__all__ = [
    "BridgeConfig",
    "DamageZoneConfig",
    "DampingConfig",
    "LinkSlabConfig",
    "SegmentConfig",
    "SupportConfig",
]


def _or0(value: Any) -> Any:
    """``None`` (not given) reads as 0."""
    return 0.0 if value is None else value


def _as_tuple(value: Any) -> tuple | None:
    """Return a list/tuple as a tuple (anything else: None), to compare without array surprises."""
    return tuple(value) if isinstance(value, list | tuple) else None


def _given(value: Any) -> bool:
    """Tell whether a setting is given: not None, not an empty list/tuple (arrays not compared)."""
    if value is None:
        return False
    if isinstance(value, list | tuple):
        return len(value) > 0
    return True


def _deck_position(path: str, value: Any) -> float:
    """Check a position on the deck (m, >= 0); rounding noise below 0 (> -1e-9 m) reads as 0."""
    x = check_real(path, value, unit="m")
    return 0.0 if -1e-9 < x < 0.0 else check_nonnegative(path, x, "m")


def _check_mesh_size(path: str, element_length: float, lengths: list[float], breaks: int) -> None:
    """Check that the mesh (about sum(length / element_length) elements) is within MAX_ELEMENTS."""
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

    ratio: float | None = param(
        0.027,
        doc="fraction of critical damping, matched on the two `modes`",
        low=0.0,
        high=1.0,
        high_open=True,
        optional=True,
    )
    modes: tuple[int, int] = param(
        (1, 2),
        doc="the two modes (1-based) on which `ratio` is matched",
        kind="rule",
        allowed="two different mode numbers >= 1",
    )
    mass_coeff: float | None = param(
        None,
        doc="Rayleigh mass coefficient, instead of `ratio`",
        within=RANGES["mass_coeff"],
        optional=True,
    )
    stiffness_coeff: float | None = param(
        None,
        doc="Rayleigh stiffness coefficient, instead of `ratio`",
        within=RANGES["stiffness_coeff"],
        optional=True,
    )

    @classmethod
    def coerce(cls, data: Any, path: str = "bridge.damping") -> DampingConfig:
        """Build from a dict (``None``: no damping) or self; rules: ratio or coefficients."""
        if isinstance(data, cls):
            return data
        if data is None:
            return cls(ratio=0.0)
        check_keys(data, keys_of(cls), path)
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
            a = check_declared(cls, "mass_coeff", _or0(data.get("mass_coeff")), path)
            b = check_declared(cls, "stiffness_coeff", _or0(data.get("stiffness_coeff")), path)
            return cls(ratio=None, modes=(1, 2), mass_coeff=a, stiffness_coeff=b)
        ratio = check_declared(cls, "ratio", data["ratio"], path)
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
    """A flexible link slab joining consecutive spans (paper Table 2, docs/model.md §1).

    ``supports``: ``"span-ends"`` pins each span at both of its own ends (the link slab hangs
    between two support lines); ``"centre"`` puts a single pin under the link-slab centre.
    """

    length: float = param(1.4, doc="link-slab length", within=RANGES["length"])
    area: float = param(0.15, doc="cross-section area", within=RANGES["area"])
    second_moment: float = param(
        0.28e-3, doc="second moment of area", within=RANGES["second_moment"]
    )
    height: float = param(0.15, doc="section depth", within=RANGES["height"])
    youngs_modulus: float | None = param(
        None,
        doc="Young's modulus (None: the spans' value)",
        within=RANGES["youngs_modulus"],
        optional=True,
    )
    density: float | None = param(
        None, doc="density (None: the spans' value)", within=RANGES["density"], optional=True
    )
    supports: str = param(
        "span-ends",
        doc="'span-ends': each span pinned at its own ends; 'centre': one pin under the slab",
        choices=("span-ends", "centre"),
    )

    @classmethod
    def coerce(cls, data: Any, path: str = "bridge.link_slab") -> LinkSlabConfig | None:
        """Build from a dict, ``None`` (no link slab) or self."""
        if data is None:
            return None
        return coerce_declared(cls, data, path)


@dataclass(frozen=True)
class SegmentConfig:
    """A deck segment of uniform section, for general bridges (``bridge.segments``)."""

    length: float = param(doc="segment length", within=RANGES["length"])
    youngs_modulus: float = param(doc="Young's modulus", within=RANGES["youngs_modulus"])
    density: float = param(doc="density", within=RANGES["density"])
    area: float = param(doc="cross-section area", within=RANGES["area"])
    second_moment: float = param(doc="second moment of area", within=RANGES["second_moment"])

    @classmethod
    def coerce(cls, data: Any, path: str) -> SegmentConfig:
        """Build from a dict (every key required) or self."""
        return coerce_declared(cls, data, path)


@dataclass(frozen=True)
class SupportConfig:
    """A support line at ``x`` (m from the deck start).

    ``vertical_stiffness``: ``inf`` is a rigid pin. ``rotational_stiffness``: 0 is free
    rotation, ``inf`` a clamp.
    """

    x: float = param(
        doc="position on the deck, from its start",
        unit="m",
        kind="rule",
        check=_deck_position,
        allowed=">= 0 (rounding noise above -1e-9 m reads as 0)",
    )
    vertical_stiffness: float = param(
        math.inf,
        doc="vertical spring stiffness (inf: a rigid pin)",
        within=RANGES["vertical_stiffness"],
        allow_inf=True,
    )
    rotational_stiffness: float = param(
        0.0,
        doc="rotational spring stiffness (0: free rotation, inf: a clamp)",
        within=RANGES["rotational_stiffness"],
        allow_inf=True,
    )

    @classmethod
    def coerce(cls, data: Any, path: str) -> SupportConfig:
        """Build from a dict, a position (a rigid pin there) or self."""
        if isinstance(data, cls):
            return data
        if isinstance(data, int | float) and not isinstance(data, bool):
            return cls(x=_deck_position(path, data))
        check_keys(data, keys_of(cls), path)
        if "x" not in data:
            fail(path, dict(data), "missing key 'x' (support position, m)")
        return cls(**validate_declared(cls, data, path))


@dataclass(frozen=True)
class DamageZoneConfig:
    """A damaged zone of the deck (``bridge.damage``, docs/model.md §11).

    Over ``length`` (m) centred at ``position`` (m from the deck start) the flexural rigidity EI
    of whatever section lies there is multiplied by ``1 - stiffness_reduction`` and its mass per
    length by ``1 + mass_change``. The zone's edges are nodes of the mesh. Support damage is
    not a zone: it is a support's ``vertical_stiffness`` or ``rotational_stiffness``.
    """

    position: float = param(
        doc="centre of the zone along the deck, from its start",
        unit="m",
        low=0.0,
    )
    length: float = param(doc="length of the zone along the deck", within=RANGES["length"])
    stiffness_reduction: float = param(
        doc="fraction of the flexural rigidity EI lost in the zone (0: none)",
        low=0.0,
        high=1.0,
        high_open=True,
    )
    mass_change: float = param(
        0.0,
        doc="fractional change of the mass per length in the zone (0: none; -0.1: 10 % lighter)",
        low=-1.0,
        low_open=True,
        high=100.0,
    )

    @property
    def start(self) -> float:
        """Deck position of the zone's first edge (m)."""
        return self.position - 0.5 * self.length

    @property
    def end(self) -> float:
        """Deck position of the zone's last edge (m)."""
        return self.position + 0.5 * self.length

    @property
    def changes_nothing(self) -> bool:
        """True for a zone of no stiffness reduction and no mass change (the mesh ignores it)."""
        return self.stiffness_reduction == 0.0 and self.mass_change == 0.0

    @classmethod
    def coerce(cls, data: Any, path: str) -> DamageZoneConfig:
        """Build from a dict (``position``, ``length``, ``stiffness_reduction`` required)."""
        return coerce_declared(cls, data, path)


def _damage_zones(path: str, value: Any) -> tuple[DamageZoneConfig, ...]:
    """Check ``bridge.damage``: a list of zone tables, each checked by its declarations.

    ``None`` reads as no damage (an empty list).
    """
    if value is None:
        return ()
    return tuple(
        DamageZoneConfig.coerce(z, f"{path}[{i}]")
        for i, z in enumerate(check_sequence(path, value))
    )


def _check_damage_layout(path: str, zones: tuple[DamageZoneConfig, ...], length: float) -> None:
    """Check that every damaged zone lies on the deck ``[0, length]`` (m) and none overlap.

    Rounding noise up to 1e-9 m past a deck end or into a neighbouring zone is accepted (the
    mesh merges edges that close).
    """
    for i, z in enumerate(zones):
        if z.start < -1e-9 or z.end > length + 1e-9:
            fail(
                f"{path}.damage[{i}]",
                config_to_dict(z),
                f"the zone spans [{z.start:g}, {z.end:g}] m (position +/- length / 2); it must "
                f"lie on the deck, [0, {length:g}] m",
            )
    order = sorted(range(len(zones)), key=lambda i: zones[i].start)
    for i, j in itertools.pairwise(order):
        if zones[j].start < zones[i].end - 1e-9:
            fail(
                f"{path}.damage[{j}]",
                config_to_dict(zones[j]),
                f"the zone [{zones[j].start:g}, {zones[j].end:g}] m overlaps {path}.damage[{i}] "
                f"([{zones[i].start:g}, {zones[i].end:g}] m); damaged zones may not overlap "
                "(they may touch)",
            )


_SECTION = ("youngs_modulus", "density", "area", "second_moment")


@dataclass(frozen=True)
class BridgeConfig:
    """A bridge deck of Euler-Bernoulli beam segments on supports.

    Shorthand: ``spans`` with section properties (a number, or one per span) and an optional
    ``link_slab`` between consecutive spans (``None``: a continuous deck). General form:
    explicit ``segments`` and ``supports``.
    """

    name: str = param("custom", doc="a label", kind="text")
    spans: tuple[float, ...] = param(
        (),
        doc="span lengths, deck start to end (shorthand form)",
        within=RANGES["length"],
        kind="rule",
        allowed="a list of lengths in {range}",
    )
    youngs_modulus: tuple[float, ...] = param(
        (),
        doc="Young's modulus of the spans",
        within=RANGES["youngs_modulus"],
        kind="rule",
        allowed="a number in {range}, or one per span",
    )
    density: tuple[float, ...] = param(
        (),
        doc="density of the spans",
        within=RANGES["density"],
        kind="rule",
        allowed="a number in {range}, or one per span",
    )
    area: tuple[float, ...] = param(
        (),
        doc="cross-section area of the spans",
        within=RANGES["area"],
        kind="rule",
        allowed="a number in {range}, or one per span",
    )
    second_moment: tuple[float, ...] = param(
        (),
        doc="second moment of area of the spans",
        within=RANGES["second_moment"],
        kind="rule",
        allowed="a number in {range}, or one per span",
    )
    link_slab: LinkSlabConfig | None = param(
        None,
        doc="link slab between consecutive spans (None: a continuous deck)",
        kind="rule",
        allowed="a table of link-slab keys, or None",
    )
    element_length: float = param(
        0.5,
        doc="finite-element length (at most the shortest span; mesh of at most 1000 elements)",
        unit="m",
        low=0.0,
        low_open=True,
    )
    damping: DampingConfig = param(
        {"ratio": 0.027},
        doc="Rayleigh damping (None: undamped)",
        kind="rule",
        check=lambda path, value: DampingConfig.coerce(value, path),
        allowed="a table: `ratio` (+ `modes`), or `mass_coeff`/`stiffness_coeff`",
        factory=DampingConfig,
    )
    support_vertical_stiffness: float = param(
        math.inf,
        doc="vertical stiffness of every support (shorthand form; inf: rigid pins)",
        within=RANGES["vertical_stiffness"],
        allow_inf=True,
    )
    support_rotational_stiffness: float = param(
        0.0,
        doc="rotational stiffness of every support (shorthand form; inf: clamps)",
        within=RANGES["rotational_stiffness"],
        allow_inf=True,
    )
    segments: tuple[SegmentConfig, ...] = param(
        (),
        doc="deck segments (general form)",
        kind="rule",
        allowed="a list of segment tables",
    )
    supports: tuple[SupportConfig, ...] = param(
        (),
        doc="support lines (general form)",
        kind="rule",
        allowed="a list of support tables or positions",
    )
    damage: tuple[DamageZoneConfig, ...] = param(
        (),
        doc="damaged zones (docs/model.md §11): EI reduced, mass changed, over parts of the deck",
        kind="rule",
        check=_damage_zones,
        allowed="a list of zone tables (`position`, `length`, `stiffness_reduction`, "
        "`mass_change`), on the deck and not overlapping; None: no damage",
        omit_default=True,
    )

    @classmethod
    def coerce(cls, data: Any, path: str = "bridge") -> BridgeConfig:
        """Build from a preset name, a dict (merged over a preset if it has ``preset``) or self."""
        if isinstance(data, cls):
            return data
        data = presets.resolve(data, presets.bridge_preset, presets.DEFAULT_BRIDGE, path)
        check_keys(data, [*keys_of(cls), "preset"], path)  # "preset": merged away, but accepted
        general = _given(data.get("segments"))
        common = validate_declared(cls, data, path, names=generic(cls))
        if general:
            return cls._coerce_general(data, path, common)
        return cls._coerce_spans(data, path, common)

    @classmethod
    def _coerce_general(
        cls, data: Mapping[str, Any], path: str, common: dict[str, Any]
    ) -> BridgeConfig:
        """Build the general form: explicit segments and supports."""
        element_length = common["element_length"]
        for key in ("spans", "link_slab", *_SECTION):
            if _given(data.get(key)):
                fail(f"{path}.{key}", data[key], "not used with 'segments'; give one or other")
        for key in ("support_vertical_stiffness", "support_rotational_stiffness"):
            default = param_of(cls, key).default
            value = data.get(key, default)
            if not (isinstance(value, int | float) and value == default):
                fail(
                    f"{path}.{key}",
                    data[key],
                    "not used with 'segments': give each support's stiffness in 'supports'",
                )
        segs = tuple(
            SegmentConfig.coerce(s, f"{path}.segments[{i}]")
            for i, s in enumerate(check_sequence(f"{path}.segments", data["segments"], min_len=1))
        )
        sups = tuple(
            SupportConfig.coerce(s, f"{path}.supports[{i}]")
            for i, s in enumerate(check_sequence(f"{path}.supports", data.get("supports", ())))
        )
        total = sum(s.length for s in segs)
        for i, s in enumerate(sups):
            if s.x > total + 1e-9:
                fail(f"{path}.supports[{i}].x", s.x, f"must lie on the deck, in [0, {total:g}] m")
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
        zones = common["damage"]
        _check_damage_layout(path, zones, total)
        breaks = len(sups) + 2 * len(zones)
        _check_mesh_size(path, element_length, [s.length for s in segs], breaks)
        cfg = cls(**common, segments=segs, supports=sups)
        cfg._check_support_count(path)
        return cfg

    @classmethod
    def _coerce_spans(
        cls, data: Mapping[str, Any], path: str, common: dict[str, Any]
    ) -> BridgeConfig:
        """Build the shorthand form: spans with section properties and an optional link slab."""
        element_length = common["element_length"]
        if "spans" not in data:
            fail(path, dict(data), "give 'spans' (list of span lengths, m) or 'segments'")
        length = param_of(cls, "spans")
        spans = tuple(
            length.check_number(f"{path}.spans[{i}]", v)
            for i, v in enumerate(check_sequence(f"{path}.spans", data["spans"], min_len=1))
        )
        n = len(spans)
        props = {}
        for key in _SECTION:
            p = param_of(cls, key)
            if key not in data:
                fail(path, "(missing)", f"key {key!r} ({p.unit}) is required with 'spans'")
            props[key] = per_item(f"{path}.{key}", data[key], n, p.check_number)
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
        zones = common["damage"]
        _check_damage_layout(path, zones, sum(lengths))
        _check_mesh_size(path, element_length, lengths, 2 * n + 2 * len(zones))
        return cls(**common, spans=spans, link_slab=link, **props)

    def _check_support_count(self, path: str) -> None:
        """Check that a general-form bridge is restrained.

        It needs two support lines, or one that also restrains rotation (a clamp or rotational
        spring), else the deck is a mechanism.
        """
        if not self.supports:
            fail(f"{path}.supports", [], "a bridge needs supports (at least two pins)")
        if len(self.supports) == 1 and self.supports[0].rotational_stiffness == 0.0:
            fail(
                f"{path}.supports",
                [config_to_dict(s) for s in self.supports],
                "one support line that is free to rotate leaves the deck a mechanism: add a "
                "second support or a rotational_stiffness (inf for a clamp)",
            )
