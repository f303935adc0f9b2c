"""Traffic: vehicles of any kind on one deck, each with its own start, speed and acceleration.

docs/model.md §13. A traffic (:class:`~vbi_env.config.traffic.TrafficConfig`) is run as one
coupled model whose vehicle is every entry's vehicle with its DOFs stacked block-diagonally
(:class:`TrafficVehicle`): the vehicles interact only through the deck, so the vehicle block
of the first-order system stays exact, and the n contact forces of all the axles are solved
together each step as for one vehicle (docs/model.md §4). What changes is where the axles are:
:class:`TrafficModel` places each entry's axles from its own kinematics at the step's time —
path position p(t) = p0 + v0 t' + a t'^2 / 2 with t' = min(t, t_stop) (the one motion law,
:func:`vbi_env.core.kinematics.constant_acceleration`, from t = 0, so nothing accumulates
between chunks) — and gives every axle its own speed (the convective terms v w' and v r') and
direction (the deck coordinate, the sign of dx/dt), and every vehicle the known forces of its
own acceleration (load transfer or pitch moments).

Path coordinates are those of docs/model.md §7, per entry: an entry driving towards
increasing x (speed > 0) has p = x, one driving towards x = 0 has p = L - x, so each vehicle's
front axle leads and the road is laid along each vehicle's path (vehicles driving the same way
share one profile, one lane). The simulator's own front-axle kinematics are unused by this
model (it is started at position 0 and speed 0): the traffic's kinematics follow from the
time alone, which every crossing of a batch shares, so a batch of B roads runs on the shared
(GEMM) path. The compiled kernel does not take a traffic model (the numpy path runs it).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import lru_cache

import numpy as np

from vbi_env.config import BridgeConfig, ConfigError, SolverConfig
from vbi_env.config.traffic import TrafficConfig, coerce_traffic
from vbi_env.core.bridge import Bridge
from vbi_env.core.kinematics import constant_acceleration, stop_time
from vbi_env.core.model import CoupledModel, check_time_step
from vbi_env.core.plan import (
    _ROAD_MARGIN,
    MAX_STEPS,
    MIN_DECK_STEPS,
    CrossingPlan,
    _bridge,
    _check_road_table,
    _tail_steps,
    build_model,
    plan_crossing,
)
from vbi_env.core.reproducibility import DEFAULT_BLAS_THREADS, blas_limit
from vbi_env.core.road import RoadModel
from vbi_env.core.vehicle import IndependentAxleVehicle, RigidBodyVehicle, build_vehicle
from vbi_env.core.vehicle_model import VehicleModel, stack_maps

__all__ = [
    "TrafficCase",
    "TrafficModel",
    "TrafficVehicle",
    "build_traffic_model",
    "check_traffic_arguments",
    "plan_traffic",
    "traffic_case",
]


class TrafficVehicle(VehicleModel):
    """The vehicles of a traffic as one vehicle of block-diagonal DOFs (SI units).

    Each member keeps its own matrices; the DOFs are the members' in entry order, the axles
    likewise. Its maps are the members' stacked (:func:`~vbi_env.core.vehicle_model.stack_maps`):
    with a rigid-body member coupled over the block-diagonal mass matrix, like a rigid-body
    vehicle (docs/model.md §6); with independent-axle members only lumped (a diagonal mass,
    ``dof_mass``), so that one such vehicle's floats are those of the vehicle alone.

    Parameters
    ----------
    members : sequence of IndependentAxleVehicle or RigidBodyVehicle
        The entries' vehicles, in entry order (a platoon is one independent-axle member).
    config : TrafficConfig
        The traffic they come from (kept as ``config``).

    Attributes
    ----------
    axle_entry : numpy.ndarray
        Index of the traffic entry of each axle, shape (n,).
    axle_vehicle : numpy.ndarray
        Index of the vehicle of each axle, counting a platoon's members one by one in entry
        order, shape (n,).
    axle_offsets : numpy.ndarray
        Each axle's distance behind its own entry's front axle (m), shape (n,).
    dof_slices : list of slice
        The DOFs of each member.
    """

    #: a traffic: per-vehicle kinematics (the compiled kernel leaves it to the numpy path)
    traffic = True

    def __init__(
        self, members: list[IndependentAxleVehicle | RigidBodyVehicle], config: TrafficConfig
    ):
        self.members = list(members)
        self.config = config
        self.name = config.name
        n = sum(m.n_axles for m in self.members)
        nv = sum(m.n_dofs for m in self.members)
        self.n_axles, self.n_dofs = n, nv
        Kv, Cv = np.zeros((nv, nv)), np.zeros((nv, nv))
        eq_map = np.zeros((nv, n))
        contact, body, entry, vehicle = [], [], [], []
        self.dof_slices, self.axle_slices = [], []
        d0 = a0 = k0 = 0
        for g, m in enumerate(self.members):
            dofs, axles = slice(d0, d0 + m.n_dofs), slice(a0, a0 + m.n_axles)
            self.dof_slices.append(dofs)
            self.axle_slices.append(axles)
            Kv[dofs, dofs] = m.stiffness
            Cv[dofs, dofs] = m.damping
            eq_map[dofs, axles] = m.equilibrium_map
            contact.extend(d0 + np.asarray(m.contact_dof))
            body.extend(d0 + np.asarray(m.body_dof))
            entry.extend([g] * m.n_axles)
            vehicle.extend(k0 + np.asarray(m.axle_vehicle))
            k0 += int(np.max(m.axle_vehicle)) + 1
            d0, a0 = d0 + m.n_dofs, a0 + m.n_axles
        self.stiffness, self.damping = Kv, Cv
        #: the members' maps stacked: lumped if every member's are, else coupled (M^-1)
        self.maps = stack_maps([m.maps for m in self.members], self.dof_slices, self.axle_slices)
        self.mass_matrix = self.maps.mass_matrix
        self.body_point_map = self.maps.body_point_map
        #: whether some member is a rigid-body vehicle
        self.rigid = any(getattr(m, "rigid", False) for m in self.members)
        #: DOF masses (kg) when every member has independent axles, else None
        self.dof_mass = getattr(self.maps, "dof_mass", None)
        self.equilibrium_map = eq_map
        self.contact_dof = np.array(contact, dtype=int)
        self.body_dof = np.array(body, dtype=int)
        self.axle_entry = np.array(entry, dtype=int)
        self.axle_vehicle = np.array(vehicle, dtype=int)
        self.n_vehicles = k0
        cat = np.concatenate
        self.axle_offsets = cat([m.axle_offsets for m in self.members])
        self.contact_stiffness = cat([m.contact_stiffness for m in self.members])
        self.contact_damping = cat([m.contact_damping for m in self.members])
        self.static_axle_loads = cat([m.static_axle_loads for m in self.members])
        self.total_mass = float(sum(m.total_mass for m in self.members))
        #: each member's front-to-rear-axle length (m)
        self.lengths = np.array([m.length for m in self.members])
        self.length = float(self.lengths.max())
        engines = [m for m in self.members if m.has_engine]
        self.engine_frequency = max((m.engine_frequency for m in engines), default=0.0)

    @property
    def has_engine(self) -> bool:
        """Whether some member carries an engine excitation."""
        return any(m.has_engine for m in self.members)

    def natural_frequencies(self) -> np.ndarray:
        """Every member's undamped rigid-road natural frequencies (Hz), ascending."""
        return np.sort(np.concatenate([m.natural_frequencies() for m in self.members]))

    def equilibrium_displacement(self, road_r: np.ndarray) -> np.ndarray:
        """Return the DOFs (m, rad) at rest on the road ``road_r`` (..., n) under the axles."""
        return np.asarray(road_r, dtype=float) @ self.equilibrium_map.T

    def known_dof_forces(self, time, acceleration, lead: tuple[int, ...]) -> np.ndarray:
        """Return every member's known DOF forces (N, N m), (*lead, nv).

        ``acceleration`` (m/s^2): each entry's, on a last axis (..., G) (None: none); each
        member's forces are its own
        (:meth:`~vbi_env.core.vehicle_model.VehicleModel.known_dof_forces`).
        """
        fv = np.zeros((*lead, self.n_dofs))
        a = None
        if acceleration is not None:
            a = np.broadcast_to(acceleration, (*lead, np.shape(acceleration)[-1]))
        for g, member in enumerate(self.members):
            ag = None if a is None else a[..., g]
            fv[..., self.dof_slices[g]] = member.known_dof_forces(time, ag, lead)
        return fv

    def acceleration_forces(self) -> np.ndarray:
        """Return every member's DOF forces per unit acceleration of its own (N per m/s^2)."""
        return np.concatenate([m.acceleration_forces() for m in self.members])

    def logic_control_state(self, axle: int, contact_height) -> list[tuple[int, np.ndarray]]:
        """Refuse (ConfigError): a traffic's vehicles start in static equilibrium."""
        raise ConfigError(
            "initial_state = 'logic-control' is not allowed with traffic: its vehicles start "
            "in static equilibrium on the road ('equilibrium')"
        )

    def __repr__(self) -> str:
        """Return the members, axle count and mass (t)."""
        return (
            f"TrafficVehicle({self.name!r}, {len(self.members)} entries, {self.n_axles} axles, "
            f"{self.total_mass / 1000:.3g} t)"
        )


