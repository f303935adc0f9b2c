"""Reset options, valid and invalid: the v1 ids' pins and what every other id must refuse.

The v1 ids pin an episode's ``road`` (a class of
:data:`~vbi_env.envs.actuator_config.ROAD_CLASSES`), ``payload`` (one of the env's
``payload_levels``) and ``initial_speed`` (m/s, in [``min_speed``, ``max_speed``]) through
``reset(options=...)``, each as one value or as one per sub-env (a list, a tuple or an array;
a ``None`` entry leaves that row's draw); the v0 ids take no such option. :func:`random_options`
draws the options of one reset: valid pins in every form, or options with one fault (a bad
value of one key from :func:`bad_values`, a sequence of the wrong length, an unknown key, no
dict at all). :func:`check_pins` checks a valid reset's ``info`` against its pins, and
:func:`check_refusal` that a fault's error is a ``ValueError`` naming the option.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from vbi_env.envs.actuator_config import ROAD_CLASSES
from vbi_env.envs.options import OPTION_KEYS

__all__ = [
    "FAULTS",
    "SCALAR_FORMS",
    "SHOWN_IN",
    "Options",
    "bad_values",
    "check_pins",
    "check_refusal",
    "random_options",
    "valid_value",
]

#: the ``info`` entry each pin of :data:`~vbi_env.envs.options.OPTION_KEYS` shows in after a
#: reset (the road class as its index in :data:`~vbi_env.envs.actuator_config.ROAD_CLASSES`)
SHOWN_IN: dict[str, str] = {
    "road": "road_class_index",
    "payload": "payload",
    "initial_speed": "speed",
}
#: the forms of one value of an option: Python, a NumPy scalar, a 0-d array
SCALAR_FORMS: tuple[str, ...] = ("python", "numpy", "0-d")
#: the faults of :func:`random_options`: a bad value of one key, a sequence of the wrong length,
#: an unknown key (every key, on an env without options), options that are not a dict
FAULTS: tuple[str, ...] = ("value", "length", "unknown", "not-a-dict")


@dataclass(frozen=True)
class Options:
    """The options of one reset.

    ``value`` is what ``reset`` gets, ``fault`` None (valid) or one of :data:`FAULTS` and
    ``key`` the option at fault, ``pins`` (valid options) per key the value pinned on each
    sub-env (None where not pinned), ``what`` a description.
    """

    value: Any
    fault: str | None = None
    key: str = ""
    pins: dict[str, list[Any]] = field(default_factory=dict)
    what: str = ""

    @property
    def valid(self) -> bool:
        """True where ``reset`` must accept the options."""
        return self.fault is None


def valid_value(rng: np.random.Generator, key: str, config: Any, form: str | None = None) -> Any:
    """Draw one valid pin of option ``key`` of an env of ``config``.

    ``form`` (None: random) is one of :data:`SCALAR_FORMS`: a Python value (an int for a whole
    payload fraction, sometimes), a NumPy scalar, or a 0-d array (one value, as everywhere in
    the package's inputs).
    """
    if key == "road":
        value: Any = ROAD_CLASSES[int(rng.integers(len(ROAD_CLASSES)))]
    elif key == "payload":
        levels = config.payload_levels
        value = float(levels[int(rng.integers(len(levels)))])
        if value.is_integer() and rng.random() < 0.3:
            value = int(value)
    else:
        lo, hi = config.min_speed, config.max_speed
        value = float(rng.choice([lo, hi])) if rng.random() < 0.2 else float(rng.uniform(lo, hi))
    form = form or SCALAR_FORMS[int(rng.choice(len(SCALAR_FORMS), p=[0.6, 0.25, 0.15]))]
    if form == "numpy":
        return np.str_(value) if key == "road" else np.float64(value)
    if form == "0-d":
        return np.array(value)
    return value


def bad_values(key: str, config: Any) -> tuple[Any, ...]:
    """Values of option ``key`` the v1 ids must refuse (as one value or in a sequence)."""
    common: tuple[Any, ...] = (math.nan, True, 1j, b"x", {"x": 1}, object(), 10**400, [[1]])
    if key == "road":
        return (*common, "Z", "a", "", " A", "smooth ", 5, 0.0, np.array("Z"))
    if key == "payload":
        levels = list(config.payload_levels)
        off = [x for x in (0.1, 0.3, 0.6, 0.9, 1.5, -0.5) if x not in levels][:2]
        return (*common, *off, math.inf, -1.0, "0.5", np.array(math.nan))
    lo, hi = config.min_speed, config.max_speed
    return (*common, math.inf, -math.inf, 0.0, -5.0, hi + 1.0, lo * 0.5, "10", np.array(hi + 1.0))


def _per_env(rng: np.random.Generator, values: list[Any]) -> Any:
    """One value per sub-env as a list, a tuple or an array."""
    form = rng.integers(3)
    if form == 0:
        return values
    if form == 1:
        return tuple(values)
    if any(v is None for v in values) or any(isinstance(v, bytes | dict) for v in values):
        return np.array(values, dtype=object)
    return np.array(values)


def random_options(
    rng: np.random.Generator, config: Any, batch: int, takes_options: bool, p_bad: float = 0.4
) -> Options:
    """Draw the options of one reset of an env of ``batch`` sub-envs (1: a single env).

    ``takes_options``: the env takes the pins (a v1 id); else every option is an unknown key.
    With probability ``p_bad`` (always without ``takes_options``) the options have one fault.
    """
    keys = [k for k in OPTION_KEYS if rng.random() < 0.6] or [str(rng.choice(OPTION_KEYS))]
    if not takes_options:
        key = keys[0]
        return Options(
            {key: "A"}, "unknown", key, what=f"options[{key!r}] on an env without options"
        )
    pins: dict[str, list[Any]] = {}
    value: dict[str, Any] = {}
    for key in keys:
        if rng.random() < 0.5:
            v = valid_value(rng, key, config)
            value[key], pins[key] = v, [v] * batch
        else:
            per = [
                None if rng.random() < 0.25 else valid_value(rng, key, config) for _ in range(batch)
            ]
            value[key], pins[key] = _per_env(rng, per), per
    if rng.random() >= p_bad:
        return Options(value, pins=pins, what=f"pins {value!r}")
    fault = rng.choice(["value", "value", "value", "length", "unknown", "not-a-dict"])
    if fault == "not-a-dict":
        bad = [5, "road", ["road", "A"], ("initial_speed", 10.0)][int(rng.integers(4))]
        return Options(bad, "not-a-dict", what=f"options = {bad!r}")
    if fault == "unknown":
        key = str(rng.choice(["speed", "Road", "payloads", "initial-speed", "seed", "roads"]))
        value[key] = "A"
        return Options(value, "unknown", key, what=f"unknown option {key!r}")
    key = keys[int(rng.integers(len(keys)))]
    if fault == "length":
        n = batch + int(rng.choice([-1, 1, 2])) if batch > 1 else int(rng.choice([0, 2, 3]))
        value[key] = [valid_value(rng, key, config) for _ in range(n)]
        return Options(value, "length", key, what=f"options[{key!r}] of {n} values for {batch}")
    pool = bad_values(key, config)
    wrong = pool[int(rng.integers(len(pool)))]
    if rng.random() < 0.5 and batch > 1:
        per = [valid_value(rng, key, config) for _ in range(batch)]
        per[int(rng.integers(batch))] = wrong
        value[key] = per
    else:
        value[key] = wrong
    return Options(value, "value", key, what=f"options[{key!r}] = {value[key]!r}")


def check_pins(info: dict[str, Any], options: Options, rows: np.ndarray | None = None) -> None:
    """Raise AssertionError unless every pinned sub-env shows its pin in ``info``.

    The road class, the payload fraction and the speed at the reset, of the sub-envs ``rows``
    (None: all).
    """
    for key, per in options.pins.items():
        shown = np.asarray(info[SHOWN_IN[key]]).reshape(-1)
        for row, pin in enumerate(per):
            if pin is None or (rows is not None and row not in rows):
                continue
            got = shown[row if shown.size > 1 else 0]
            pin = pin.item() if isinstance(pin, np.ndarray) else pin
            want = ROAD_CLASSES.index(pin) if key == "road" else float(pin)
            same = got == want
            if not same:
                raise AssertionError(
                    f"reset with {options.what}: sub-env {row} shows "
                    f"info[{SHOWN_IN[key]!r}] = {got!r}, pinned {pin!r}"
                )


def check_refusal(err: ValueError, options: Options) -> None:
    """Raise AssertionError unless ``err`` is a ValueError naming the option at fault.

    The message names ``options['<key>']``, the unknown key, or ``options`` itself, in the
    package's ``... not allowed`` wording.
    """
    msg = str(err)
    if options.fault == "not-a-dict":
        named = msg.startswith("options = ")
    elif options.fault == "unknown":
        named = repr(options.key) in msg
    else:
        named = f"options[{options.key!r}]" in msg
    if not isinstance(err, ValueError) or not named or "not allowed" not in msg:
        raise AssertionError(f"unclear error for {options.what}: {msg[:300]}")
