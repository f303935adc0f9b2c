"""One declaration per config key, and the one generic validation pass over the declarations.

Every config key of the package (bridge, vehicle, road, solver, scenario, the envs' keys and
the study's) is a field of a frozen dataclass declared with :func:`param`: its default, its
unit, what is allowed (a range, choices, a type) and a one-line doc, in one place. From the
declarations come

- the validation: :func:`validate_declared` checks every declared key of a table (the given
  value, else the default) in declaration order, raising
  :class:`~vbi_env.errors.ConfigError` named ``<table>.<key>``; each config class then adds
  its cross-field rules (written out in its ``coerce``);
- the defaults (:func:`defaults_of`), the key lists (:func:`keys_of`) and unknown-key checks;
- the plain (TOML/JSON) form of a config (:func:`config_to_dict`);
- the key tables of ``docs/envs.md`` (:func:`describe`, used by
  ``scripts/make_config_docs.py``; a test fails when the committed tables differ).

Adding a key
------------
Add one field to the dataclass::

    max_jerk: float = param(10.0, unit="m/s^3", low=0.0, low_open=True,
                            doc="largest rate of change of the longitudinal acceleration")

and, if the class builds itself with :func:`coerce_declared` (or passes the key through
:func:`validate_declared`), nothing else: the key is accepted, checked, defaulted, written back
by :func:`config_to_dict` and documented. Then run ``python scripts/make_config_docs.py``. A
range shared by several keys (a stiffness, a mass) is one :class:`~vbi_env.config.ranges.Range`
in :data:`~vbi_env.config.ranges.RANGES`, named with ``within=RANGES["..."]``.

Adding a sub-table
------------------
Declare a frozen dataclass of :func:`param` fields whose ``coerce`` is
:func:`coerce_declared` (see :class:`~vbi_env.config.bridge.LinkSlabConfig`), and add one field
for it to the parent: ``body: BodyConfig | None = param(None, unit=NO_UNIT, check=BodyConfig.coerce,
allowed="a table of body keys", doc="...")``. Cross-field rules that involve the new table go in
the parent's ``coerce``, after the generic pass.

A key whose check needs other keys (a list with one item per span) is declared with
``kind="rule"``: it is documented and defaulted like any other, and its class checks it
explicitly.
"""

from __future__ import annotations

import copy
import dataclasses
import json
import math
from collections.abc import Callable, Iterable, Mapping
from dataclasses import dataclass, field, fields, is_dataclass
from typing import Any

import numpy as np

from vbi_env.config.ranges import Range
from vbi_env.errors import (
    check_choice,
    check_flag,
    check_int,
    check_keys,
    check_real,
    check_text,
    fail,
)

__all__ = [
    "NO_UNIT",
    "REQUIRED",
    "Param",
    "check_declared",
    "coerce_declared",
    "config_to_dict",
    "declared",
    "defaults_of",
    "describe",
    "flatten",
    "generic",
    "getter",
    "inherit",
    "keys_of",
    "param",
    "param_of",
    "per_item",
    "validate_declared",
]


class _Required:
    """The default of a key that must be given."""

    def __repr__(self) -> str:
        return "required"

    def __deepcopy__(self, memo: dict) -> _Required:
        return self


#: Default of a key that must be given.
REQUIRED: Any = _Required()
#: Unit of a dimensionless number or of a non-numeric setting (a name, a choice, a table).
NO_UNIT = "-"

KINDS = ("real", "int", "choice", "flag", "text", "rule")


