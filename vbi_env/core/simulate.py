"""``simulate``: a batch of seeded fixed-speed crossings in one call -> :class:`CrossingResult`."""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from functools import lru_cache

import numpy as np

from vbi_env.config import (
    BridgeConfig,
    ConfigError,
    RoadConfig,
    ScenarioConfig,
    SolverConfig,
    VehicleConfig,
    check_int,
    check_sequence,
)
from vbi_env.core.bridge import Bridge
from vbi_env.core.model import CoupledModel, check_time_step
from vbi_env.core.response import RECORDABLE, vehicle_accelerations
from vbi_env.core.road import RoadModel, RoadProfile
from vbi_env.core.simulator import Simulator
from vbi_env.core.vehicle import Vehicle

__all__ = ["CrossingResult", "build_model", "crossing_steps", "road_range", "simulate"]


@lru_cache(maxsize=32)
def _bridge(cfg: BridgeConfig) -> Bridge:
    return Bridge(cfg)


@lru_cache(maxsize=32)
def _vehicle(cfg: VehicleConfig) -> Vehicle:
    return Vehicle(cfg)


@lru_cache(maxsize=32)
def _model(
    bridge: BridgeConfig, vehicle: VehicleConfig, solver: SolverConfig, monitor
) -> CoupledModel:
    return CoupledModel(_bridge(bridge), _vehicle(vehicle), solver, monitor)


def build_model(bridge=None, vehicle=None, solver=None, monitor=None) -> CoupledModel:
    """A (cached) :class:`CoupledModel` from configs, preset names or dicts."""
    bcfg = bridge.config if isinstance(bridge, Bridge) else BridgeConfig.coerce(bridge)
    vcfg = vehicle.config if isinstance(vehicle, Vehicle) else VehicleConfig.coerce(vehicle)
    scfg = SolverConfig.coerce(solver)
    mon = None if monitor is None else tuple(float(x) for x in np.atleast_1d(monitor))
    return _model(bcfg, vcfg, scfg, mon)


def crossing_steps(model: CoupledModel, speed: float, approach_length: float, tail_time: float):
    """Integrator steps until the last axle leaves the deck, plus the tail (s)."""
    dist = approach_length + model.bridge.length + model.vehicle.length
    n = math.ceil(dist / (speed * model.dt) - 1e-9)
    return n + math.ceil(tail_time / model.dt - 1e-9)


def road_range(model: CoupledModel, approach_length: float, travel: float) -> tuple[float, float]:
    """Axle-position range (m) of a run whose front axle starts at -approach and travels."""
    return (-approach_length - model.vehicle.length - 1.0, -approach_length + travel + 1.0)


@dataclass
class CrossingResult:
    """Results of a batch of B crossings (SI units, histories on the time grid ``time``).

    ``daf``: 1 + IM = R_D / R_S at the primary monitored point (paper Eq. 35), (B,).
    ``daf_all``/``daf_moment``: the same for every monitored point, deflection or bending
    moment, (B, n_mon). Histories (B, N+1, ...) are present when recorded: ``deflection``
    (m, positive downward), ``velocity`` (m/s), ``acceleration`` (m/s^2), ``bending_moment``
    (N m, sagging positive), ``static_deflection`` (m), ``contact_force`` (tyre compression, N;
    negative is lift-off), ``vehicle_displacement``/``vehicle_velocity`` (upward, from static
    equilibrium), ``body_acceleration`` (m/s^2), ``position`` (front axle, m).
    """

    seeds: list[int]
    time: np.ndarray
    monitor: np.ndarray
    daf: np.ndarray
    daf_all: np.ndarray
    daf_moment: np.ndarray
    max_dynamic_deflection: np.ndarray
    max_static_deflection: np.ndarray
    max_dynamic_moment: np.ndarray
    max_static_moment: np.ndarray
    min_contact_force: np.ndarray
    lift_off: np.ndarray
    speed: float
    model_info: dict = field(default_factory=dict)
    deflection: np.ndarray | None = None
    velocity: np.ndarray | None = None
    acceleration: np.ndarray | None = None
    bending_moment: np.ndarray | None = None
    static_deflection: np.ndarray | None = None
    contact_force: np.ndarray | None = None
    vehicle_displacement: np.ndarray | None = None
    vehicle_velocity: np.ndarray | None = None
    body_acceleration: np.ndarray | None = None
    position: np.ndarray | None = None

    @property
    def im(self) -> np.ndarray:
        """Impact factor IM = daf - 1."""
        return self.daf - 1.0

    def __len__(self) -> int:
        return len(self.daf)


def _seeds(seeds) -> list[int]:
    if isinstance(seeds, int | np.integer) and not isinstance(seeds, bool):
        return [check_int("seeds", seeds, low=0)]
    items = check_sequence("seeds", seeds, min_len=1)
    return [check_int(f"seeds[{i}]", s, low=0) for i, s in enumerate(items)]


def _record(record) -> frozenset[str]:
    if record is None:
        return frozenset()
    if isinstance(record, str):
        record = RECORDABLE if record == "all" else (record,)
    rec = frozenset(record)
    bad = sorted(rec - set(RECORDABLE))
    if bad:
        raise ConfigError(
            f"record = {bad!r} is not allowed: choose from {', '.join(RECORDABLE)} or 'all'"
        )
    return rec


