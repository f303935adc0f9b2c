"""The ``[env]`` table of a study: its checks and how overrides merge over a base.

The ``[env]`` table holds ``vbi/Crossing-v0`` keys (plain values, as in TOML) except those the
study sets per cell (the speed, the road's roughness and convention) and those a study cannot
use; :func:`merge_env` lays a table over a preset's, :func:`check_env` refuses what the study
would not run.
"""

from __future__ import annotations

import copy
import warnings
from collections.abc import Mapping
from typing import Any

from vbi_env.config import RoadConfig, check_quantity
from vbi_env.config.declare import keys_of
from vbi_env.config.platoon import is_platoon
from vbi_env.config.rigid_vehicle import is_rigid
from vbi_env.core import DtWarning, RoadModel, build_model, plan_crossing
from vbi_env.core.plan import check_monitors
from vbi_env.envs.config import CrossingConfig
from vbi_env.errors import ConfigError, check_keys, fail

__all__ = ["CELL_ROAD_KEYS", "check_env", "check_env_cells", "crossing_defaults", "merge_env"]

#: env keys the study sets per cell (not allowed in ``[env]``).
CELL_ENV_KEYS = ("speed",)
CELL_ROAD_KEYS = ("gd", "class", "class_value", "convention")
#: env keys a study cannot use (every crossing must run to its end).
FORBIDDEN_ENV_KEYS = ("max_episode_time",)


def crossing_defaults() -> dict[str, Any]:
    """Every ``vbi/Crossing-v0`` key with its default."""
    return CrossingConfig.default_config()


def road_template_keys() -> list[str]:
    """Return the road keys a study's ``[env.road]`` may set (not those set per cell)."""
    return [k for k in keys_of(RoadConfig) if k not in CELL_ROAD_KEYS]


def merge_env(base: Mapping[str, Any], over: Mapping[str, Any]) -> dict[str, Any]:
    """Merge env overrides over a base.

    Nested tables (``road``, ``bridge``, ``vehicle`` as dicts) are merged one level deep; a
    vehicle of another kind (a platoon, a rigid-body vehicle over an independent-axle one or
    the reverse, docs/model.md §6) replaces the base's.
    """
    out = copy.deepcopy(dict(base))
    if not isinstance(over, Mapping):
        fail("env", over, "expected a table (dict) of vbi/Crossing-v0 keys")
    for key, value in over.items():
        if key == "vehicle" and _other_kind(out.get(key), value):
            out[key] = copy.deepcopy(value)
        elif isinstance(value, Mapping) and isinstance(out.get(key), Mapping):
            out[key] = {**out[key], **copy.deepcopy(dict(value))}
        else:
            out[key] = copy.deepcopy(value)
    return out


def _other_kind(base: Any, over: Any) -> bool:
    """Tell whether vehicle setting ``over`` is of another kind than ``base`` (or a platoon).

    The kinds: a platoon, a rigid-body vehicle, an independent-axle vehicle; ``None`` (the
    default truck) is an independent-axle one.
    """
    if is_platoon(over) or is_platoon(base):
        return True
    return base is not None and is_rigid(base, "env.vehicle") != is_rigid(over, "env.vehicle")


def check_env(env: Mapping[str, Any], path: str) -> dict[str, Any]:
    """Check the env overrides: known Crossing-v0 keys, minus those the study sets per cell."""
    defaults = crossing_defaults()
    check_keys(env, list(defaults), path)
    if "dt" in env:  # read by StudyConfig.dt before the cells are validated
        check_quantity(f"{path}.dt", env["dt"], "dt")
    for key in CELL_ENV_KEYS:
        if key in env:
            raise ConfigError(
                f"{path}.{key} = {env[key]!r} is not allowed: the study sets the speed of each "
                "cell; use study.speeds (m/s, or strings such as '10 km/h')"
            )
    for key in FORBIDDEN_ENV_KEYS:
        if key in env and env[key] is not None:
            fail(f"{path}.{key}", env[key], "must not be set in a study (every crossing is run)")
    road = env.get("road")
    if road is not None:
        if not isinstance(road, Mapping):
            fail(
                f"{path}.road",
                road,
                "must be a table of road template keys (harmonics, band, waviness, "
                "patch_length); the roughness comes from study.levels",
            )
        for key in CELL_ROAD_KEYS:
            if key in road:
                where = "study.conventions" if key == "convention" else "study.levels"
                raise ConfigError(
                    f"{path}.road.{key} = {road[key]!r} is not allowed: the study sets it per "
                    f"cell; use {where}"
                )
        check_keys(road, road_template_keys(), f"{path}.road")
    return copy.deepcopy(dict(env))


def check_env_cells(config: Any, path: str) -> None:
    """Build every cell's env config and plan its crossing, refusing what would not run.

    Parameters
    ----------
    config : StudyConfig
        The study (its cells, ``env_kwargs``, profiles and chunk size).
    path : str
        Name of the config, for the messages.

    Raises
    ------
    ConfigError
        A monitor where the DAF is undefined, dt against the model, a cell's step count or
        road table (the env's name in the message replaced by ``<path>.env``).
    """
    model = None
    batch = min(config.profiles, config.chunk_size or 100)
    for conv, _, gd, _, v in config.cells:
        try:
            cfg = CrossingConfig.from_kwargs(**config.env_kwargs(conv, gd, v))
            if model is None:  # bridge, vehicle, solver and monitors are the same per cell
                model = build_model(cfg.bridge, cfg.vehicle, cfg.solver, cfg.monitor)
                check_monitors(model, f"{path}.env")
            # the crossing plan's refusals (steps, road table); the runs' envs give the
            # time-step warning, so it is not given twice here
            with warnings.catch_warnings():
                warnings.simplefilter("ignore", DtWarning)
                plan_crossing(
                    model,
                    RoadModel(cfg.road),
                    speed=v,
                    approach_length=cfg.approach_length,
                    tail_time=cfg.tail_time,
                    batch=batch,
                    path=f"{path}.env",
                )
        except ConfigError as err:
            msg = str(err).replace("vbi/Crossing-v0", f"{path}.env")
            raise ConfigError(msg) from None