class TrafficModel(CoupledModel):
    """The coupled model of a bridge and a traffic (docs/model.md §13).

    Built (and cached) by :func:`build_traffic_model`. The axles' positions, speeds and
    directions and the vehicles' known forces follow from each entry's kinematics at the
    time (s) the coefficients are asked for; the front-axle position, speed and acceleration
    the simulator passes are unused.

    Parameters
    ----------
    bridge : Bridge
        The meshed deck.
    traffic : TrafficConfig
        The entries: vehicle, front-axle deck position at t = 0 (m), signed speed (m/s),
        acceleration along the direction of travel (m/s^2).
    solver : SolverConfig
        Time step and solver options (Newmark with the equilibrium start only).
    monitor : array_like or None
        Monitored deck positions (m).

    Attributes
    ----------
    entry_start : numpy.ndarray
        Path position of each entry's front axle at t = 0 (m): x0, or L - x0 driving towards
        x = 0, shape (G,).
    entry_speed, entry_accel, entry_stop : numpy.ndarray
        Speed magnitude at t = 0 (m/s), acceleration along the path (m/s^2) and the time it
        stops (s, inf if never), shape (G,).
    entry_direction : numpy.ndarray
        +1 or -1 per entry (int), shape (G,).
    """

    def __init__(self, bridge: Bridge, traffic: TrafficConfig, solver: SolverConfig, monitor=None):
        traffic = coerce_traffic(traffic)
        if solver.integrator != "newmark":
            raise ConfigError(
                f"integrator = {solver.integrator!r} is not allowed with traffic: a traffic "
                "runs on the Newmark integrator ('newmark')"
            )
        if solver.initial_state != "equilibrium":
            raise ConfigError(
                f"initial_state = {solver.initial_state!r} is not allowed with traffic: its "
                "vehicles start in static equilibrium on the road ('equilibrium')"
            )
        self.traffic = traffic
        L = bridge.length
        entries = traffic.entries
        self.entry_direction = np.array([e.direction for e in entries], dtype=int)
        self.entry_start = np.array(
            [e.position if e.direction == 1 else L - e.position for e in entries], dtype=float
        )
        self.entry_speed = np.array([e.speed_magnitude for e in entries], dtype=float)
        self.entry_accel = np.array([e.acceleration for e in entries], dtype=float)
        self.entry_stop = stop_time(self.entry_speed, self.entry_accel)
        vehicle = TrafficVehicle([build_vehicle(e.vehicle) for e in entries], traffic)
        self.axle_direction = self.entry_direction[vehicle.axle_entry].astype(float)
        self._reverse = self.axle_direction < 0
        super().__init__(bridge, vehicle, solver, monitor)

    def entry_kinematics(self, time) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Return every entry's path position (m), speed (m/s) and acceleration (m/s^2).

        At ``time`` (s, shape (...)): arrays (..., G); the acceleration is zero from the stop
        on (docs/model.md §7).
        """
        t = np.asarray(time, dtype=float)[..., None]
        return constant_acceleration(
            self.entry_start, self.entry_speed, self.entry_accel, t, self.entry_stop
        )

    def axle_positions(self, x_front, time, direction: int = 1) -> tuple[np.ndarray, np.ndarray]:
        """Return the path and deck coordinates (m) of every axle at ``time`` (s), (..., n).

        ``x_front`` and ``direction`` are unused (each entry has its own).
        """
        x, _, _ = self.entry_kinematics(time)
        P = x[..., self.vehicle.axle_entry] - self.vehicle.axle_offsets
        X = np.where(self._reverse, self.deck_position(P, -1), P)
        return P, X

    def axle_speeds(self, speed, time) -> np.ndarray:
        """Return each axle's speed (m/s) at ``time`` (s), (..., n); ``speed`` is unused."""
        _, v, _ = self.entry_kinematics(time)
        return v[..., self.vehicle.axle_entry]

    def deck_slopes(self, dphi: np.ndarray, direction: int = 1) -> np.ndarray:
        """Return the mode slopes along each axle's path: negated for axles driving to x = 0."""
        return dphi * self.axle_direction[:, None]

    def known_vehicle_forces(self, time, accel, lead: tuple[int, ...]) -> np.ndarray:
        """Return the known vehicle forces (N, N m), (*lead, nv), of each entry's own motion.

        Engine excitation (independent axles) and the load transfer or pitch moments of each
        entry's acceleration at ``time`` (s), each member's own
        (:meth:`TrafficVehicle.known_dof_forces`); ``accel`` is unused.
        """
        _, _, a = self.entry_kinematics(time)
        return self.vehicle.known_dof_forces(time, a, lead)

    def describe(self) -> dict:
        """Return the model's size (:meth:`CoupledModel.describe`) and its entry count."""
        out = super().describe()
        out["traffic_entries"] = self.traffic.n_entries
        return out


