"""Checks of the envs' keyword arguments that are not config keys: reset options, render mode.

The v0 ids take no reset options (``reset_mask`` in the vector env); the v1 ids pin an
episode's road class, payload level and initial speed with them (:func:`reset_pins`).
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np

from vbi_env.errors import fail

__all__ = ["OPTION_KEYS", "check_options", "check_render_mode", "reset_pins"]


def check_render_mode(render_mode: Any, allowed: Sequence[str]) -> None:
    """``render_mode`` must be None or one of ``allowed`` (else ConfigError naming it)."""
    if render_mode is not None and render_mode not in allowed:
        fail("render_mode", render_mode, f"must be None or one of {', '.join(map(repr, allowed))}")


def check_options(options: Any, allowed: Sequence[str] = ()) -> None:
    """``reset`` options must be None or a dict of the ``allowed`` keys (else ValueError)."""
    if options is None:
        return
    if not isinstance(options, dict):
        raise ValueError(f"options = {options!r} is not allowed: must be a dict or None")
    unknown = sorted(set(options) - set(allowed))
    if unknown:
        raise ValueError(
            f"options key(s) {unknown!r} not allowed: "
            + (f"valid keys: {', '.join(allowed)}" if allowed else "this env takes no options")
        )


#: The reset options of the v1 ids (they pin an episode's draws).
OPTION_KEYS: tuple[str, ...] = ("road", "payload", "initial_speed")


def _is_number(value: Any) -> bool:
    """Tell whether ``value`` is a real number (not a bool) a float holds (a huge int is not)."""
    if isinstance(value, bool) or not isinstance(value, int | float | np.floating | np.integer):
        return False
    try:
        float(value)
    except OverflowError:
        return False
    return True


def _one(value: Any) -> Any:
    """Read a 0-d array as the one value it holds, as everywhere in the package."""
    return value.item() if isinstance(value, np.ndarray) and value.ndim == 0 else value


def reset_pins(
    options: dict | None, rows: np.ndarray, config: Any, batch: int, road_classes: Sequence[str]
) -> dict[str, list]:
    """Return the value each reset option pins per reset row (None where not pinned).

    Parameters
    ----------
    options : dict or None
        ``road`` (a class 'smooth', 'A' ... 'H'), ``payload`` (one of ``payload_levels``) and
        ``initial_speed`` (m/s, in [``min_speed``, ``max_speed``]); each a value for every
        reset row or a sequence of one per sub-env (``batch`` entries). None: not pinned.
    rows : numpy.ndarray
        The sub-envs being reset.
    config : vbi_env.envs.actuator_config._ActuatorControlConfig
        The env's config (the payload levels and speed bounds).
    batch : int
        Number of sub-envs.
    road_classes : sequence of str
        The road classes a pin may name (:data:`vbi_env.envs.actuator_config.ROAD_CLASSES`).

    Returns
    -------
    dict
        Option -> list (one per reset row): the class letter, the payload level's index, the
        speed (m/s), or None.

    Raises
    ------
    ValueError
        A value that is not allowed, or a sequence of the wrong length (the message names the
        option, the value and what is allowed).
    """
    out: dict[str, list] = {k: [None] * len(rows) for k in OPTION_KEYS}
    if not options:
        return out
    classes = tuple(road_classes)
    levels = np.asarray(config.payload_levels)
    for key, value in options.items():
        value = _one(value)
        if isinstance(value, list | tuple | np.ndarray):
            if len(value) != batch:
                raise ValueError(
                    f"options[{key!r}] = {value!r} is not allowed: a sequence needs one value "
                    f"per sub-env ({batch})"
                )
            values = [value[int(r)] for r in rows]
        else:
            values = [value] * len(rows)
        name = f"options[{key!r}]"
        for j, v in enumerate(values):
            v = _one(v)
            if v is None:
                continue
            if key == "road":
                if not isinstance(v, str) or v not in classes:
                    raise ValueError(
                        f"{name} = {v!r} is not allowed: must be one of "
                        f"{', '.join(map(repr, classes))}"
                    )
            elif key == "payload":
                match = np.flatnonzero(levels == v) if _is_number(v) else np.zeros(0)
                if not match.size:
                    raise ValueError(
                        f"{name} = {v!r} is not allowed: must be one of payload_levels = "
                        f"{list(config.payload_levels)}"
                    )
                v = int(match[0])
            else:
                if not _is_number(v) or not config.min_speed <= float(v) <= config.max_speed:
                    raise ValueError(
                        f"{name} = {v!r} is not allowed: must be a speed in [min_speed, "
                        f"max_speed] = [{config.min_speed:g}, {config.max_speed:g}] m/s"
                    )
                v = float(v)
            out[key][j] = v
    return out
