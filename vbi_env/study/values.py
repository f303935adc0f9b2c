"""The study's values: speeds, roughness levels and conventions — parsing, labels, comparison.

Speeds in m/s (``"36 km/h"`` and ``"10 m/s"`` strings accepted), roughness levels G_d(n0) or
the paper's S_r in m^3 (an ISO 8608 class letter is its geometric mean), road conventions of
docs/model.md §3. Every error is a :class:`~vbi_env.errors.ConfigError` naming the key.
"""

from __future__ import annotations

import math
import re
from typing import Any

from vbi_env.config import ROAD_CLASSES, ROAD_CONVENTIONS
from vbi_env.errors import check_choice, check_positive, check_real, check_sequence, fail

__all__ = [
    "CONVENTIONS",
    "check_conventions",
    "check_level",
    "check_levels",
    "check_name",
    "check_speeds",
    "is_close",
    "parse_speed",
    "road_class_of",
    "speed_label",
    "unique",
]

#: The road conventions of ``road.convention`` (docs/model.md §3); ``"all"`` expands to these.
CONVENTIONS: tuple[str, ...] = tuple(ROAD_CONVENTIONS)

SPEED_PATTERN = re.compile(
    r"^\s*([-+]?[0-9]*\.?[0-9]+(?:[eE][-+]?[0-9]+)?)\s*(km/?h|kph|m/?s)?\s*$", re.IGNORECASE
)


def parse_speed(value: Any, path: str = "speed") -> float:
    """Parse a speed (m/s) from a number or a string with an optional unit.

    Parameters
    ----------
    value : float or str
        A number (m/s) or a string such as ``"10"``, ``"10 m/s"``, ``"36kmh"`` or
        ``"40 km/h"``; the speed must be > 0.
    path : str
        Dotted name of the setting, for the message.

    Returns
    -------
    float
        The speed (m/s).

    Raises
    ------
    ConfigError
        If ``value`` is not a positive speed in a known unit.
    """
    if isinstance(value, str):
        match = SPEED_PATTERN.match(value)
        if not match:
            fail(path, value, "must be a positive speed in m/s, e.g. 10, '10 m/s' or '36 km/h'")
        number = float(match.group(1))
        unit = (match.group(2) or "m/s").lower().replace("/", "")
        value = number / 3.6 if unit in ("kmh", "kph") else number
    return check_positive(path, value, "m/s")


def road_class_of(gd: float) -> str:
    """Return the ISO 8608 class label of a G_d(n0) value (m^3).

    The label is ``"smooth"`` for 0, else the class whose range (lower, upper] holds it (the
    paper's Table 3 calls its class upper limits 32, 128, ... x 1e-6 grades A, B, ...);
    ``">H"`` above class H.
    """
    if gd == 0.0:
        return "smooth"
    for letter, mean in ROAD_CLASSES.items():
        if gd <= 2.0 * mean * (1 + 1e-12):
            return letter
    return ">H"


def check_level(path: str, value: Any) -> float:
    """Check a roughness level: G_d(n0) in m^3 (>= 0), ``"smooth"`` or an ISO class letter.

    Returns G_d(n0) (m^3): 0 for ``"smooth"``, a class letter's geometric mean.
    """
    if isinstance(value, str):
        key = value.strip()
        if key.lower() == "smooth":
            return 0.0
        if key.upper() in ROAD_CLASSES:
            return ROAD_CLASSES[key.upper()]
        fail(
            path,
            value,
            "must be G_d(n0) in m^3 (>= 0; the paper's S_r), 'smooth' or an ISO class letter "
            f"{', '.join(ROAD_CLASSES)} (geometric mean)",
        )
    return check_real(path, value, low=0.0, unit="m^3")


def unique(path: str, values: list[Any], what: str) -> None:
    """Check that ``values`` repeat no item (``what`` names an item in the message)."""
    seen = set()
    for v in values:
        if v in seen:
            fail(path, values, f"must not repeat a {what} ({v!r} appears twice)")
        seen.add(v)


def check_name(path: str, value: Any) -> str:
    """Check a non-empty string; return it without surrounding white space."""
    if not isinstance(value, str) or not value.strip():
        fail(path, value, "must be a non-empty string")
    return value.strip()


def check_levels(path: str, value: Any) -> tuple[float, ...]:
    """Check a non-empty list of distinct roughness levels; return G_d(n0) values (m^3)."""
    levels = tuple(
        check_level(f"{path}[{i}]", v) for i, v in enumerate(check_sequence(path, value, min_len=1))
    )
    unique(path, list(levels), "level")
    return levels


def check_conventions(path: str, value: Any) -> tuple[str, ...]:
    """Check road conventions (one or a list; ``"all"``: every one); return them, distinct."""
    if isinstance(value, str):
        value = [value]
    conventions: list[str] = []
    for i, c in enumerate(check_sequence(path, value, min_len=1)):
        if c == "all":
            conventions.extend(x for x in CONVENTIONS if x not in conventions)
        else:
            check_choice(f"{path}[{i}]", c, (*CONVENTIONS, "all"))
            if c not in conventions:
                conventions.append(c)
    return tuple(conventions)


def check_speeds(path: str, value: Any) -> tuple[float, ...]:
    """Check one speed or a non-empty list of distinct speeds; return them in m/s."""
    if isinstance(value, int | float | str) and not isinstance(value, bool):
        value = [value]
    speeds = tuple(
        parse_speed(v, f"{path}[{i}]") for i, v in enumerate(check_sequence(path, value, min_len=1))
    )
    unique(path, list(speeds), "speed")
    return speeds


def speed_label(speed: float) -> str:
    """``"10 m/s"`` or, for a whole number of km/h, ``"2.78 m/s (10 km/h)"``."""
    kmh = speed * 3.6
    if abs(kmh - round(kmh)) < 1e-9 and abs(speed - round(speed)) > 1e-9:
        return f"{speed:.3g} m/s ({round(kmh)} km/h)"
    return f"{speed:g} m/s"


def is_close(a: float, b: float) -> bool:
    """Tell whether two values (speeds, levels) are equal to rounding (1e-9 relative)."""
    return math.isclose(a, b, rel_tol=1e-9, abs_tol=1e-15)
