"""vbi_env: vehicle-bridge interaction dynamics and Gymnasium environments.

The physics core (:mod:`vbi_env.core`) needs only numpy and scipy. Importing this package
also registers the Gymnasium environment ids (``vbi/Crossing-v0``, ``vbi/SpeedControl-v0``,
``vbi/Braking-v0``).
"""

from vbi_env.config import ConfigError
from vbi_env.core import (
    Bridge,
    CrossingResult,
    RoadModel,
    RoadProfile,
    Vehicle,
    build_bridge,
    build_road,
    build_vehicle,
    simulate,
)
from vbi_env.envs import register_envs

register_envs()

__version__ = "0.1.0"

__all__ = [
    "Bridge",
    "ConfigError",
    "CrossingResult",
    "RoadModel",
    "RoadProfile",
    "Vehicle",
    "__version__",
    "build_bridge",
    "build_road",
    "build_vehicle",
    "simulate",
]
