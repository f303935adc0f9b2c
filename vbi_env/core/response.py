"""Responses from integrated states: monitored deflections, moments, contact forces, DAF.

Sign conventions of every output: deflection positive downward (m), bending moment sagging
positive (N m), contact force = tyre compression (N, negative means lift-off), vehicle
displacements upward from static equilibrium (m), road elevation upward (m). The impact
factor is paper Eq. 35: 1 + IM = R_D / R_S with R_D = max |dynamic deflection| and
R_S = max |static deflection| over the path actually travelled (static = influence line x
static axle loads, docs/model.md §8).
"""

from __future__ import annotations

import dataclasses
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field

import numpy as np

from vbi_env.config import ConfigError, check_keys, check_nonnegative, check_sequence
from vbi_env.core.integrators import ChunkStates
from vbi_env.core.model import CoupledModel, StepCoefficients

__all__ = [
    "DRIVE_BY_RECORDS",
    "NOISY_RECORDS",
    "RECORDABLE",
    "ChunkResponse",
    "RunningMaxima",
    "add_sensor_noise",
    "check_sensor_noise",
    "chunk_response",
    "contact_deflections",
    "noise_levels",
    "vehicle_accelerations",
]

#: Histories that ``simulate(record=...)`` can keep.
RECORDABLE = (
    "deflection",
    "velocity",
    "acceleration",
    "bending_moment",
    "static_deflection",
    "contact_force",
    "vehicle",
    "position",
    "vehicle_acceleration",
    "contact_response",
)

#: The drive-by records (docs/model.md §12) and the histories each one gives: the vehicle's
#: DOF accelerations, and the deck deflection and road elevation under each axle.
DRIVE_BY_RECORDS = {
    "vehicle_acceleration": ("vehicle_acceleration",),
    "contact_response": ("contact_deflection", "road_elevation"),
}


@dataclass
class RunningMaxima:
    """Per-crossing extremes accumulated over a run (arrays with leading batch axis B)."""

    dynamic_deflection: np.ndarray  # (B, n_mon) max |deflection| (m)
    static_deflection: np.ndarray  # (B, n_mon) max |static deflection| (m)
    dynamic_moment: np.ndarray  # (B, n_mon) max |M| (N m)
    static_moment: np.ndarray  # (B, n_mon)
    min_contact_force: np.ndarray  # (B, n) min tyre compression (N)
    max_body_acceleration: np.ndarray  # (B, n) max |body acceleration| (m/s^2)

    @classmethod
    def zeros(cls, batch: int, n_monitor: int, n_axles: int) -> RunningMaxima:
        """Return the extremes before a run: zero maxima, +inf minimum contact forces."""
        z = np.zeros((batch, n_monitor))
        return cls(
            z.copy(),
            z.copy(),
            z.copy(),
            z.copy(),
            np.full((batch, n_axles), np.inf),
            np.zeros((batch, n_axles)),
        )

    def take(self, rows) -> RunningMaxima:
        """Return copies of the rows ``rows``."""
        return RunningMaxima(
            *(getattr(self, f.name)[rows].copy() for f in dataclasses.fields(self))
        )

    def put(self, rows, other: RunningMaxima) -> None:
        """Write ``other`` (from :meth:`take`) back into the rows ``rows``."""
        for f in dataclasses.fields(self):
            getattr(self, f.name)[rows] = getattr(other, f.name)

    def reset(self, index) -> None:
        """Reset the extremes of the crossings ``index`` to their values before a run."""
        for name in ("dynamic_deflection", "static_deflection", "dynamic_moment", "static_moment"):
            getattr(self, name)[index] = 0.0
        self.min_contact_force[index] = np.inf
        self.max_body_acceleration[index] = 0.0

    @property
    def lift_off(self) -> np.ndarray:
        """(B,) True where a wheel lost contact with the road.

        Its tyre compression went tensile (linear contact: the force a real wheel cannot
        carry) or reached zero (unilateral contact: the wheel left the road).
        """
        return (self.min_contact_force <= 0.0).any(axis=1)

    def daf(self, quantity: str = "deflection") -> np.ndarray:
        """(B, n_mon) running R_D / R_S (nan where the static response is still zero)."""
        if quantity == "deflection":
            d, s = self.dynamic_deflection, self.static_deflection
        else:
            d, s = self.dynamic_moment, self.static_moment
        with np.errstate(invalid="ignore", divide="ignore"):
            return np.where(s > 0, d / np.where(s > 0, s, 1.0), np.nan)


