"""vbi_env: vehicle-bridge interaction dynamics and Gymnasium environments.

The physics core (:mod:`vbi_env.core`) needs only numpy, scipy and threadpoolctl (numba
optional). Importing this package also registers every Gymnasium environment id
(:data:`vbi_env.envs.ENV_DEFINITIONS`): the frozen v0 suite :data:`V0_IDS`
(``vbi/Crossing-v0``, ``vbi/SpeedControl-v0``, ``vbi/Braking-v0``) and the v1 control tasks
(:data:`vbi_env.envs.V1_IDS`); registering again changes nothing.

Public API: the core's builders and :func:`simulate`; for the envs, the ids and their
definitions (:data:`V0_IDS`, :func:`env_definition`) and what a policy reads from an env
(:class:`ActionMap`, :class:`ObservationLayout`, :class:`CrossingGeometry`). Former names,
kept with a ``DeprecationWarning``: ``ENV_IDS`` (:data:`V0_IDS`), ``env_spec``
(:func:`env_definition`), ``Vehicle`` (:class:`IndependentAxleVehicle`).
"""

from vbi_env.core import (
    Bridge,
    CrossingResult,
    IndependentAxleVehicle,
    RoadModel,
    RoadProfile,
    build_bridge,
    build_road,
    build_vehicle,
    simulate,
)
from vbi_env.envs import (
    V0_IDS,
    ActionMap,
    CrossingGeometry,
    ObservationLayout,
    env_definition,
    register_envs,
)
from vbi_env.errors import ConfigError, deprecated_aliases

register_envs()

__version__ = "0.1.0"

__all__ = [
    "V0_IDS",
    "ActionMap",
    "Bridge",
    "ConfigError",
    "CrossingGeometry",
    "CrossingResult",
    "IndependentAxleVehicle",
    "ObservationLayout",
    "RoadModel",
    "RoadProfile",
    "__version__",
    "build_bridge",
    "build_road",
    "build_vehicle",
    "env_definition",
    "register_envs",
    "simulate",
]

#: The former names (DeprecationWarning).
__getattr__ = deprecated_aliases(
    __name__,
    {
        "ENV_IDS": ("vbi_env.V0_IDS", V0_IDS),
        "env_spec": ("vbi_env.env_definition", env_definition),
        "Vehicle": ("vbi_env.IndependentAxleVehicle", IndependentAxleVehicle),
    },
)
