"""The physics core: numpy/scipy only (never imports gymnasium, torch or the study code)."""

from vbi_env.core.actuator import ActuatorState, LongitudinalActuator
from vbi_env.core.bridge import Bridge, build_bridge
from vbi_env.core.constants import GRAVITY
from vbi_env.core.integrators import NonFiniteStateError
from vbi_env.core.model import CoupledModel, DtWarning
from vbi_env.core.plan import CrossingPlan, build_model, plan_crossing
from vbi_env.core.road import RoadModel, RoadProfile, RoadTable, build_road
from vbi_env.core.simulate import CrossingResult, simulate
from vbi_env.core.simulator import Simulator
from vbi_env.core.vehicle import IndependentAxleVehicle, RigidBodyVehicle, build_vehicle
from vbi_env.errors import deprecated_aliases

__all__ = [
    "GRAVITY",
    "ActuatorState",
    "Bridge",
    "CoupledModel",
    "CrossingPlan",
    "CrossingResult",
    "DtWarning",
    "IndependentAxleVehicle",
    "LongitudinalActuator",
    "NonFiniteStateError",
    "RigidBodyVehicle",
    "RoadModel",
    "RoadProfile",
    "RoadTable",
    "Simulator",
    "build_bridge",
    "build_model",
    "build_road",
    "build_vehicle",
    "plan_crossing",
    "simulate",
]

#: ``Vehicle``: the former name of :class:`IndependentAxleVehicle` (DeprecationWarning).
__getattr__ = deprecated_aliases(
    __name__, {"Vehicle": ("vbi_env.core.IndependentAxleVehicle", IndependentAxleVehicle)}
)
