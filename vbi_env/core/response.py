"""Responses from integrated states: monitored deflections, moments, contact forces, DAF.

Sign conventions of every output: deflection positive downward (m), bending moment sagging
positive (N m), contact force = tyre compression (N, negative means lift-off), vehicle
displacements upward from static equilibrium (m). The impact factor is paper Eq. 35:
1 + IM = R_D / R_S with R_D = max |dynamic deflection| and R_S = max |static deflection| over
the path actually travelled (static = influence line x static axle loads, docs/model.md §8).
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass, field

import numpy as np

from vbi_env.core.integrators import ChunkStates
from vbi_env.core.model import CoupledModel, StepCoefficients

__all__ = ["RECORDABLE", "ChunkResponse", "RunningMaxima", "chunk_response"]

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
)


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
    extras: dict = field(default_factory=dict)


def vehicle_accelerations(
    model: CoupledModel, s: np.ndarray, T: np.ndarray, fv_known: np.ndarray
) -> np.ndarray:
    """Vehicle DOF accelerations (m/s^2) from states (..., S), forces (..., n), known forces."""
    K, nv = model.n_modes, model.nv
    z = s[..., 2 * K : 2 * K + nv]
    zd = s[..., 2 * K + nv :]
    v = model.vehicle
    f = fv_known - z @ v.stiffness.T - zd @ v.damping.T
    f = np.array(np.broadcast_to(f, z.shape))
    for i, d in enumerate(v.contact_dof):
        f[..., d] -= T[..., i]
    if model.rigid:  # a rigid-body vehicle's coupled mass matrix (docs/model.md §6)
        return f @ model.vehicle_mass_inverse.T
    return f / v.dof_mass


def chunk_response(
    model: CoupledModel,
    coef: StepCoefficients,
    states: ChunkStates,
    running: RunningMaxima,
    record: frozenset[str] = frozenset(),
) -> ChunkResponse:
    """Update ``running`` with steps 1..m of a chunk and return the requested histories."""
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
    return out


#: records that need the state history (the others come from the output pass)
STATE_RECORDS = frozenset({"velocity", "acceleration", "vehicle"})