@dataclass
class ChunkResponse:
    """Outputs of one chunk of m steps.

    Always present: ``max_deflection`` (B, n_mon) max |deflection| (m), ``max_body_acceleration``
    (B, n) max |body acceleration| (m/s^2) and ``min_contact_force`` (B, n) min tyre compression
    (N) within this chunk. Histories (m, B, ...) only when requested.
    """

    max_deflection: np.ndarray | None = None
    max_body_acceleration: np.ndarray | None = None
    min_contact_force: np.ndarray | None = None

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
    extras: dict = field(default_factory=dict)


def vehicle_accelerations(
    model: CoupledModel, s: np.ndarray, T: np.ndarray, fv_known: np.ndarray
) -> np.ndarray:
    """Return the vehicle DOF accelerations from the vehicle's equations of motion.

    z'' = M^-1 (f - K z - C z' - (contact DOFs) T): the one formula of the package for the
    accelerations of the vehicle DOFs, M^-1 applied by the vehicle's maps
    (:mod:`vbi_env.core.vehicle_model`; the body point above each axle is
    ``vehicle.maps.body_points(z'')``).

    Parameters
    ----------
    model : CoupledModel
        The coupled model (its vehicle matrices and state layout).
    s : numpy.ndarray
        States [q, q', z, z'], shape (..., S).
    T : numpy.ndarray
        Dynamic tyre forces (N, extension positive), shape (..., n).
    fv_known : numpy.ndarray
        Known vehicle forces (N, N m: engine, load transfer, pitch moments), broadcasting
        against (..., n_v).

    Returns
    -------
    numpy.ndarray
        DOF accelerations, upward (m/s^2; rad/s^2 for a pitch DOF), shape (..., n_v).
    """
    K, nv = model.n_modes, model.nv
    z = s[..., 2 * K : 2 * K + nv]
    zd = s[..., 2 * K + nv :]
    v = model.vehicle
    f = fv_known - z @ v.stiffness.T - zd @ v.damping.T
    f = np.array(np.broadcast_to(f, z.shape))
    for i, d in enumerate(v.contact_dof):
        f[..., d] -= T[..., i]
    return v.maps.accelerations(f)


def contact_deflections(phi: np.ndarray, q: np.ndarray) -> np.ndarray:
    """Return the deck deflection under each axle from the retained modes.

    w(x_i) = phi(x_i) . q, the deck displacement the tyre sees (docs/model.md §4: the static
    correction corrects the monitored outputs, not the contact), reported downward.

    Parameters
    ----------
    phi : numpy.ndarray
        Mode shapes at the axles (0 off the deck), shape (..., n, K).
    q : numpy.ndarray
        Modal coordinates, shape (..., K).

    Returns
    -------
    numpy.ndarray
        Deflection under each axle (m, positive downward; 0 off the deck), shape (..., n).
    """
    return -(phi @ q[..., None])[..., 0]


