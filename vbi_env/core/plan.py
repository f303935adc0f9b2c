"""Planning a run: the model from configs, the crossing plan, the checks made before it starts.

:func:`build_model` makes (and caches) the discretised model of a bridge, vehicle and solver
config; :func:`check_monitors` refuses monitored points where the DAF is undefined. Every
caller that runs crossings (:func:`vbi_env.simulate`, the environments, the study's
validation) plans them with :func:`plan_crossing`, so that they agree on how many steps a
crossing takes, which stretch of road its table must cover and what they refuse
(docs/model.md §7):

- a fixed-speed crossing runs until its last axle leaves the deck, plus ``tail_time``:
  ceil((approach + L + vehicle length) / (v dt)) + ceil(tail_time / dt) steps;
- the road table covers the axle positions the run can reach, 1 m beyond each end; under
  speed control the farthest reach is the exit plus ``max_speed`` x (``tail_time`` + one
  decision interval);
- refused (:class:`~vbi_env.config.ConfigError`): more than :data:`MAX_STEPS` steps, a deck
  crossed in fewer than :data:`MIN_DECK_STEPS` steps, a road table above
  :data:`MAX_ROAD_TABLE_BYTES`; warned (:class:`~vbi_env.core.model.DtWarning`): a time step
  that resolves an excitation with fewer than 10 steps per period.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import lru_cache

import numpy as np

from vbi_env.config import BridgeConfig, ConfigError, SolverConfig, VehicleConfig, coerce_vehicle
from vbi_env.core.bridge import Bridge
from vbi_env.core.model import CoupledModel, check_time_step
from vbi_env.core.reproducibility import DEFAULT_BLAS_THREADS, blas_limit
from vbi_env.core.road import RoadModel
from vbi_env.core.vehicle import IndependentAxleVehicle, RigidBodyVehicle, build_vehicle

__all__ = [
    "MAX_ROAD_TABLE_BYTES",
    "MAX_STEPS",
    "MIN_DECK_STEPS",
    "CrossingPlan",
    "build_model",
    "check_monitors",
    "plan_crossing",
]

#: Most integrator steps of one crossing (a longer run is refused before it starts).
MAX_STEPS = 10_000_000
#: Most memory (bytes) of a run's tabulated road profiles (batch x nodes x 3 float64).
MAX_ROAD_TABLE_BYTES = 4 * 2**30
#: Fewest integrator steps while the front axle crosses the deck (R_S is sampled at the steps).
MIN_DECK_STEPS = 10
#: Road beyond each end of the reachable axle positions (m).
_ROAD_MARGIN = 1.0


@lru_cache(maxsize=32)
def _bridge(cfg: BridgeConfig) -> Bridge:
    return Bridge(cfg)


@lru_cache(maxsize=32)
def _vehicle(cfg: VehicleConfig) -> IndependentAxleVehicle | RigidBodyVehicle:
    return build_vehicle(cfg)


@lru_cache(maxsize=32)
def _model(
    bridge: BridgeConfig, vehicle: VehicleConfig, solver: SolverConfig, monitor
) -> CoupledModel:
    # under one BLAS thread: the cached model is then the same whichever caller (an env, which
    # leaves the BLAS setting alone, or simulate) builds it first
    with blas_limit(DEFAULT_BLAS_THREADS):
        return CoupledModel(_bridge(bridge), _vehicle(vehicle), solver, monitor)


def build_model(bridge=None, vehicle=None, solver=None, monitor=None) -> CoupledModel:
    """Build the :class:`CoupledModel` of configs, preset names or dicts (cached).

    Parameters
    ----------
    bridge, vehicle : config, preset name, dict, a built Bridge or vehicle, or None
        The bridge and the vehicle (None: the paper's bridge and truck).
    solver : SolverConfig, dict or None
        Time step and solver options (:class:`vbi_env.config.SolverConfig`).
    monitor : array_like or None
        Deck positions (m) of the monitored points (None: midspans and quarter points).

    Returns
    -------
    CoupledModel
        The discretised model, shared by every caller asking for the same configs.
    """
    bcfg = bridge.config if isinstance(bridge, Bridge) else BridgeConfig.coerce(bridge)
    if isinstance(vehicle, IndependentAxleVehicle | RigidBodyVehicle):
        vcfg = vehicle.config
    else:
        vcfg = coerce_vehicle(vehicle)
    scfg = SolverConfig.coerce(solver)
    mon = None if monitor is None else tuple(float(x) for x in np.atleast_1d(monitor))
    return _model(bcfg, vcfg, scfg, mon)


def check_monitors(model: CoupledModel, path: str = "simulate") -> None:
    """Refuse (ConfigError) a monitored point that never responds statically.

    Every monitored point must respond statically (R_S > 0) in deflection and moment, else
    its DAF = R_D / R_S is undefined: points on a rigid support or at a free end are refused.

    Parameters
    ----------
    model : CoupledModel
        The model with its monitored points.
    path : str
        Where the monitors come from, for the error message.
    """
    nm = model.n_monitor
    # influence-line values at the nodes (unit load at each node): w DOFs 0 and 2 of each element
    il = np.abs(model.element_values[:, [0, 2], model.n_modes :]).max(axis=(0, 1))
    # scales: the deck's largest modal flexibility (m/N) and its length (moment per load, m)
    flex = float(np.max(np.sum((model.shapes[0::2] / model.omega) ** 2, axis=1)))
    scale = (flex, model.bridge.length)
    for i, x in enumerate(model.monitor):
        for col, what, where in (
            (i, "deflects", "on a rigid support"),
            (nm + i, "bends", "at a free or pinned end"),
        ):
            if not il[col] > 1e-9 * scale[col >= nm]:
                raise ConfigError(
                    f"{path}.monitor[{i}] = {float(x)!r} is not allowed: the deck never {what} "
                    f"there ({where}), so R_S = 0 and the DAF is undefined; monitor a point "
                    "inside a span"
                )


@dataclass(frozen=True)
class CrossingPlan:
    """What a batch of crossings will do, decided (and checked) before it runs.

    Attributes
    ----------
    dt : float
        Integrator time step (s).
    batch : int
        Number of crossings run together.
    start_position : float
        Front-axle path position at the start (m): ``-approach_length``.
    exit_position : float
        Front-axle path position when the last axle leaves the deck (m): deck length plus
        vehicle length.
    tail_steps : int
        Integrator steps after the exit (``tail_time``).
    steps : int or None
        Fixed speed: integrator steps of a whole crossing, exit and tail included. None under
        speed control (the exit step is found while the crossing runs).
    x_min, x_max : float
        Axle path positions the road table covers (m).
    road_spacing : float
        Node spacing of the road table (m, :func:`vbi_env.core.road.table_spacing`).
    """

    dt: float
    batch: int
    start_position: float
    exit_position: float
    tail_steps: int
    steps: int | None
    x_min: float
    x_max: float
    road_spacing: float

    @property
    def travel_distance(self) -> float:
        """Front-axle distance from the start to the exit (m)."""
        return self.exit_position - self.start_position


def plan_crossing(
    model: CoupledModel,
    road_model: RoadModel,
    *,
    speed: float | None = None,
    max_speed: float | None = None,
    approach_length: float = 0.0,
    tail_time: float = 0.0,
    decision_interval: float | None = None,
    batch: int = 1,
    path: str = "simulate",
) -> CrossingPlan:
    """Plan B crossings of ``model`` on roads of ``road_model``, refusing what cannot run.

    Parameters
    ----------
    model : CoupledModel
        The discretised bridge and vehicle (its ``dt``, deck and vehicle lengths).
    road_model : RoadModel
        The road band (the road table's spacing and memory, the wheel passing rate).
    speed : float, optional
        Constant speed of a fixed-speed crossing (m/s). Give either ``speed`` or
        ``max_speed``.
    max_speed : float, optional
        Highest speed a speed-controlled crossing can reach (m/s).
    approach_length : float
        Road before the deck (m): the front axle starts at ``-approach_length``.
    tail_time : float
        Time simulated after the last axle leaves the deck (s).
    decision_interval : float, optional
        Speed control only: the interval (s) over which one acceleration is held.
    batch : int
        Crossings run together (the road table holds one profile each).
    path : str
        Where the values come from, for the error messages (e.g. ``"simulate"``, an env id).

    Returns
    -------
    CrossingPlan
        Steps, road extent and spacing of the run.

    Raises
    ------
    vbi_env.config.ConfigError
        A fixed-speed crossing of more than :data:`MAX_STEPS` steps or crossing the deck in
        fewer than :data:`MIN_DECK_STEPS`; a road table above :data:`MAX_ROAD_TABLE_BYTES`.

    Warns
    -----
    DtWarning
        ``dt`` resolves an excitation (vehicle, road at the highest speed, engine, first
        bridge mode) with fewer than 10 steps per period.
    """
    if (speed is None) == (max_speed is None):
        raise ValueError("plan_crossing takes either speed (fixed) or max_speed (controlled)")
    if max_speed is not None and decision_interval is None:
        raise ValueError("plan_crossing(max_speed=...) needs the decision_interval (s)")
    dt = model.dt
    exit_position = model.bridge.length + model.vehicle.length
    start_position = 0.0 - approach_length  # no -0.0
    tail_steps = _tail_steps(dt, tail_time)
    if speed is not None:
        steps = _fixed_speed_steps(model, speed, approach_length, tail_time)
        _check_steps(model, steps, speed, approach_length, tail_time, path)
        reach = speed * steps * dt
    else:
        steps = None
        reach = (exit_position - start_position) + max_speed * (tail_time + decision_interval)
    x_min, x_max = _road_range(model, approach_length, reach)
    _check_road_table(road_model, x_min, x_max, batch, path)
    # warns at the caller of the function that plans (as when it called the check itself)
    check_time_step(model, speed if max_speed is None else max_speed, road_model, stacklevel=4)
    return CrossingPlan(
        dt=dt,
        batch=int(batch),
        start_position=start_position,
        exit_position=exit_position,
        tail_steps=tail_steps,
        steps=steps,
        x_min=x_min,
        x_max=x_max,
        road_spacing=road_model.table_spacing,
    )


def _tail_steps(dt: float, tail_time: float) -> int:
    return math.ceil(tail_time / dt - 1e-9)


def _fixed_speed_steps(model, speed, approach_length, tail_time) -> int:
    dist = approach_length + model.bridge.length + model.vehicle.length
    return math.ceil(dist / (speed * model.dt) - 1e-9) + _tail_steps(model.dt, tail_time)


def _road_range(model, approach_length, travel) -> tuple[float, float]:
    """Return the axle path positions (m) reachable from -approach_length over ``travel``.

    The front axle starts at -approach_length and travels ``travel`` (m); a margin of
    ``_ROAD_MARGIN`` lies beyond each end.
    """
    return (
        -approach_length - model.vehicle.length - _ROAD_MARGIN,
        -approach_length + travel + _ROAD_MARGIN,
    )


def _check_steps(model, steps, speed, approach_length, tail_time, path) -> None:
    dt = model.dt
    if steps > MAX_STEPS:
        raise ConfigError(
            f"{path}.speed = {speed!r} is not allowed: with dt = {dt:g} s, approach_length "
            f"= {approach_length:g} m and tail_time = {tail_time:g} s the run would "
            f"take {steps:.3g} steps (at most {MAX_STEPS:.3g}); raise the speed or dt, or "
            "shorten approach_length/tail_time"
        )
    on_deck = model.bridge.length / (speed * dt)
    if on_deck < MIN_DECK_STEPS:
        raise ConfigError(
            f"{path}.speed = {speed!r} is not allowed: the front axle crosses the "
            f"{model.bridge.length:g} m deck in {on_deck:.3g} steps of dt = {dt:g} s (at "
            f"least {MIN_DECK_STEPS}); lower the speed or dt"
        )


def _check_road_table(road_model, x_min, x_max, batch, path) -> None:
    """Refuse a road table (batch x nodes x 3 floats) above :data:`MAX_ROAD_TABLE_BYTES`."""
    if road_model.smooth:
        return
    spacing = road_model.table_spacing
    nbytes = 24.0 * batch * ((x_max - x_min) / spacing + 8)
    if nbytes > MAX_ROAD_TABLE_BYTES:
        raise ConfigError(
            f"{path}.approach_length/tail_time/speed = a road of {x_max - x_min:.4g} m is not "
            f"allowed: tabulating {batch} profile(s) every {spacing:.3g} m would take "
            f"{nbytes / 2**30:.3g} GiB (at most {MAX_ROAD_TABLE_BYTES / 2**30:g}); shorten the "
            "run (approach_length, tail_time, or the speeds), split the batch, or lower the "
            "road's band"
        )
