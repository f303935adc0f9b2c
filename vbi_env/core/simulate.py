"""``simulate``: a batch of seeded fixed-speed crossings in one call -> :class:`CrossingResult`.

``simulate`` runs with one BLAS thread by default (``blas_threads=1``, through threadpoolctl):
the per-step matrix products are small, so more threads gain nothing on an idle machine and
cost several times the run time beside other busy processes. Every model is built under one
BLAS thread whoever builds it (``build_model``; the generalized eigenproblem rounds differently
under another thread count: about 1e-9 relative in the frequencies, 1e-8 in a DAF), so a call
gives the same numbers bit for bit whatever ``OPENBLAS_NUM_THREADS`` (or the like) the process
started with.

Other paths to the same crossings agree to :data:`REPRODUCIBILITY_RTOL` (relative, in the
DAFs, deflections and moments; in the smallest tyre force relative to the static axle load),
not always bit for bit: the compiled kernel instead of the numpy path (``record``, batch size:
~1e-15), and another machine (the policy: :mod:`vbi_env.core.reproducibility`).
"""

from __future__ import annotations

import inspect
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field, fields

import numpy as np

from vbi_env.config import (
    ConfigError,
    RoadConfig,
    ScenarioConfig,
    SolverConfig,
    check_int,
    check_keys,
    check_sequence,
)
from vbi_env.config.platoon import with_headway
from vbi_env.core.plan import build_model, check_monitors, plan_crossing
from vbi_env.core.reproducibility import DEFAULT_BLAS_THREADS, REPRODUCIBILITY_RTOL, blas_limit
from vbi_env.core.response import (
    RECORDABLE,
    add_sensor_noise,
    check_sensor_noise,
    contact_deflections,
    noise_levels,
    vehicle_accelerations,
)
from vbi_env.core.road import RoadModel, RoadProfile
from vbi_env.core.simulator import Simulator
from vbi_env.core.traffic import check_traffic_arguments, traffic_case

__all__ = [
    "DEFAULT_BLAS_THREADS",
    "MAX_CHUNK_STEPS",
    "REPRODUCIBILITY_RTOL",
    "CrossingResult",
    "blas_limit",
    "simulate",
]

#: Most steps per batched call of ``simulate`` (``chunk_steps``; memory grows with it).
MAX_CHUNK_STEPS = 100_000


def _check_profiles(profiles, road_model: RoadModel) -> list[RoadProfile]:
    """Check ``profiles``: RoadProfiles sharing one set of harmonics, in the road's band.

    A non-empty list, every rough profile with the wavenumbers of the first one, within the
    road model's band (which sets the road table's spacing and the dt check).
    """
    items = check_sequence("profiles", profiles, min_len=1)
    first = None
    top = float(road_model.wavenumbers.max())
    for i, p in enumerate(items):
        if not isinstance(p, RoadProfile):
            raise ConfigError(f"profiles[{i}] = {p!r} is not allowed: must be a RoadProfile")
        if p.smooth:
            continue
        if first is None:
            first = p.wavenumbers
        elif p.wavenumbers.shape != first.shape or not np.array_equal(p.wavenumbers, first):
            raise ConfigError(
                f"profiles[{i}].wavenumbers = {p.wavenumbers!r} is not allowed: every rough "
                "profile of a batch must have the wavenumbers of the first one"
            )
        if p.wavenumbers.max() > top * (1 + 1e-9):
            raise ConfigError(
                f"profiles[{i}].wavenumbers = up to {p.wavenumbers.max():.4g} rad/m is not "
                f"allowed: the road model's band ends at {top:.4g} rad/m (it sets the road "
                "table's spacing); pass a road config whose band covers the profiles"
            )
    return items