def chunk_response(
    model: CoupledModel,
    coef: StepCoefficients,
    states: ChunkStates,
    running: RunningMaxima,
    record: frozenset[str] = frozenset(),
    road_elevation: np.ndarray | None = None,
) -> ChunkResponse:
    """Update ``running`` with steps 1..m of a chunk and return the requested histories.

    ``road_elevation`` (m, (B, m, n)): the road under each axle at steps 1..m, needed for
    the ``"contact_response"`` record only.
    """
    K, nm = model.n_modes, model.n_monitor
    cols = model.output_columns
    T_hist = states.T
    m, B, _ = T_hist.shape
    ymax = states.Y_max
    np.maximum(
        running.dynamic_deflection, ymax[:, cols["deflection"]], out=running.dynamic_deflection
    )
    np.maximum(running.dynamic_moment, ymax[:, cols["bending_moment"]], out=running.dynamic_moment)
    np.maximum(
        running.max_body_acceleration,
        ymax[:, cols["body_acceleration"]],
        out=running.max_body_acceleration,
    )
    st_def = np.abs(coef.static_deflection[:, 1:]).max(axis=1)  # (Bk, nm)
    st_mom = np.abs(coef.static_moment[:, 1:]).max(axis=1)
    np.maximum(running.static_deflection, st_def, out=running.static_deflection)
    np.maximum(running.static_moment, st_mom, out=running.static_moment)
    W = model.static_loads
    min_contact = W - T_hist.max(axis=0)
    np.minimum(running.min_contact_force, min_contact, out=running.min_contact_force)

    out = ChunkResponse(
        max_deflection=ymax[:, cols["deflection"]].copy(),
        max_body_acceleration=ymax[:, cols["body_acceleration"]].copy(),
        min_contact_force=min_contact,
    )
    if not record:
        return out
    Y, s_hist = states.Y, states.s
    if "deflection" in record:
        out.deflection = Y[..., cols["deflection"]].copy()
    if "bending_moment" in record:
        out.bending_moment = Y[..., cols["bending_moment"]].copy()
    if "velocity" in record:
        out.velocity = s_hist[..., K : 2 * K] @ model.velocity_rows.T
    if "acceleration" in record:
        q, qd = s_hist[..., :K], s_hist[..., K : 2 * K]
        phi = np.swapaxes(coef.phi[:, 1:], 0, 1)  # (m, Bk, n, K)
        loads = -model.deck_loads(T_hist)
        fb = np.einsum("mbnk,mbn->mbk", np.broadcast_to(phi, (*T_hist.shape, K)), loads)
        qdd = -(model.omega**2) * q - 2 * model.zeta * model.omega * qd + fb
        out.acceleration = qdd @ model.deflection_rows.T
    if "static_deflection" in record:
        st = np.swapaxes(coef.static_deflection[:, 1:], 0, 1)
        out.static_deflection = np.broadcast_to(st, (m, B, nm)).copy()
    if "contact_force" in record:
        out.contact_force = W - T_hist
    if "vehicle" in record:
        nv = model.nv
        out.vehicle_displacement = s_hist[..., 2 * K : 2 * K + nv].copy()
        out.vehicle_velocity = s_hist[..., 2 * K + nv :].copy()
        out.body_acceleration = Y[..., cols["body_acceleration"]].copy()
    if "position" in record:
        out.position = np.broadcast_to(np.swapaxes(coef.positions[:, 1:, 0], 0, 1), (m, B)).copy()
    if "vehicle_acceleration" in record:
        fv = np.swapaxes(coef.fv_known[:, 1:], 0, 1)  # (m, Bk, nv)
        out.vehicle_acceleration = vehicle_accelerations(model, s_hist, T_hist, fv)
    if "contact_response" in record:
        phi = np.swapaxes(coef.phi[:, 1:], 0, 1)  # (m, Bk, n, K)
        out.contact_deflection = contact_deflections(phi, s_hist[..., :K])
        out.road_elevation = np.swapaxes(road_elevation, 0, 1).copy()
    return out


#: records that need the state history (the others come from the output pass)
STATE_RECORDS = frozenset({"velocity", "acceleration", "vehicle", *DRIVE_BY_RECORDS})


#: the histories sensor noise may be added to (their order numbers the noise streams)
NOISY_RECORDS = tuple(name for names in DRIVE_BY_RECORDS.values() for name in names)