def simulate(
    bridge=None,
    vehicle=None,
    road=None,
    speed: float = 10.0,
    *,
    seeds=0,
    profiles: Sequence[RoadProfile] | None = None,
    approach_length: float = 0.0,
    tail_time: float = 0.0,
    direction: int = 1,
    monitor=None,
    record=("deflection", "contact_force"),
    chunk_steps: int = 256,
    progress: Callable[[int, int], None] | None = None,
    **solver,
) -> CrossingResult:
    """Run one crossing per seed, all in one batched call.

    ``bridge``/``vehicle``/``road``: preset name, dict or config (defaults: the paper's bridge,
    truck and a smooth road). ``speed`` (m/s) is constant; ``direction`` +1 drives from deck
    x = 0 towards the far end, -1 from the far end back (the road is laid along the path).
    Each seed s draws its road from ``numpy.random.default_rng(s)``; ``profiles`` gives the
    profiles directly instead.
    ``solver`` options: ``dt`` (s), ``integrator``, ``modes``, ``modal_cutoff`` (Hz),
    ``interaction``, ``initial_state``, ``contact``, ``rk_rtol``, ``rk_atol``
    (:class:`vbi_env.config.SolverConfig`). ``record``: histories to keep (see
    :data:`vbi_env.core.response.RECORDABLE`, ``"all"`` or ``()``).
    """
    scen = ScenarioConfig.coerce(
        {
            "speed": speed,
            "approach_length": approach_length,
            "tail_time": tail_time,
            "direction": direction,
            "monitor": None if monitor is None else list(np.atleast_1d(monitor)),
        },
        "simulate",
    )
    model = build_model(bridge, vehicle, solver, scen.monitor)
    road_model = road if isinstance(road, RoadModel) else RoadModel(RoadConfig.coerce(road))
    check_time_step(model, scen.speed, road_model)
    rec = _record(record)
    chunk_steps = check_int("chunk_steps", chunk_steps, low=1)
    if profiles is None:
        seed_list = _seeds(seeds)
        profiles = [road_model.sample(np.random.default_rng(s)) for s in seed_list]
    else:
        profiles = list(profiles)
        seed_list = [-1] * len(profiles)
        if not profiles:
            raise ConfigError("profiles = [] is not allowed: give at least one RoadProfile")
    B = len(profiles)
    N = crossing_steps(model, scen.speed, scen.approach_length, scen.tail_time)
    x_lo, x_hi = road_range(model, scen.approach_length, scen.speed * N * model.dt)
    sim = Simulator(model, road_model, B, x_min=x_lo, x_max=x_hi, direction=scen.direction)
    sim.reset(profiles, -scen.approach_length, scen.speed)

    hist: dict[str, list[np.ndarray]] = {}

    def keep(name, value):
        if value is not None:
            hist.setdefault(name, []).append(value)

    if rec:
        _initial_record(sim, rec, keep)
    done = 0
    while done < N:
        m = min(chunk_steps, N - done)
        resp = sim.advance(m, record=rec)
        done += m
        for name in (
            "deflection",
            "velocity",
            "acceleration",
            "bending_moment",
            "static_deflection",
            "contact_force",
            "vehicle_displacement",
            "vehicle_velocity",
            "body_acceleration",
            "position",
        ):
            keep(name, getattr(resp, name))
        if progress is not None:
            progress(done, N)
    run = sim.running
    arrays = {k: np.swapaxes(np.concatenate(v, axis=0), 0, 1) for k, v in hist.items()}
    daf_all = run.daf("deflection")
    return CrossingResult(
        seeds=seed_list,
        time=np.arange(N + 1) * model.dt,
        monitor=model.monitor.copy(),
        daf=daf_all[:, 0].copy(),
        daf_all=daf_all,
        daf_moment=run.daf("moment"),
        max_dynamic_deflection=run.dynamic_deflection.copy(),
        max_static_deflection=run.static_deflection.copy(),
        max_dynamic_moment=run.dynamic_moment.copy(),
        max_static_moment=run.static_moment.copy(),
        min_contact_force=run.min_contact_force.copy(),
        lift_off=run.lift_off.copy(),
        speed=scen.speed,
        model_info=model.describe(),
        **arrays,
    )


def _initial_record(sim: Simulator, rec, keep) -> None:
    """Step-0 values of the recorded histories."""
    m = sim.model
    B = sim.batch
    coef = m.coefficients(
        sim.x[:, None], sim.speed[:, None], sim.time[:, None], None, sim.direction
    )
    defl, vel = sim.deck_state()
    if "deflection" in rec:
        keep("deflection", defl[None])
    if "velocity" in rec:
        keep("velocity", vel[None])
    if "acceleration" in rec:
        loads = (sim.T - m.static_loads) if m.interaction else -m.static_loads
        fb = np.einsum(
            "bnk,bn->bk",
            np.broadcast_to(coef.phi[:, 0], (B, m.n_axles, m.n_modes)),
            np.broadcast_to(loads, (B, m.n_axles)),
        )
        q, qd = sim.s[:, m.iq], sim.s[:, m.iqd]
        qdd = -(m.omega**2) * q - 2 * m.zeta * m.omega * qd + fb
        keep("acceleration", (qdd @ m.deflection_rows.T)[None])
    if "bending_moment" in rec:
        moment = m.monitored(sim.s, sim.T, sim.x, sim.direction)[:, m.n_monitor :]
        keep("bending_moment", moment[None])
    if "static_deflection" in rec:
        keep("static_deflection", np.abs(coef.static_deflection[:, 0])[None] + np.zeros((1, B, 1)))
    if "contact_force" in rec:
        keep("contact_force", (m.static_loads - sim.T)[None])
    if "vehicle" in rec:
        z, zd = sim.vehicle_state()
        keep("vehicle_displacement", z[None])
        keep("vehicle_velocity", zd[None])
        acc = vehicle_accelerations(m, sim.s, sim.T, coef.fv_known[:, 0])
        keep("body_acceleration", acc[None][..., m.vehicle.body_dof])
    if "position" in rec:
        keep("position", sim.x[None].copy())