@dataclass(frozen=True)
class Param:
    """The declaration of one config key.

    Attributes
    ----------
    doc : str
        One line: what the key sets.
    default : Any
        The plain (TOML/JSON-style) default; :data:`REQUIRED` when it must be given.
    unit : str
        SI unit, or :data:`NO_UNIT`.
    kind : str
        ``"real"``, ``"int"``, ``"choice"``, ``"flag"``, ``"text"`` or ``"rule"`` (checked by
        ``check`` or by its class's explicit rules).
    low, high, low_open, high_open, allow_inf
        The range of a number (``allow_inf``: ``inf`` too).
    choices : tuple
        The allowed values of a ``"choice"``.
    optional : bool
        ``None`` is accepted (and kept).
    check : callable or None
        ``check(path, value) -> value`` for a key no generic kind describes.
    allowed : str
        What is allowed, for the docs, where the kind cannot say it.
    key : str
        The config key where it is not the attribute name (``"class"``).
    shown_default : str
        The default as the docs show it, where its value alone says too little.
    omit_default : bool
        Left out of :func:`config_to_dict` while at its default: a key added to a frozen
        config keeps the canonical form (and the config hashes of published tables) of every
        config that does not use it.
    """

    doc: str
    default: Any = REQUIRED
    unit: str = NO_UNIT
    kind: str = "real"
    low: float | None = None
    high: float | None = None
    low_open: bool = False
    high_open: bool = False
    allow_inf: bool = False
    choices: tuple[Any, ...] = ()
    optional: bool = False
    check: Callable[[str, Any], Any] | None = None
    allowed: str = ""
    key: str = ""
    shown_default: str = ""
    numpy_bool: bool = True
    omit_default: bool = False

    def __post_init__(self) -> None:
        """Refuse a declaration without a kind, a doc or a unit."""
        if self.kind not in KINDS:
            raise TypeError(f"unknown kind {self.kind!r}; use one of {KINDS}")
        if not self.doc or not self.unit:
            raise TypeError("a key needs a doc and a unit (NO_UNIT when it has none)")

    @property
    def unit_text(self) -> str:
        """The unit as error messages show it (empty when dimensionless)."""
        return "" if self.unit == NO_UNIT else self.unit

    def check_number(self, path: str, value: Any) -> Any:
        """One number (of a list too) against the declared range."""
        if self.kind == "int":
            low = None if self.low is None else int(self.low)
            high = None if self.high is None else int(self.high)
            return check_int(path, value, low=low, high=high)
        return check_real(
            path,
            value,
            low=self.low,
            high=self.high,
            low_open=self.low_open,
            high_open=self.high_open,
            allow_inf=self.allow_inf,
            unit=self.unit_text,
        )

    def validate(self, path: str, value: Any) -> Any:
        """Return the checked value of the key, or raise a :class:`~vbi_env.errors.ConfigError`."""
        if value is None and self.optional:
            return None
        if self.check is not None:
            return self.check(path, value)
        if self.kind in ("real", "int"):
            return self.check_number(path, value)
        if self.kind == "choice":
            return check_choice(path, value, self.choices)
        if self.kind == "flag":
            return check_flag(path, value, numpy_bool=self.numpy_bool)
        if self.kind == "text":
            return check_text(path, value)
        return value  # "rule": the class checks it

    @property
    def checked_here(self) -> bool:
        """The generic pass checks the key (else its class does, by an explicit rule)."""
        return self.kind != "rule" or self.check is not None

    # ------------------------------------------------------------------ docs
    def describe_allowed(self) -> str:
        """Describe what is allowed, in words (the docs' column)."""
        text = self.allowed or self._allowed_from_kind()
        # an explicit text of a ranged key names its range as {range}: written once, in RANGES
        text = text.replace("{range}", self._interval())
        if self.optional and "None" not in text:
            text = f"{text}, or None"
        return text

    def _interval(self) -> str:
        """Return the declared range as an interval, e.g. ``[0.001, 5000]`` or ``(0, inf)``."""
        lo = "-inf" if self.low is None else f"{self.low:g}"
        hi = "inf" if self.high is None else f"{self.high:g}"
        return (
            f"{'(' if self.low_open or self.low is None else '['}{lo}, "
            f"{hi}{')' if self.high_open or self.high is None else ']'}"
        )

    def _allowed_from_kind(self) -> str:
        if self.kind in ("real", "int"):
            if self.low is None and self.high is None:
                return "any integer" if self.kind == "int" else "any real number"
            text = self._interval()
            if self.kind == "int":
                if self.high is None:
                    return f"an integer >= {int(self.low)}"
                text = f"an integer in [{int(self.low)}, {int(self.high)}]"
            if self.allow_inf and self.high is not None:
                text += " or inf"
            return text
        if self.kind == "choice":
            return ", ".join(repr(c) for c in self.choices)
        if self.kind == "flag":
            return "True, False"
        if self.kind == "text":
            return "a string"
        raise TypeError(f"key declared with kind 'rule' needs allowed=...: {self.doc!r}")

    def describe_default(self) -> str:
        """Describe the default, in words (the docs' column)."""
        if self.shown_default:
            return self.shown_default
        return "required" if self.default is REQUIRED else format_value(self.default)


def format_value(value: Any) -> str:
    """Format a value as the docs show it (Python literals; floats to 6 significant digits)."""
    if isinstance(value, str):
        return json.dumps(value)
    if isinstance(value, bool) or value is None:
        return repr(value)
    if isinstance(value, float):
        if math.isinf(value):
            return "inf"
        text = repr(value)
        return text if len(text) <= 8 else f"{value:.6g}"
    if isinstance(value, list | tuple):
        return "[" + ", ".join(format_value(v) for v in value) + "]"
    if isinstance(value, Mapping):
        return "{" + ", ".join(f"{k}: {format_value(v)}" for k, v in value.items()) + "}"
    return repr(value)


# --------------------------------------------------------------------------------------------
# declaring
# --------------------------------------------------------------------------------------------


