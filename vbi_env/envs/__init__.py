"""Gymnasium environments over the batched simulation core (docs/model.md §9).

``vbi/Crossing-v0`` (fixed speed), ``vbi/SpeedControl-v0`` (acceleration command) and
``vbi/Braking-v0`` (braking effort), the frozen v0 suite (:data:`V0_IDS`), and the v1 control
tasks ``vbi/SpeedControl-v1`` and ``vbi/Braking-v1`` (:data:`V1_IDS`: a rigid-body truck driven
through its actuator, road class, payload and initial speed varied per episode) and their v2
ids ``vbi/SpeedControl-v2`` and ``vbi/Braking-v2`` (:data:`V2_IDS`: the same with the
speed-floor governor, which releases the brakes at ``min_speed``), each with a
native numpy-batched vector env (``gymnasium.make_vec(...,
vectorization_mode="vector_entry_point")``) and an SB3 adapter
(:func:`vbi_env.envs.sb3.make_sb3_vec_env`). ``import vbi_env`` registers the ids.

Modules, one job each: :mod:`~vbi_env.envs.spec` (the ids and their definitions, registration),
:mod:`~vbi_env.envs.config` (each id's keys), :mod:`~vbi_env.envs.observation` (layout,
scales), :mod:`~vbi_env.envs.actions` (action map and checks), :mod:`~vbi_env.envs.rewards`
(reward terms), :mod:`~vbi_env.envs.task` (the batched scheduler),
:mod:`~vbi_env.envs.guards` (numerical guards), :mod:`~vbi_env.envs.single` (the
``gymnasium.Env``), :mod:`~vbi_env.envs.vector` (the native vector env),
:mod:`~vbi_env.envs.sb3`, :mod:`~vbi_env.envs.render`, and one module per id with its task's
hooks and env classes (:mod:`~vbi_env.envs.crossing`, :mod:`~vbi_env.envs.speed_control`,
:mod:`~vbi_env.envs.braking`). The v1 ids: :mod:`~vbi_env.envs.actuator_config` (keys),
:mod:`~vbi_env.envs.payload_simulators` (one simulator per payload level of
:mod:`~vbi_env.config.payload`), :mod:`~vbi_env.envs.actuator_task` (the scheduler through the
actuator), :mod:`~vbi_env.envs.sub_intervals` (its actuator sub-intervals). Each task's module
declares its versions side by side (v0, v1, v2), with a "Version history" in its docstring.

What a policy reads, without reaching into an env: :class:`ActionMap` (``env.action_map``),
:class:`ObservationLayout` (``env.observation_layout``) and :class:`CrossingGeometry`
(``env.geometry``); through the SB3 adapter ``venv.get_attr("action_map")[0]``.
"""

from __future__ import annotations

from vbi_env.envs.actions import CONTROL_KINDS, ActionMap
from vbi_env.envs.engine import CrossingGeometry
from vbi_env.envs.observation import SPEED_SCALE, ObservationLayout
from vbi_env.envs.spec import (
    ACTUATOR_IDS,
    ENV_DEFINITIONS,
    V0_CONTROL_IDS,
    V0_IDS,
    V1_IDS,
    V2_IDS,
    EnvDefinition,
    env_definition,
    register_envs,
)
from vbi_env.errors import deprecated_aliases

__all__ = [
    "ACTUATOR_IDS",
    "CONTROL_KINDS",
    "ENV_DEFINITIONS",
    "SPEED_SCALE",
    "V0_CONTROL_IDS",
    "V0_IDS",
    "V1_IDS",
    "V2_IDS",
    "ActionMap",
    "CrossingGeometry",
    "EnvDefinition",
    "ObservationLayout",
    "env_definition",
    "register_envs",
]

#: The former names (DeprecationWarning).
__getattr__ = deprecated_aliases(
    __name__,
    {
        "ENV_IDS": ("vbi_env.envs.V0_IDS", V0_IDS),
        "ENV_SPECS": ("vbi_env.envs.ENV_DEFINITIONS", ENV_DEFINITIONS),
        "EnvSpec": ("vbi_env.envs.EnvDefinition", EnvDefinition),
        "env_spec": ("vbi_env.envs.env_definition", env_definition),
    },
)