@dataclass
class CrossingResult:
    """Results of a batch of B crossings (SI units, histories on the time grid ``time``).

    B crossings, N steps, n_mon monitored points, n axles (of every vehicle of a platoon,
    front to rear: ``axle_vehicle`` says whose), n_v vehicle DOFs. The DAF is
    nan where the static response at the point stays zero. Histories (B, N_r, ...) are present
    when recorded (``simulate(record=...)``), else None; they are sampled on ``time``, every
    ``record_interval``-th step: N_r = N // record_interval + 1 (N + 1 by default).

    Attributes
    ----------
    seeds : list of int
        Seed of each crossing's road (-1 where ``profiles`` were given), length B.
    time : numpy.ndarray
        Times of the recorded samples (s), steps 0, k, 2k, ... (k = ``record_interval``),
        shape (N_r,).
    monitor : numpy.ndarray
        Monitored deck positions (m), shape (n_mon,); the first is the primary point.
    daf : numpy.ndarray
        1 + IM = R_D / R_S of the deflection at the primary monitored point (paper Eq. 35),
        shape (B,).
    daf_all, daf_moment : numpy.ndarray
        The same for every monitored point, deflection or bending moment, shape (B, n_mon).
    max_dynamic_deflection, max_static_deflection : numpy.ndarray
        Largest |deflection| (m), dynamic and static, shape (B, n_mon).
    max_dynamic_moment, max_static_moment : numpy.ndarray
        Largest |bending moment| (N m), dynamic and static, shape (B, n_mon).
    min_contact_force : numpy.ndarray
        Smallest tyre compression of each axle (N), shape (B, n).
    lift_off : numpy.ndarray
        True where a wheel lost contact (its tyre compression reached zero or went tensile),
        shape (B,).
    speed : float
        The constant speed (m/s); with ``traffic``, the first entry's speed at t = 0 (m/s,
        its magnitude).
    model_info : dict
        The coupled model: ``modes``, ``full_model``, ``highest_mode_hz`` (Hz),
        ``state_size``.
    deflection : numpy.ndarray or None
        Deck deflection at the monitored points (m, positive downward), (B, N_r, n_mon).
    velocity : numpy.ndarray or None
        Its rate (m/s, positive downward), (B, N_r, n_mon).
    acceleration : numpy.ndarray or None
        Deck acceleration at the monitored points (m/s^2, positive downward), (B, N_r, n_mon).
    bending_moment : numpy.ndarray or None
        Bending moment at the monitored points (N m, sagging positive), (B, N_r, n_mon).
    static_deflection : numpy.ndarray or None
        Static deflection under the axle loads where they are (m), (B, N_r, n_mon).
    contact_force : numpy.ndarray or None
        Tyre compression (N; negative is lift-off), (B, N_r, n).
    vehicle_displacement, vehicle_velocity : numpy.ndarray or None
        Vehicle DOFs (m, rad; m/s, rad/s; upward, from static equilibrium), (B, N_r, n_v)
        (``record`` entry ``"vehicle"``).
    body_acceleration : numpy.ndarray or None
        Vertical acceleration of the body above each axle (m/s^2), (B, N_r, n)
        (``"vehicle"``).
    position : numpy.ndarray or None
        Front-axle path position (m, 0 at the deck entrance; with ``traffic``, the first
        entry's front axle along its path), (B, N_r).
    vehicle_acceleration : numpy.ndarray or None
        Acceleration of every vehicle DOF (m/s^2; rad/s^2 for a pitch DOF; upward, the DOFs
        of ``vehicle_displacement``), (B, N_r, n_v) (``record`` entry
        ``"vehicle_acceleration"``; sensor noise added where ``sensor_noise`` says).
    contact_deflection : numpy.ndarray or None
        Deck deflection under each axle (m, positive downward, the retained modes' deck that
        the tyre rides; 0 while the axle is off the deck), (B, N_r, n) (``"contact_response"``).
    road_elevation : numpy.ndarray or None
        Road elevation under each axle (m, upward; the profile the solver uses, tyre patch
        filter included), (B, N_r, n) (``"contact_response"``).
    axle_vehicle : numpy.ndarray
        Index of the vehicle of each axle (0: the front one; all 0 for one vehicle; with
        ``traffic``, the vehicles in entry order, a platoon's members one by one), (n,).
    static_axle_loads : numpy.ndarray
        Static axle loads (N, front to rear), (n,).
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
    vehicle_acceleration: np.ndarray | None = None
    contact_deflection: np.ndarray | None = None
    road_elevation: np.ndarray | None = None
    axle_vehicle: np.ndarray = field(default_factory=lambda: np.zeros(0, dtype=int))
    static_axle_loads: np.ndarray = field(default_factory=lambda: np.zeros(0))

    @property
    def n_vehicles(self) -> int:
        """Number of vehicles on the lane (1 unless a platoon)."""
        return int(self.axle_vehicle.max()) + 1 if self.axle_vehicle.size else 1

    def per_vehicle(self, per_axle: np.ndarray, reduce=np.min) -> np.ndarray:
        """Reduce a per-axle array (..., n) to one value per vehicle (..., n_vehicles).

        E.g. ``per_vehicle(min_contact_force)`` is each truck's smallest tyre force (N) and
        ``per_vehicle(static_axle_loads, np.sum)`` each truck's weight (N).
        """
        a = np.asarray(per_axle)
        return np.stack(
            [reduce(a[..., self.axle_vehicle == k], axis=-1) for k in range(self.n_vehicles)],
            axis=-1,
        )

    @property
    def contact_profile(self) -> np.ndarray | None:
        """Height of each tyre's contact point (m, upward), (B, N_r, n), or None.

        ``road_elevation - contact_deflection``: the road profile on the deflected deck that
        each tyre rides (the road alone off the deck); None unless ``"contact_response"`` was
        recorded.
        """
        if self.road_elevation is None or self.contact_deflection is None:
            return None
        return self.road_elevation - self.contact_deflection

    @property
    def im(self) -> np.ndarray:
        """Impact factor IM = daf - 1."""
        return self.daf - 1.0

    def __len__(self) -> int:
        """Return the number of crossings B."""
        return len(self.daf)


_SOLVER_KEYS = tuple(f.name for f in fields(SolverConfig))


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
    items = check_sequence("record", record)
    for i, name in enumerate(items):
        if not isinstance(name, str):
            raise ConfigError(
                f"record[{i}] = {name!r} is not allowed: choose from {', '.join(RECORDABLE)}"
            )
    rec = frozenset(items)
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
    headway=None,
    traffic=None,
    seeds=None,
    profiles: Sequence[RoadProfile] | None = None,
    approach_length: float = 0.0,
    tail_time: float = 0.0,
    direction: int = 1,
    monitor=None,
    record=("deflection", "contact_force"),
    record_interval: int = 1,
    sensor_noise: Mapping[str, float | Sequence[float]] | None = None,
    noise_seed: int = 0,
    chunk_steps: int = 256,
    progress: Callable[[int, int], None] | None = None,
    blas_threads: int | None = DEFAULT_BLAS_THREADS,
    **solver,
) -> CrossingResult:
    """Run one crossing per seed, all in one batched call.

    Parameters
    ----------
    bridge, vehicle, road
        Preset name, dict or config (defaults: the paper's bridge, truck and a smooth road);
        a built :class:`~vbi_env.core.Bridge`, :class:`~vbi_env.core.IndependentAxleVehicle` or
        :class:`~vbi_env.core.RoadModel` too. ``vehicle`` may be a platoon, several
        independent-axle vehicles in one lane at one speed: ``{"vehicles": [v1, v2, ...],
        "headway": [h1, ...]}`` with the gaps h (m) from the rear axle of each vehicle to the
        front axle of the next (docs/model.md §10, :mod:`vbi_env.config.platoon`), or a list
        ``[v1, v2, ...]`` with ``headway``.
    speed : float
        Constant speed (m/s).
    headway : float or sequence of float, optional
        With a list of vehicles: the n - 1 gaps (m, one number: every gap), rear axle to the
        next front axle; ``vehicle=[v1, v2], headway=[h]`` is the platoon table
        ``{"vehicles": [v1, v2], "headway": [h]}``.
    traffic : sequence of mapping, optional
        Vehicles of any kind, each with its own start and motion, instead of ``vehicle``,
        ``speed``, ``approach_length`` and ``direction`` (which then stay at their defaults):
        ``[{"vehicle": v, "position": x0, "speed": v0, "acceleration": a}, ...]`` with x0 the
        deck coordinate of the front axle at t = 0 (m; on the deck or beyond either end), v0
        the signed speed (m/s; < 0 drives towards x = 0, facing that way) and a the constant
        acceleration along the direction of travel (m/s^2, default 0; < 0 brakes, with the
        stop rule). The run ends when every vehicle has left the deck or stopped, plus
        ``tail_time``; R_S (the DAF's denominator) is the static response of the same
        traffic along the same paths (docs/model.md §13, :mod:`vbi_env.core.traffic`).
    seeds : int or sequence of int, optional
        Each seed s draws its road from ``numpy.random.default_rng(s)`` (default:
        ``seeds=0``), one crossing per seed.
    profiles : sequence of RoadProfile, optional
        The profiles directly instead (RoadProfile objects sharing one set of wavenumbers
        within the road's band; not together with ``seeds``).
    approach_length : float
        Road before the deck (m): the front axle starts this far before the entrance.
    tail_time : float
        Time (s) simulated after the last axle has left the deck.
    direction : int
        +1 drives from deck x = 0 towards the far end, -1 from the far end back (the road is
        laid along the path).
    monitor : float or sequence of float, optional
        Monitored deck positions (m); the first is the primary point (default: midspan of
        span 1, its quarter points, then midspan and quarter points of later spans).
    record : str or sequence of str
        Histories to keep (see :data:`vbi_env.core.response.RECORDABLE`, ``"all"`` or
        ``()``); ``"vehicle_acceleration"`` and ``"contact_response"`` are the drive-by
        records (docs/model.md §12).
    record_interval : int
        Keep every k-th step of the histories (k >= 1 steps; the sampling rate is
        1 / (k dt) Hz): steps 0, k, 2k, ... <= N, on ``CrossingResult.time``. Point samples
        of the solution, with no anti-aliasing filter; the DAF, the extremes and the physics
        use every step whatever k.
    sensor_noise : mapping, optional
        Gaussian measurement noise added to drive-by records after the run, never to the
        physics: ``{name: sigma}`` with ``name`` one of ``"vehicle_acceleration"`` (sigma in
        m/s^2; rad/s^2 for a pitch DOF), ``"contact_deflection"``, ``"road_elevation"`` (m),
        a record requested in ``record``; sigma >= 0 is the standard deviation of every
        sample (not a density: it does not change with ``record_interval``), one number for
        every channel or one per channel (n_v DOFs, n axles).
    noise_seed : int
        Seed of the noise (>= 0): the noise of a crossing and record is drawn from
        ``numpy.random.default_rng(numpy.random.SeedSequence(noise_seed, spawn_key=(c, j)))``
        with c the crossing's road seed (its index when ``profiles`` are given) and j the
        record's index in ``("vehicle_acceleration", "contact_deflection",
        "road_elevation")``, so the same seeds give the same noise, whatever the batch.
    chunk_steps : int
        Steps per batched call (memory grows with it), at most :data:`MAX_CHUNK_STEPS`.
    progress : callable, optional
        Called as ``progress(done, total)`` (steps) after each chunk.
    blas_threads : int or None
        BLAS threads during the call, model build included (default
        :data:`DEFAULT_BLAS_THREADS` = 1: see the module docstring); None leaves the BLAS
        libraries' own setting (``OPENBLAS_NUM_THREADS`` and the like). The setting is
        restored when the call returns.
    **solver
        ``dt`` (s), ``integrator``, ``modes``, ``modal_cutoff`` (Hz), ``interaction``,
        ``initial_state``, ``contact``, ``rk_rtol``, ``rk_atol``
        (:class:`vbi_env.config.SolverConfig`).

    Returns
    -------
    CrossingResult
        The DAFs, extremes and recorded histories of the B crossings (SI units).

    Raises
    ------
    ConfigError
        If an argument is unknown or a value is not allowed (the message names it, the value
        and what is allowed), before anything is computed.
    """
    check_keys(solver, [*_SOLVER_KEYS, *_SIMULATE_ARGS], "simulate")  # typos of any argument
    if blas_threads is not None:
        blas_threads = check_int("blas_threads", blas_threads, low=1)
    vehicle = with_headway(vehicle, headway)
    if traffic is not None:
        check_traffic_arguments(vehicle, speed, approach_length, direction)
    with blas_limit(blas_threads):
        return _simulate(
            bridge,
            vehicle,
            traffic,
            road,
            speed,
            seeds,
            profiles,
            approach_length,
            tail_time,
            direction,
            monitor,
            record,
            record_interval,
            sensor_noise,
            noise_seed,
            chunk_steps,
            progress,
            solver,
        )


_SIMULATE_ARGS = tuple(name for name in inspect.signature(simulate).parameters if name != "solver")


def _simulate(
    bridge,
    vehicle,
    traffic,
    road,
    speed,
    seeds,
    profiles,
    approach_length,
    tail_time,
    direction,
    monitor,
    record,
    record_interval,
    sensor_noise,
    noise_seed,
    chunk_steps,
    progress,
    solver,
) -> CrossingResult:
    """Check the arguments, plan and run the crossings (:func:`simulate`'s body)."""
    scen = ScenarioConfig.coerce(
        {
            "speed": speed,
            "approach_length": approach_length,
            "tail_time": tail_time,
            "direction": direction,
            "monitor": monitor,
        },
        "simulate",
    )
    rec = _record(record)
    interval = check_int("record_interval", record_interval, low=1)
    noise = check_sensor_noise(sensor_noise, rec)
    noise_seed = check_int("noise_seed", noise_seed, low=0)
    chunk_steps = check_int("chunk_steps", chunk_steps, low=1, high=MAX_CHUNK_STEPS)
    if progress is not None and not callable(progress):
        raise ConfigError(f"progress = {progress!r} is not allowed: must be a callable or None")
    case = None if traffic is None else traffic_case(bridge, traffic, solver, scen.monitor)
    model = build_model(bridge, vehicle, solver, scen.monitor) if case is None else case.model
    check_monitors(model)
    sigmas = noise_levels(noise, model)
    road_model = road if isinstance(road, RoadModel) else RoadModel(RoadConfig.coerce(road))
    if profiles is None:
        seed_list = _seeds(0 if seeds is None else seeds)
    else:
        if seeds is not None:
            raise ConfigError(f"seeds = {seeds!r} is not allowed: give seeds or profiles, not both")
        profiles = _check_profiles(profiles, road_model)
        seed_list = [-1] * len(profiles)
    B = len(seed_list)
    if case is None:
        plan = plan_crossing(
            model,
            road_model,
            speed=scen.speed,
            approach_length=scen.approach_length,
            tail_time=scen.tail_time,
            batch=B,
        )
        start, speed, direction = -scen.approach_length, scen.speed, scen.direction
    else:  # a traffic (docs/model.md §13): the one-vehicle crossing, or a TrafficModel
        plan = case.plan(road_model, scen.tail_time, B)
        start, speed, direction = case.start, case.speed, case.direction
    N = plan.steps
    if profiles is None:
        profiles = [road_model.sample(np.random.default_rng(s)) for s in seed_list]
    sim = Simulator(model, road_model, B, x_min=plan.x_min, x_max=plan.x_max, direction=direction)
    sim.reset(profiles, start, speed)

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
        # the chunk's steps done+1 .. done+m: keep those that are multiples of the interval
        kept = slice((-(done + 1)) % interval, None, interval) if interval > 1 else None
        done += m
        for name in _HISTORIES:
            value = getattr(resp, name)
            keep(name, value if kept is None or value is None else value[kept])
        if progress is not None:
            progress(done, N)
    run = sim.running
    arrays = {k: np.swapaxes(np.concatenate(v, axis=0), 0, 1) for k, v in hist.items()}
    if sigmas:
        noise_keys = seed_list if seed_list[0] >= 0 else list(range(B))
        add_sensor_noise(arrays, sigmas, noise_seed, noise_keys)
    daf_all = run.daf("deflection")
    return CrossingResult(
        seeds=seed_list,
        time=np.arange(0, N + 1, interval) * model.dt,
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
        speed=scen.speed if case is None else case.traffic.entries[0].speed_magnitude,
        model_info=model.describe(),
        axle_vehicle=model.vehicle.axle_vehicle.copy(),
        static_axle_loads=np.array(model.static_loads, dtype=float),
        **arrays,
    )


#: the ChunkResponse histories ``simulate`` keeps, in their CrossingResult order
_HISTORIES = (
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
    "vehicle_acceleration",
    "contact_deflection",
    "road_elevation",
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
        moment = m.monitored(sim.s, sim.T, sim.x, sim.direction, time=sim.time)[:, m.n_monitor :]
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
        # the body above each axle, as the later steps' outputs (the vehicle's maps)
        keep("body_acceleration", m.vehicle.maps.body_points(acc)[None])
    if "position" in rec:  # the (first vehicle's) front axle's path position
        keep("position", coef.positions[None, :, 0, 0].copy())
    if "vehicle_acceleration" in rec:
        keep(
            "vehicle_acceleration",
            vehicle_accelerations(m, sim.s, sim.T, coef.fv_known[:, 0])[None],
        )
    if "contact_response" in rec:
        keep("contact_deflection", contact_deflections(coef.phi[:, 0], sim.s[:, m.iq])[None])
        road_r, _ = sim.roads.evaluate(coef.positions[:, 0], per_profile=True)
        keep("road_elevation", road_r[None])