def param(
    default: Any = REQUIRED,
    *,
    doc: str,
    unit: str = NO_UNIT,
    within: Range | None = None,
    dataclass_default: bool = True,
    factory: Callable[[], Any] | None = None,
    **options: Any,
) -> Any:
    """Declare a config key: a dataclass field carrying its :class:`Param`.

    Parameters
    ----------
    default : Any
        The plain default (:data:`REQUIRED`: the key must be given).
    doc : str
        One line: what the key sets.
    unit : str
        SI unit, or :data:`NO_UNIT` (dimensionless or not a number).
    within : Range, optional
        A shared range of :data:`~vbi_env.config.ranges.RANGES`: sets ``low``, ``high``
        and ``unit``.
    dataclass_default : bool
        Give the dataclass field the default too (False where the field holds the validated
        object, e.g. a ``BridgeConfig`` built from the default preset name, or where a
        required field follows).
    factory : callable, optional
        Builds the dataclass field's default (a sub-table's config object), where the plain
        default is a table the ``check`` turns into that object.
    **options
        The other :class:`Param` attributes (``kind``, ``low``, ``high``, ``choices``,
        ``optional``, ``check``, ``allowed``, ``key``, ...).

    Returns
    -------
    dataclasses.Field
        The field to assign in the class body.
    """
    if within is not None:
        options.setdefault("low", within.low)
        options.setdefault("high", within.high)
        unit = within.unit
    if "choices" in options:
        options.setdefault("kind", "choice")
        options["choices"] = tuple(options["choices"])
    p = Param(doc=doc, default=default, unit=unit, **options)
    return _field(p, dataclass_default, factory)


def _field(p: Param, dataclass_default: bool, factory: Callable[[], Any] | None = None) -> Any:
    metadata: dict[str, Any] = {"param": p}
    if p.key:
        metadata["key"] = p.key
    if factory is not None:
        return field(default_factory=factory, metadata=metadata)
    if not dataclass_default or p.default is REQUIRED:
        return field(metadata=metadata)
    if isinstance(p.default, list | dict | set):
        value = p.default
        return field(default_factory=lambda: copy.deepcopy(value), metadata=metadata)
    return field(default=p.default, metadata=metadata)


def inherit(cls: type, name: str, *, dataclass_default: bool = True, **changes: Any) -> Any:
    """Return the declaration of ``cls.name`` with ``changes`` (e.g. another default), as a field.

    A subclass that only changes a key's default (a control task's ``road``) re-declares it
    with ``road: Any = inherit(CrossingConfig, "road", default="A")``: its unit, range and doc
    stay in the one declaration.
    """
    if "default" in changes:  # a shown default describes the old default
        changes.setdefault("shown_default", "")
    return _field(dataclasses.replace(param_of(cls, name), **changes), dataclass_default)


def flatten(table: type, doc: str) -> Any:
    """Return a field holding a whole config table whose keys are given at the parent's level.

    The envs take the solver keys (``dt``, ``integrator``, ...) directly:
    ``solver: SolverConfig = flatten(SolverConfig, "...")``; the table's ``coerce`` checks
    them.
    """
    return field(metadata={"flatten": table, "doc": doc})


# --------------------------------------------------------------------------------------------
# reading the declarations
# --------------------------------------------------------------------------------------------


@dataclass(frozen=True)
class Declared:
    """One declared key of a class: attribute ``name``, config ``key`` and its :class:`Param`."""

    name: str
    key: str
    param: Param


def declared(cls: type) -> list[Declared]:
    """Return the declared keys of a config class, in declaration order (flattened tables aside)."""
    out = []
    for f in fields(cls):
        p = f.metadata.get("param")
        if p is not None:
            out.append(Declared(f.name, f.metadata.get("key", f.name), p))
    return out


def flattened(cls: type) -> list[tuple[str, type]]:
    """``(attribute, table class)`` of the tables whose keys are given at ``cls``'s level."""
    return [(f.name, f.metadata["flatten"]) for f in fields(cls) if "flatten" in f.metadata]


def param_of(cls: type, name: str) -> Param:
    """Return the declaration of attribute ``name`` of ``cls``."""
    for f in fields(cls):
        if f.name == name and "param" in f.metadata:
            return f.metadata["param"]
    raise KeyError(f"{cls.__name__} declares no key {name!r}")


def keys_of(cls: type) -> list[str]:
    """Every config key of ``cls``: its own, then those of its flattened tables."""
    keys = [d.key for d in declared(cls)]
    for _, table in flattened(cls):
        keys.extend(keys_of(table))
    return keys


def defaults_of(cls: type) -> dict[str, Any]:
    """Every key with a default and its plain default value (fresh copies)."""
    out = {
        d.key: copy.deepcopy(d.param.default)
        for d in declared(cls)
        if d.param.default is not REQUIRED
    }
    for _, table in flattened(cls):
        out.update(defaults_of(table))
    return out