def check_sensor_noise(
    sensor_noise: Mapping[str, float | Sequence[float]] | None, rec: frozenset[str]
) -> dict[str, np.ndarray]:
    """Check ``simulate``'s ``sensor_noise``: {drive-by history: sigma >= 0, or one per channel}.

    Parameters
    ----------
    sensor_noise : mapping or None
        ``{name: sigma}``, ``name`` in :data:`NOISY_RECORDS` and recorded by an entry of
        ``rec``; sigma (m/s^2 for accelerations, rad/s^2 on a pitch DOF; m for the contact
        histories) a number >= 0 or a sequence of them.
    rec : frozenset of str
        The requested ``record`` entries.

    Returns
    -------
    dict
        The sigmas as arrays, by history name (empty for None).

    Raises
    ------
    ConfigError
        Naming the key or value and what is allowed.
    """
    if sensor_noise is None:
        return {}
    if not isinstance(sensor_noise, Mapping):
        raise ConfigError(
            f"sensor_noise = {sensor_noise!r} is not allowed: must be a mapping "
            f"{{name: standard deviation}} with names from {', '.join(NOISY_RECORDS)}, or None"
        )
    check_keys(sensor_noise, NOISY_RECORDS, "sensor_noise")
    out = {}
    for name, sigma in sensor_noise.items():
        entry = next(e for e, names in DRIVE_BY_RECORDS.items() if name in names)
        if entry not in rec:
            raise ConfigError(
                f"sensor_noise[{name!r}] = {sigma!r} is not allowed: {name} is recorded by "
                f"record entry {entry!r}, which record = {sorted(rec)!r} does not request"
            )
        unit = "m/s^2" if name == "vehicle_acceleration" else "m"
        if isinstance(sigma, int | float | np.integer | np.floating):
            out[name] = np.array([check_nonnegative(f"sensor_noise[{name!r}]", sigma, unit)])
        else:
            items = check_sequence(f"sensor_noise[{name!r}]", sigma, min_len=1)
            out[name] = np.array(
                [
                    check_nonnegative(f"sensor_noise[{name!r}][{i}]", v, unit)
                    for i, v in enumerate(items)
                ]
            )
    return out


def noise_levels(noise: dict[str, np.ndarray], model: CoupledModel) -> dict[str, np.ndarray]:
    """Return the per-channel sigmas (n_v or n channels) of ``noise``; all-zero ones dropped.

    Raises
    ------
    ConfigError
        If a sequence of sigmas does not have one per channel.
    """
    out = {}
    for name, sigma in noise.items():
        channels = model.nv if name == "vehicle_acceleration" else model.n_axles
        what = "vehicle DOFs" if name == "vehicle_acceleration" else "axles"
        if sigma.size not in (1, channels):
            raise ConfigError(
                f"sensor_noise[{name!r}] = {sigma.tolist()!r} is not allowed: give one "
                f"standard deviation or one per channel ({channels} {what})"
            )
        if np.any(sigma > 0):
            out[name] = np.broadcast_to(sigma, (channels,))
    return out


def add_sensor_noise(
    arrays: dict[str, np.ndarray],
    sigmas: dict[str, np.ndarray],
    noise_seed: int,
    keys: Sequence[int],
) -> None:
    """Add N(0, sigma^2) to the histories ``sigmas`` names, in place, one stream per crossing.

    Crossing i's stream of history j (its index in :data:`NOISY_RECORDS`) is
    ``numpy.random.default_rng(numpy.random.SeedSequence(noise_seed, spawn_key=(keys[i], j)))``.

    Parameters
    ----------
    arrays : dict
        Histories (B, N_r, channels) by name.
    sigmas : dict
        Standard deviations per channel (:func:`noise_levels`), by name.
    noise_seed : int
        The seed (>= 0).
    keys : sequence of int
        One key >= 0 per crossing (its road seed, or its index).
    """
    for j, name in enumerate(NOISY_RECORDS):
        if name not in sigmas:
            continue
        a = arrays[name]  # (B, N_r, channels)
        for i, key in enumerate(keys):
            rng = np.random.default_rng(np.random.SeedSequence(noise_seed, spawn_key=(int(key), j)))
            a[i] += sigmas[name] * rng.standard_normal(a.shape[1:])