@lru_cache(maxsize=16)
def _traffic_model(
    bridge: BridgeConfig, traffic: TrafficConfig, solver: SolverConfig, monitor
) -> TrafficModel:
    with blas_limit(DEFAULT_BLAS_THREADS):  # as build_model: the same model whoever builds it
        return TrafficModel(_bridge(bridge), traffic, solver, monitor)


def build_traffic_model(bridge=None, traffic=None, solver=None, monitor=None) -> TrafficModel:
    """Build the :class:`TrafficModel` of a bridge, a traffic and a solver config (cached).

    Parameters
    ----------
    bridge : config, preset name, dict, a built Bridge or None
        The bridge (None: the paper's bridge).
    traffic : sequence of Mapping or TrafficConfig
        The traffic entries (:func:`vbi_env.config.traffic.coerce_traffic`).
    solver : SolverConfig, dict or None
        Time step and solver options.
    monitor : array_like or None
        Deck positions (m) of the monitored points (None: midspans and quarter points).

    Returns
    -------
    TrafficModel
        The discretised model, shared by every caller asking for the same configs.
    """
    bcfg = bridge.config if isinstance(bridge, Bridge) else BridgeConfig.coerce(bridge)
    tcfg = coerce_traffic(traffic)
    scfg = SolverConfig.coerce(solver)
    mon = None if monitor is None else tuple(float(x) for x in np.atleast_1d(monitor))
    return _traffic_model(bcfg, tcfg, scfg, mon)