def generic(cls: type, *, exclude: tuple[str, ...] = ()) -> tuple[str, ...]:
    """Return the attributes the generic pass checks.

    These are every key but the ``kind="rule"`` keys without a ``check``, and ``exclude``: a key
    declared later is in it without any other change.
    """
    return tuple(d.name for d in declared(cls) if d.param.checked_here and d.name not in exclude)


def check_declared(cls: type, name: str, value: Any, path: str) -> Any:
    """``value`` of key ``name`` of the table at ``path``, checked by its declaration."""
    p = param_of(cls, name)
    return p.validate(f"{path}.{p.key or name}", value)


def getter(cls: type, data: Mapping[str, Any], path: str) -> Callable[[str], Any]:
    """Return ``get(name)``: the given value of key ``name`` (else its default), checked.

    Each value is checked by its declaration; for classes whose rules need the keys one at a
    time, in their own order.
    """

    def get(name: str) -> Any:
        p = param_of(cls, name)
        key = p.key or name
        return p.validate(f"{path}.{key}", data.get(key, p.default))

    return get


def validate_declared(
    cls: type,
    data: Mapping[str, Any],
    path: str,
    *,
    names: tuple[str, ...] | None = None,
) -> dict[str, Any]:
    """Run the generic pass: check each declared key's value (given, else its default).

    Parameters
    ----------
    cls : type
        The config class.
    data : Mapping
        The given settings (unknown keys already rejected).
    path : str
        Name of the table, for the messages (``<path>.<key>``).
    names : tuple of str, optional
        Check only these attributes (default: every declared key).

    Returns
    -------
    dict
        Attribute name -> checked value, in declaration order. Keys declared with
        ``kind="rule"`` and no ``check`` are returned as given, for the class's own rules.
    """
    out: dict[str, Any] = {}
    missing = [
        d.key
        for d in declared(cls)
        if d.param.default is REQUIRED and d.key not in data and (names is None or d.name in names)
    ]
    if missing:
        fail(path, dict(data), f"missing key(s) {', '.join(missing)}")
    for d in declared(cls):
        if names is not None and d.name not in names:
            continue
        value = data.get(d.key, d.param.default)
        out[d.name] = d.param.validate(f"{path}.{d.key}", value)
    return out


def coerce_declared(cls: type, data: Any, path: str) -> Any:
    """Build ``cls`` from a mapping by the generic pass alone (a table with no cross rules)."""
    if isinstance(data, cls):
        return data
    check_keys(data, keys_of(cls), path)
    return cls(**validate_declared(cls, data, path))


def config_to_dict(obj: Any) -> Any:
    """Return a plain (TOML/JSON-friendly) representation of a config object."""
    if is_dataclass(obj):
        out = {}
        for f in fields(obj):
            key = f.metadata.get("key", f.name)
            value = config_to_dict(getattr(obj, f.name))
            declared = f.metadata.get("param")
            omitted = declared is not None and declared.omit_default
            if omitted and value == config_to_dict(declared.default):
                continue
            out[key] = value
        return out
    if isinstance(obj, tuple | list):
        return [config_to_dict(v) for v in obj]
    return obj


def per_item(path: str, value: Any, n: int, check) -> tuple[float, ...]:
    """Broadcast a scalar to ``n`` items, or take a list of exactly ``n`` items; check each.

    The list form of a per-span (or per-axle) key: ``check(path, item)`` checks each item.
    """
    if isinstance(value, str | bytes | Mapping) or not isinstance(value, Iterable):
        return tuple(check(path, value) for _ in range(n))
    if isinstance(value, np.ndarray) and value.ndim == 0:
        return tuple(check(path, value[()]) for _ in range(n))
    items = list(value)
    if len(items) != n:
        fail(path, value, f"must be a number or a list of {n} numbers (one per span)")
    return tuple(check(f"{path}[{i}]", v) for i, v in enumerate(items))


# --------------------------------------------------------------------------------------------
# docs
# --------------------------------------------------------------------------------------------


@dataclass(frozen=True)
class Row:
    """One row of a key table: key, default, unit, allowed values, doc."""

    key: str
    default: str
    unit: str
    allowed: str
    doc: str


def describe(cls: type, *, skip: tuple[str, ...] = ()) -> list[Row]:
    """Return the key table of a config class (flattened tables' keys after its own)."""
    rows = [
        Row(
            d.key,
            d.param.describe_default(),
            d.param.unit,
            d.param.describe_allowed(),
            d.param.doc,
        )
        for d in declared(cls)
        if d.key not in skip
    ]
    for _, table in flattened(cls):
        rows.extend(describe(table, skip=skip))
    return rows
