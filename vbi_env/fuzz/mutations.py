"""Mutations of a valid configuration: the invalid half of the fuzz cases.

:func:`mutate` applies one of: a bad value (:data:`BAD_VALUES`: wrong types, NaN/inf,
negatives, zeros, huge/tiny numbers, empty and nested containers, NumPy scalars and 0-d arrays,
objects, bytes, sets), a same-type number out of pattern (scaled by 10^±(3...12), negated,
zeroed), a deleted key, an unknown key or a typo at any level, a whole top-level entry
replaced. Preset names are sometimes expanded first, so that nested keys get mutated too.
:func:`mutate_traffic` breaks a ``simulate(traffic=...)`` case: mostly one entry, with a fault
every traffic must refuse (a ``ConfigError`` naming the entry).
"""

from __future__ import annotations

import contextlib
import copy
import math
from typing import Any

import numpy as np

from vbi_env import presets

__all__ = ["BAD_VALUES", "MISSING", "mutate", "mutate_traffic"]

MISSING = object()  # marker: delete the key


BAD_VALUES: tuple[Any, ...] = (
    math.nan,
    math.inf,
    -math.inf,
    -1.0,
    0.0,
    -0.0,
    1e300,
    1e-300,
    10**400,
    -(10**30),
    1j,
    True,
    None,
    "abc",
    "",
    [],
    [1.0, 2.0, 3.0],
    [math.nan],
    {},
    {"x": 1},
    (1, "a"),
    np.float64(math.nan),
    np.float32(1e-3),
    np.int64(3),
    np.array([1.0, 2.0]),
    np.array(5.0),
    object(),
    b"bytes",
    {1, 2},
)


def _paths(obj: Any, prefix: tuple = ()) -> list[tuple]:
    """Every path (tuple of keys/indices) to a value inside nested dicts/lists."""
    out = [prefix] if prefix else []
    if isinstance(obj, dict):
        for k, v in obj.items():
            out += _paths(v, (*prefix, k))
    elif isinstance(obj, list):
        for i, v in enumerate(obj):
            out += _paths(v, (*prefix, i))
    return out


def _get(obj: Any, path: tuple) -> Any:
    for p in path:
        obj = obj[p]
    return obj


def _set(obj: Any, path: tuple, value: Any) -> None:
    parent = _get(obj, path[:-1])
    if value is MISSING:
        if isinstance(parent, dict):
            del parent[path[-1]]
        else:
            parent.pop(path[-1])
    else:
        parent[path[-1]] = value


def _typo(rng: np.random.Generator, key: str) -> str:
    if len(key) < 3:
        return key + "x"
    i = int(rng.integers(len(key) - 1))
    op = rng.integers(3)
    if op == 0:  # drop a character
        return key[:i] + key[i + 1 :]
    if op == 1:  # swap two
        return key[:i] + key[i + 1] + key[i] + key[i + 2 :]
    return key[:i] + "_" + key[i:]


def _numeric_neighbour(rng: np.random.Generator, value: Any) -> Any:
    """Draw a same-type but out-of-pattern number: scaled by a large factor, negated or zeroed."""
    if isinstance(value, bool) or not isinstance(value, int | float):
        return BAD_VALUES[int(rng.integers(len(BAD_VALUES)))]
    op = rng.integers(5)
    if op == 0:
        return -value
    if op == 1:
        return value * 10.0 ** int(rng.integers(3, 12))
    if op == 2:
        return value * 10.0 ** -int(rng.integers(3, 12))
    if op == 3:
        return type(value)(0)
    return value + 1e-3


def mutate(rng: np.random.Generator, kwargs: dict[str, Any]) -> tuple[dict[str, Any], str]:
    """One random mutation of ``kwargs`` (in a deep copy); returns it and a description."""
    kw = copy.deepcopy(kwargs)
    # expand preset names into their dicts sometimes, so nested keys get mutated too
    for key in ("bridge", "vehicle"):
        if isinstance(kw.get(key), str) and rng.random() < 0.5:
            loader = presets.bridge_preset if key == "bridge" else presets.vehicle_preset
            with contextlib.suppress(ValueError):
                kw[key] = loader(kw[key])
    paths = _paths(kw)
    op = rng.choice(
        ["bad", "neighbour", "delete", "unknown", "typo", "whole"],
        p=[0.35, 0.25, 0.1, 0.1, 0.1, 0.1],
    )
    path = paths[int(rng.integers(len(paths)))]
    name = ".".join(str(p) for p in path)
    if op == "bad":
        value = BAD_VALUES[int(rng.integers(len(BAD_VALUES)))]
        _set(kw, path, value)
        return kw, f"{name} <- {value!r}"
    if op == "neighbour":
        value = _numeric_neighbour(rng, _get(kw, path))
        _set(kw, path, value)
        return kw, f"{name} <- {value!r}"
    if op == "delete":
        _set(kw, path, MISSING)
        return kw, f"del {name}"
    if op in ("unknown", "typo"):
        parent_path = path[:-1]
        parent = _get(kw, parent_path) if parent_path else kw
        if not isinstance(parent, dict):
            parent, parent_path = kw, ()
        keys = list(parent)
        if op == "typo" and keys:
            k = keys[int(rng.integers(len(keys)))]
            new = _typo(rng, str(k))
            if new in parent:
                new += "_"
            parent[new] = parent.pop(k)
        else:
            new = str(rng.choice(["foo", "speeds", "Speed", "dt_", "mass", "x", "eta"]))
            if new in parent:
                new += "_"
            parent[new] = 1.0
        where = ".".join(str(p) for p in parent_path) or "<top>"
        return kw, f"{op} key {new!r} in {where}"
    # replace a whole top-level entry by a wrong thing
    top = list(kw)[int(rng.integers(len(kw)))]
    wrong: list[Any] = [5, "nope", [1, 2], {"a": 1}, None, math.nan]
    value = wrong[int(rng.integers(len(wrong)))]
    kw[top] = value
    return kw, f"{top} <- {value!r}"