def _entry_steps(model: TrafficModel, g: int, path: str) -> tuple[int, float]:
    """Return the steps until entry g has left the deck or stopped, and its top speed (m/s).

    Refuses (ConfigError) an entry that never reaches the deck or crosses it too fast.
    """
    entry = model.traffic.entries[g]
    where = f"{path}[{g}]"
    dt, L = model.dt, model.bridge.length
    p0 = float(model.entry_start[g])
    v0, a = float(model.entry_speed[g]), float(model.entry_accel[g])
    length = float(model.vehicle.lengths[g])
    if p0 - length > L:
        if entry.direction < 0:
            allowed = f"driving towards x = 0 it must start at x >= {-length:g} m"
        else:
            allowed = f"driving towards increasing x it must start at x <= {L + length:g} m"
        raise ConfigError(
            f"{where}.position = {entry.position!r} is not allowed: the vehicle's rear axle is "
            f"already {p0 - length - L:.4g} m past the end of the {L:g} m deck it drives "
            f"towards, so it never reaches the deck; {allowed}"
        )
    braking_distance = v0 * v0 / (-2.0 * a) if a < 0 else math.inf
    if p0 < 0.0 and braking_distance < -p0:
        raise ConfigError(
            f"{where}.acceleration = {entry.acceleration!r} is not allowed: at "
            f"{v0:g} m/s the vehicle stops after {braking_distance:.4g} m, "
            f"{-p0 - braking_distance:.4g} m before the deck, so it never reaches it; brake "
            "less, or start nearer the deck"
        )
    travel = -p0 + L + length  # front axle from its start to the last axle leaving the deck
    if a == 0.0:  # the fixed-speed plan's arithmetic (plan._fixed_speed_steps), bit for bit
        steps = math.ceil(travel / (v0 * dt) - 1e-9)
        top = v0
    elif braking_distance < travel:  # stops before leaving: the run follows it to rest
        steps = math.ceil(float(model.entry_stop[g]) / dt - 1e-9)
        top = v0
    else:
        t_exit = 2.0 * travel / (v0 + math.sqrt(v0 * v0 + 2.0 * a * travel))
        steps = math.ceil(t_exit / dt - 1e-9)
        top = max(v0, v0 + a * t_exit)
    if L / (top * dt) < MIN_DECK_STEPS:
        raise ConfigError(
            f"{where}.speed = {entry.speed!r} is not allowed: reaching {top:.4g} m/s the front "
            f"axle crosses the {L:g} m deck in {L / (top * dt):.3g} steps of dt = {dt:g} s (at "
            f"least {MIN_DECK_STEPS}); lower the speed or dt"
        )
    return steps, top


