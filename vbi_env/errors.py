"""The package's configuration error and the primitive checks every validation is built from.

A bad value raises :class:`ConfigError` (a ``ValueError``) in one wording,
``<key> = <value> is not allowed: <what is allowed>``, and an unknown key names the nearest
valid one (:class:`UnknownKeyError`, also a ``TypeError``). A public name that was renamed
stays importable under its former name, with a ``DeprecationWarning``
(:func:`deprecated_aliases`). This module is the bottom layer: it imports nothing of the
package, so the presets, the config declarations (:mod:`vbi_env.config`) and every layer above
can use it.
"""

from __future__ import annotations

import difflib
import math
import warnings
from collections.abc import Callable, Iterable, Mapping, Sequence
from typing import Any

import numpy as np

__all__ = [
    "ConfigError",
    "UnknownKeyError",
    "check_choice",
    "check_flag",
    "check_int",
    "check_keys",
    "check_nonnegative",
    "check_positive",
    "check_real",
    "check_sequence",
    "check_text",
    "deprecated_aliases",
    "fail",
]


class ConfigError(ValueError):
    """Invalid configuration: the message names the field, the value and what is allowed."""


class UnknownKeyError(ConfigError, TypeError):
    """An unknown config key: a :class:`ConfigError` that is also a ``TypeError``.

    A key of an env id is a keyword of ``gymnasium.make``, so an unknown one is refused as
    Python refuses an unknown keyword argument: the message ends with
    ``(unexpected keyword argument '<key>')``. Clients that pass optional keywords and drop
    them on that ``TypeError`` (torchrl's ``GymEnv`` passes ``frameskip``) then work unchanged;
    ``except ConfigError`` / ``except ValueError`` still catch it.

    ``gymnasium.make`` re-raises a ``TypeError`` of the env's constructor as
    ``type(err)(message + " was raised from the environment creator ...")``, so this class
    takes the message as its only argument.
    """


def fail(path: str, value: Any, allowed: str) -> None:
    """Raise a :class:`ConfigError` in the package's standard wording.

    Parameters
    ----------
    path : str
        Dotted name of the setting, e.g. ``"bridge.damping.ratio"``.
    value : Any
        The offending value (shown with ``repr``).
    allowed : str
        What is allowed instead.
    """
    raise ConfigError(f"{path} = {value!r} is not allowed: {allowed}")


def check_keys(data: Mapping[str, Any], allowed: Iterable[str], path: str) -> None:
    """Reject unknown keys, suggesting the nearest valid one.

    Parameters
    ----------
    data : Mapping
        The settings given.
    allowed : Iterable of str
        The valid keys.
    path : str
        Name of the table, for the message.

    Raises
    ------
    ConfigError
        If ``data`` is not a mapping.
    UnknownKeyError
        If a key is not in ``allowed`` (a ``ConfigError`` and a ``TypeError``, whose message
        says ``unexpected keyword argument '<key>'``).
    """
    if not isinstance(data, Mapping):
        fail(path, data, "expected a mapping (dict) of settings")
    allowed = list(allowed)
    for key in data:
        if key not in allowed:
            near = difflib.get_close_matches(str(key), allowed, n=1, cutoff=0.5)
            hint = f"; did you mean {near[0]!r}?" if near else ""
            raise UnknownKeyError(
                f"unknown key {key!r} in {path}{hint} Valid keys: {', '.join(sorted(allowed))} "
                f"(unexpected keyword argument {str(key)!r})"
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
    """Check a real number in a range; booleans and non-finite values are rejected.

    With ``allow_inf``, ``+inf`` passes (above ``high`` too: it means "rigid" or "clamped")
    and the message of a value above ``high`` says so.

    Returns
    -------
    float
        The value as a Python float.
    """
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
    if math.isinf(value):
        return value
    if high is not None:
        rng.append(f"{'<' if high_open else '<='} {high:g}")
        if value > high or (high_open and value == high):
            inf_txt = " (or inf)" if allow_inf else ""
            fail(path, value, f"must be {' and '.join(rng)}{inf_txt}{unit_txt}")
    return value


def check_positive(path: str, value: Any, unit: str = "", allow_inf: bool = False) -> float:
    """Check a real number > 0 (``unit`` for the message)."""
    return check_real(path, value, low=0.0, low_open=True, unit=unit, allow_inf=allow_inf)


def check_nonnegative(path: str, value: Any, unit: str = "", allow_inf: bool = False) -> float:
    """Check a real number >= 0 (``unit`` for the message)."""
    return check_real(path, value, low=0.0, unit=unit, allow_inf=allow_inf)


def check_int(path: str, value: Any, *, low: int | None = None, high: int | None = None) -> int:
    """Check an integer (a float with an integer value too) in ``[low, high]``."""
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


def check_flag(path: str, value: Any, *, numpy_bool: bool = True) -> bool:
    """Check ``True`` or ``False`` (a numpy bool too unless ``numpy_bool`` is False)."""
    kinds = bool | np.bool_ if numpy_bool else bool
    if not isinstance(value, kinds):
        fail(path, value, "must be true or false")
    return bool(value)


def check_text(path: str, value: Any) -> str:
    """Check a string."""
    if not isinstance(value, str):
        fail(path, value, "must be a string")
    return value


def check_sequence(path: str, value: Any, *, min_len: int = 0) -> list[Any]:
    """Check a list (any finite iterable but a string, bytes, mapping, set or 0-d array)."""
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


def deprecated_aliases(module: str, aliases: Mapping[str, tuple[str, Any]]) -> Callable[[str], Any]:
    """Return a module ``__getattr__`` that serves renamed names under their former names.

    Reading a former name gives the renamed object and a ``DeprecationWarning`` that names
    the new one; any other missing name raises ``AttributeError`` as usual. The former names
    stay out of the module's ``__all__``.

    Parameters
    ----------
    module : str
        The module's ``__name__``.
    aliases : mapping
        Former name -> (the new name as the warning gives it, the object).

    Returns
    -------
    callable
        The module's ``__getattr__`` (PEP 562): ``__getattr__ = deprecated_aliases(__name__,
        {"ENV_IDS": ("vbi_env.V0_IDS", V0_IDS)})`` at the end of the module.
    """

    def __getattr__(name: str) -> Any:
        try:
            new, value = aliases[name]
        except KeyError:
            raise AttributeError(f"module {module!r} has no attribute {name!r}") from None
        warnings.warn(f"{module}.{name} is deprecated: use {new}", DeprecationWarning, stacklevel=2)
        return value

    return __getattr__