#: the required keys of a traffic entry (deleting ``acceleration`` leaves a valid entry)
_TRAFFIC_REQUIRED = ("vehicle", "position", "speed")
_TRAFFIC_NUMBERS = ("position", "speed", "acceleration")


#: values no traffic entry takes: as its vehicle, as a number (m, m/s, m/s^2)
_BAD_VEHICLES: tuple[Any, ...] = ("foton-dumpr", 5, [], None, math.nan, {"axles": []}, b"x")
_BAD_NUMBERS: tuple[Any, ...] = (
    math.nan,
    math.inf,
    -math.inf,
    np.float64(math.nan),
    10**400,
    1j,
    True,
    None,
    "abc",
    "",
    [],
    [1.0, 2.0],
    {},
    {"x": 1},
    np.array([1.0, 2.0]),
    object(),
    b"bytes",
    {1, 2},
)


def _traffic_fault(rng: np.random.Generator, entries: list[Any], i: int) -> str:
    """Break entry ``i`` of a traffic list in place: a fault every traffic must refuse."""
    entry = entries[i]
    if not isinstance(entry, dict) or not entry:  # broken before: break it another way
        entries[i] = "an entry"
        return f"traffic[{i}] <- 'an entry'"
    op = str(
        rng.choice(
            ["bad", "out", "delete", "unknown", "typo", "entry", "zero", "gone", "brake", "axles"]
        )
    )
    if op == "bad":  # a wrong type or a non-finite number at a key
        key = str(rng.choice(list(entry)))
        bad = _BAD_VEHICLES if key == "vehicle" else _BAD_NUMBERS
        value = bad[int(rng.integers(len(bad)))]
        entry[key] = value
        return f"traffic[{i}].{key} <- {value!r}"
    if op == "out":  # a number far outside its range
        key = str(rng.choice(_TRAFFIC_NUMBERS))
        value = float(rng.choice([-1.0, 1.0])) * 10.0 ** int(rng.integers(5, 12))
        entry[key] = value
        return f"traffic[{i}].{key} <- {value!r}"
    if op == "delete":
        key = str(rng.choice([k for k in _TRAFFIC_REQUIRED if k in entry]))
        del entry[key]
        return f"del traffic[{i}].{key}"
    if op in ("unknown", "typo"):
        if op == "unknown":
            entry["direction"] = -1
            return f"unknown key 'direction' in traffic[{i}]"
        key = str(rng.choice(list(entry)))
        new = _typo(rng, key)
        while new in entry or new in _TRAFFIC_NUMBERS:  # a swap of equal letters, say
            new += "_"
        entry[new] = entry.pop(key)
        return f"typo key {new!r} in traffic[{i}]"
    if op == "entry":  # not a table
        value = [5, "foton-dumper", [1, 2], None, math.nan][int(rng.integers(5))]
        entries[i] = value
        return f"traffic[{i}] <- {value!r}"
    if op == "zero":
        entry["speed"] = 0.0
        return f"traffic[{i}].speed <- 0.0"
    speed = entry.get("speed")  # a number, unless an earlier mutation broke it
    if isinstance(speed, bool) or not isinstance(speed, int | float) or not abs(speed) < 100:
        speed = entry["speed"] = 10.0
    if op == "gone":  # its rear axle already past the end it drives towards
        entry["position"] = 1e3 if speed > 0 else -1e3
        return f"traffic[{i}].position <- {entry['position']!r}"
    if op == "brake":  # stops before the deck
        entry["position"] = -50.0 if speed > 0 else 1000.0
        entry["speed"], entry["acceleration"] = speed, -10.0
        return f"traffic[{i}] brakes to rest before the deck"
    entries.extend([{"vehicle": "five-axle-semitrailer", "position": -5.0, "speed": 10.0}] * 21)
    return "traffic: more than 100 axles"


def mutate_traffic(rng: np.random.Generator, kwargs: dict[str, Any]) -> tuple[dict[str, Any], str]:
    """One random mutation of ``simulate(traffic=...)`` keywords (in a deep copy).

    Mostly a fault of one entry (:func:`_traffic_fault`: a bad or far out-of-range value, a
    required key deleted, an unknown key or a typo, an entry that is not a table, a zero speed,
    a vehicle that never reaches the deck, more than 100 axles), or a whole traffic list of the
    wrong kind; else a mutation of the other keywords (:func:`mutate`). Returns the keywords and
    a description.
    """
    kw = copy.deepcopy(kwargs)
    r = rng.random()
    if r < 0.1:
        value = [[], {}, "foton-dumper", 5, [[]]][int(rng.integers(5))]
        kw["traffic"] = value
        return kw, f"traffic <- {value!r}"
    entries = kw.get("traffic")
    if r < 0.8 and isinstance(entries, list) and entries:
        return kw, _traffic_fault(rng, entries, int(rng.integers(len(entries))))
    rest = {k: v for k, v in kw.items() if k != "traffic"}
    rest, what = mutate(rng, rest)  # the others (the entries' long-run numbers left alone)
    return {**rest, "traffic": entries}, what