def plan_traffic(
    model: TrafficModel,
    road_model: RoadModel,
    *,
    tail_time: float = 0.0,
    batch: int = 1,
    path: str = "traffic",
) -> CrossingPlan:
    """Plan B crossings of a traffic, refusing what cannot run (docs/model.md §13).

    The run ends when every vehicle has left the deck (its last axle past the end it drives
    towards) or come to rest, plus ``tail_time``: N = max over the entries of their steps,
    each ceil(t / dt) (at constant speed ceil(travel / (v dt)), the fixed-speed plan's
    formula), plus ceil(tail_time / dt). The road table covers every axle's path positions
    over the run, 1 m beyond each end.

    Parameters
    ----------
    model : TrafficModel
        The discretised bridge and traffic.
    road_model : RoadModel
        The road band (the road table's spacing and memory, the wheel passing rate).
    tail_time : float
        Time simulated after the last vehicle has left the deck or stopped (s).
    batch : int
        Crossings run together (one road profile each).
    path : str
        Name of the traffic list, for the messages (``traffic[1].position``).

    Returns
    -------
    CrossingPlan
        Steps, road extent and spacing; ``start_position`` and ``exit_position`` are the
        first entry's (its front axle's path positions at the start and when its last axle
        leaves the deck).

    Raises
    ------
    ConfigError
        An entry that never reaches the deck (it starts beyond the end it drives away from,
        or stops before the deck), or whose front axle crosses the deck in fewer than
        :data:`~vbi_env.core.plan.MIN_DECK_STEPS` steps; more than
        :data:`~vbi_env.core.plan.MAX_STEPS` steps; a road table above
        :data:`~vbi_env.core.plan.MAX_ROAD_TABLE_BYTES`.
    """
    dt = model.dt
    per_entry = [_entry_steps(model, g, path) for g in range(model.traffic.n_entries)]
    tail = _tail_steps(dt, tail_time)
    steps = max(s for s, _ in per_entry) + tail
    if steps > MAX_STEPS:
        raise ConfigError(
            f"{path} = [{model.traffic.n_entries} vehicles] is not allowed: with dt = {dt:g} s "
            f"and tail_time = {tail_time:g} s the run would take {steps:.3g} steps (at most "
            f"{MAX_STEPS:.3g}); start the vehicles nearer the deck, or raise dt"
        )
    x_end, _, _ = model.entry_kinematics(steps * dt)
    x_min = float(np.min(model.entry_start - model.vehicle.lengths)) - _ROAD_MARGIN
    x_max = float(np.max(x_end)) + _ROAD_MARGIN
    _check_road_table(road_model, x_min, x_max, batch, path)
    check_time_step(model, max(top for _, top in per_entry), road_model, stacklevel=4)
    L = model.bridge.length
    return CrossingPlan(
        dt=dt,
        batch=int(batch),
        start_position=float(model.entry_start[0]),
        exit_position=L + float(model.vehicle.lengths[0]),
        tail_steps=tail,
        steps=steps,
        x_min=x_min,
        x_max=x_max,
        road_spacing=road_model.table_spacing,
    )


