"""The environment ids and their definitions, stated once; everything else derives from here.

Each id has one :class:`EnvDefinition`: its config class (which names the id and its keys), the
kind of control its action exerts (:data:`~vbi_env.envs.actions.CONTROL_KINDS`) and the
single and vector entry points that Gymnasium loads. (Gymnasium's own
``gymnasium.envs.registration.EnvSpec``, an env's ``env.spec``, is what Gymnasium registered
from it.) :func:`register_envs` registers every id of :data:`ENV_DEFINITIONS` with Gymnasium
(``import vbi_env`` calls it).

>>> from vbi_env.envs.spec import V0_IDS, V1_IDS, V2_IDS, env_definition
>>> V0_IDS
('vbi/Crossing-v0', 'vbi/SpeedControl-v0', 'vbi/Braking-v0')
>>> V1_IDS
('vbi/SpeedControl-v1', 'vbi/Braking-v1')
>>> V2_IDS
('vbi/SpeedControl-v2', 'vbi/Braking-v2')
>>> env_definition("vbi/Braking-v0").control
'braking'

:data:`V0_IDS` and :data:`V0_CONTROL_IDS` are the frozen v0 suite (the v0 benchmark and its
table enumerate them); :data:`V1_IDS` are the v1 control tasks (rigid-body trucks through their
actuator, docs/model.md §9); :data:`V2_IDS` are the v1 tasks with the speed-floor governor
(``speed_floor = "release"``: at ``min_speed`` the brakes are released and the drive holds the
speed, docs/model.md §9.1), registered beside v1, which stays unchanged;
:data:`ACTUATOR_IDS` are both. :data:`ENV_DEFINITIONS` holds every id, v0, v1 and v2, and
registers them. Former names, kept with a ``DeprecationWarning``: ``ENV_IDS`` (:data:`V0_IDS`),
``ENV_SPECS``, ``EnvSpec``, ``env_spec``.
"""

from __future__ import annotations

import dataclasses

import gymnasium

from vbi_env.envs.actions import CONTROL_KINDS
from vbi_env.envs.actuator_config import (
    BrakingV1Config,
    BrakingV2Config,
    SpeedControlV1Config,
    SpeedControlV2Config,
)
from vbi_env.envs.config import BrakingConfig, CrossingConfig, SpeedControlConfig
from vbi_env.errors import deprecated_aliases

__all__ = [
    "ACTUATOR_IDS",
    "BRAKING_ID",
    "CROSSING_ID",
    "ENV_DEFINITIONS",
    "SPEED_CONTROL_ID",
    "V0_CONTROL_IDS",
    "V0_IDS",
    "V1_IDS",
    "V2_IDS",
    "EnvDefinition",
    "env_definition",
    "register_envs",
]


@dataclasses.dataclass(frozen=True)
class EnvDefinition:
    """What defines one environment id.

    Parameters
    ----------
    config_class : type
        The id's frozen config dataclass (:mod:`vbi_env.envs.config`); it names the id
        (``config_class.env_id``) and its keys.
    control : str
        ``"none"`` (fixed speed), ``"acceleration"``, ``"braking"`` or ``"actuator"`` (the v1
        ids): what the action commands (:class:`~vbi_env.envs.actions.ActionMap`).
    module : str
        The module holding the task and the env classes of the id.
    env_class : str
        Name of the single (``gymnasium.Env``) class in ``module``.
    vector_env_class : str
        Name of the native vector env class in ``module``.
    """

    config_class: type[CrossingConfig]
    control: str
    module: str
    env_class: str
    vector_env_class: str

    def __post_init__(self) -> None:
        """Refuse an unknown control kind, or one the config class disagrees with."""
        if self.control not in CONTROL_KINDS:
            raise ValueError(
                f"control = {self.control!r} is not allowed: must be one of {CONTROL_KINDS}"
            )
        if self.controlled != self.config_class.controlled:
            raise ValueError(
                f"{self.id}: control = {self.control!r} disagrees with "
                f"{self.config_class.__name__}.controlled = {self.config_class.controlled!r}"
            )

    @property
    def id(self) -> str:
        """The Gymnasium id, e.g. ``"vbi/Crossing-v0"``."""
        return self.config_class.env_id

    @property
    def controlled(self) -> bool:
        """True where the action changes the truck's speed."""
        return self.control != "none"

    @property
    def entry_point(self) -> str:
        """Gymnasium's ``entry_point`` (``"module:Class"``) of the single env."""
        return f"{self.module}:{self.env_class}"

    @property
    def vector_entry_point(self) -> str:
        """Gymnasium's ``vector_entry_point`` of the native vector env."""
        return f"{self.module}:{self.vector_env_class}"