@dataclass(frozen=True)
class TrafficCase:
    """How :func:`vbi_env.simulate` runs a traffic: its model and the simulator's start.

    A single entry at constant speed whose front axle starts at or before the deck entrance
    it drives towards is the one-vehicle crossing of docs/model.md §7 (``approach_length`` =
    -p0, ``direction`` its sign), run as such (``single``: the compiled kernel takes it where
    it takes that crossing, and the floats are that crossing's); anything else runs on a
    :class:`TrafficModel`, whose simulator starts at position 0 and speed 0 (unused).

    Attributes
    ----------
    model : CoupledModel
        The model (a :class:`TrafficModel` unless ``single``).
    traffic : TrafficConfig
        The entries.
    single : bool
        Whether the case is the one-vehicle crossing.
    start, speed : float
        The simulator's start: front-axle path position (m) and speed (m/s).
    direction : int
        The simulator's direction (+1 or -1).
    """

    model: CoupledModel
    traffic: TrafficConfig
    single: bool
    start: float
    speed: float
    direction: int

    def plan(self, road_model: RoadModel, tail_time: float, batch: int) -> CrossingPlan:
        """Plan the run (:func:`~vbi_env.core.plan.plan_crossing` or :func:`plan_traffic`)."""
        if self.single:
            return plan_crossing(
                self.model,
                road_model,
                speed=self.speed,
                approach_length=-self.start,
                tail_time=tail_time,
                batch=batch,
                path="traffic[0]",
            )
        return plan_traffic(self.model, road_model, tail_time=tail_time, batch=batch)


def traffic_case(bridge, traffic, solver, monitor, *, single: bool = True) -> TrafficCase:
    """Return the :class:`TrafficCase` of a traffic list on a bridge (models cached).

    Parameters
    ----------
    bridge : config, preset name, dict, a built Bridge or None
        The bridge.
    traffic : sequence of Mapping or TrafficConfig
        The entries (:func:`vbi_env.config.traffic.coerce_traffic`).
    solver : SolverConfig, dict or None
        Time step and solver options.
    monitor : array_like or None
        Monitored deck positions (m).
    single : bool
        Whether a one-vehicle crossing may run as such (False: always a
        :class:`TrafficModel`, what the tests compare it with).

    Returns
    -------
    TrafficCase
        The model and the simulator's start.
    """
    tcfg = coerce_traffic(traffic)
    bcfg = bridge.config if isinstance(bridge, Bridge) else BridgeConfig.coerce(bridge)
    if single and tcfg.n_entries == 1 and tcfg.entries[0].acceleration == 0.0:
        e = tcfg.entries[0]
        start = e.position if e.direction == 1 else _bridge(bcfg).length - e.position
        if start <= 0.0:
            model = build_model(bcfg, e.vehicle, solver, monitor)
            return TrafficCase(model, tcfg, True, start, e.speed_magnitude, e.direction)
    model = build_traffic_model(bcfg, tcfg, solver, monitor)
    return TrafficCase(model, tcfg, False, 0.0, 0.0, 1)


def check_traffic_arguments(vehicle, speed, approach_length, direction) -> None:
    """Refuse (ConfigError) one-vehicle arguments of ``simulate`` beside ``traffic``.

    Each traffic entry carries its vehicle, start and speed, so ``vehicle``, ``headway``,
    ``speed``, ``approach_length`` and ``direction`` must stay at their defaults.
    """
    given = {
        "vehicle": (vehicle, None),
        "speed": (speed, 10.0),
        "approach_length": (approach_length, 0.0),
        "direction": (direction, 1),
    }
    for name, (value, default) in given.items():
        same = value is None if default is None else (value is not None and value == default)
        if not same:
            raise ConfigError(
                f"{name} = {value!r} is not allowed with traffic: each traffic entry gives its "
                "vehicle, start position (m), signed speed (m/s) and acceleration (m/s^2); "
                f"leave {name} at its default ({default!r}) or drop traffic"
            )