#: Every environment id, in the order of the docs.
ENV_DEFINITIONS: dict[str, EnvDefinition] = {
    s.id: s
    for s in (
        EnvDefinition(
            CrossingConfig, "none", "vbi_env.envs.crossing", "CrossingEnv", "CrossingVectorEnv"
        ),
        EnvDefinition(
            SpeedControlConfig,
            "acceleration",
            "vbi_env.envs.speed_control",
            "SpeedControlEnv",
            "SpeedControlVectorEnv",
        ),
        EnvDefinition(
            BrakingConfig, "braking", "vbi_env.envs.braking", "BrakingEnv", "BrakingVectorEnv"
        ),
        EnvDefinition(
            SpeedControlV1Config,
            "actuator",
            "vbi_env.envs.speed_control",
            "SpeedControlV1Env",
            "SpeedControlV1VectorEnv",
        ),
        EnvDefinition(
            BrakingV1Config,
            "actuator",
            "vbi_env.envs.braking",
            "BrakingV1Env",
            "BrakingV1VectorEnv",
        ),
        EnvDefinition(
            SpeedControlV2Config,
            "actuator",
            "vbi_env.envs.speed_control",
            "SpeedControlV2Env",
            "SpeedControlV2VectorEnv",
        ),
        EnvDefinition(
            BrakingV2Config,
            "actuator",
            "vbi_env.envs.braking",
            "BrakingV2Env",
            "BrakingV2VectorEnv",
        ),
    )
}

#: The v1 control tasks (rigid-body trucks through their actuator), in order.
V1_IDS: tuple[str, ...] = (SpeedControlV1Config.env_id, BrakingV1Config.env_id)
#: The v2 control tasks (v1 with the speed-floor governor), in order.
V2_IDS: tuple[str, ...] = (SpeedControlV2Config.env_id, BrakingV2Config.env_id)
#: Every id driving a rigid-body truck through its actuator (v1 and v2), in order.
ACTUATOR_IDS: tuple[str, ...] = tuple(
    i for i, d in ENV_DEFINITIONS.items() if d.control == "actuator"
)
#: The v0 ids (the frozen suite), in order.
V0_IDS: tuple[str, ...] = tuple(i for i in ENV_DEFINITIONS if i not in ACTUATOR_IDS)
#: The id of the fixed-speed crossing.
CROSSING_ID: str = CrossingConfig.env_id
#: The id of the speed-control task.
SPEED_CONTROL_ID: str = SpeedControlConfig.env_id
#: The id of the braking task.
BRAKING_ID: str = BrakingConfig.env_id
#: The v0 ids whose action changes the truck's speed.
V0_CONTROL_IDS: tuple[str, ...] = tuple(i for i in V0_IDS if ENV_DEFINITIONS[i].controlled)


def env_definition(env_id: str) -> EnvDefinition:
    """Return the :class:`EnvDefinition` of ``env_id``.

    Parameters
    ----------
    env_id : str
        A vbi_env id, a key of :data:`ENV_DEFINITIONS` (e.g. ``"vbi/Crossing-v0"``).

    Returns
    -------
    EnvDefinition
        The id's config class, control kind and env classes.

    Raises
    ------
    ValueError
        If ``env_id`` is not a vbi_env id (the message names the valid ids).
    """
    try:
        return ENV_DEFINITIONS[env_id]
    except (KeyError, TypeError):
        raise ValueError(
            f"env id {env_id!r} is not a vbi_env id: valid ids are {', '.join(ENV_DEFINITIONS)}"
        ) from None


def register_envs() -> None:
    """Register every id with Gymnasium; ids already registered are left alone (idempotent)."""
    for env_id, s in ENV_DEFINITIONS.items():
        if env_id in gymnasium.registry:
            continue
        gymnasium.register(
            id=env_id, entry_point=s.entry_point, vector_entry_point=s.vector_entry_point
        )


#: The former names (DeprecationWarning): the v0 ids and the id definitions.
__getattr__ = deprecated_aliases(
    __name__,
    {
        "ENV_IDS": ("vbi_env.envs.spec.V0_IDS", V0_IDS),
        "ENV_SPECS": ("vbi_env.envs.spec.ENV_DEFINITIONS", ENV_DEFINITIONS),
        "EnvSpec": ("vbi_env.envs.spec.EnvDefinition", EnvDefinition),
        "env_spec": ("vbi_env.envs.spec.env_definition", env_definition),
    },
)
