"""Finite-element bridge deck: 2-node Hermite Euler-Bernoulli elements (paper Eqs. 10-12).

Nodal unknowns are the vertical displacement w (m, positive upward, the paper's sign) and the
rotation theta = dw/dx (rad). Matrices are the consistent mass and the exact beam stiffness
(Zienkiewicz; paper ref. [14]). Supports are rigid pins (eliminated), clamps, or springs.
Damaged zones scale the flexural rigidity and the mass per length of the elements between
their edges, which are nodes (docs/model.md §11). Damping is Rayleigh, C = a M + b K, which is
classical, so the modal transformation of the full model is exact.
"""

from __future__ import annotations

import itertools
from dataclasses import dataclass
from functools import cached_property

import numpy as np
import scipy.linalg

from vbi_env.config import (
    BridgeConfig,
    ConfigError,
    SegmentConfig,
    SupportConfig,
    config_to_dict,
)
from vbi_env.core.reproducibility import DEFAULT_BLAS_THREADS, blas_limit

__all__ = ["Bridge", "build_bridge", "hermite_shape"]

_NODE_TOL = 1e-9
#: Shortest distance between segment ends/supports, as a fraction of ``element_length``.
MIN_ELEMENT_FRACTION = 0.01
#: Largest eps x (highest / lowest eigenvalue) of a mesh: beyond it the first mode is noise.
MAX_EIGEN_SPREAD = 0.05 / np.finfo(float).eps


def hermite_shape(xi: np.ndarray, length: np.ndarray, derivative: int = 0) -> np.ndarray:
    """Hermite cubic shape functions N1..N4 (w1, theta1, w2, theta2) at local xi in [0, 1].

    ``derivative`` 0, 1 or 2 gives d^k N / dx^k (x in m). Shape (..., 4). Paper Eq. 23.
    """
    xi = np.asarray(xi, dtype=float)
    L = np.asarray(length, dtype=float)
    if derivative == 0:
        xi2 = xi * xi
        xi3 = xi2 * xi
        return np.stack(
            [1 - 3 * xi2 + 2 * xi3, L * (xi - 2 * xi2 + xi3), 3 * xi2 - 2 * xi3, L * (xi3 - xi2)],
            axis=-1,
        )
    if derivative == 1:
        xi2 = xi * xi
        return np.stack(
            [
                (6 * xi2 - 6 * xi) / L,
                1 - 4 * xi + 3 * xi2,
                (6 * xi - 6 * xi2) / L,
                3 * xi2 - 2 * xi,
            ],
            axis=-1,
        )
    if derivative == 2:
        return np.stack(
            [(12 * xi - 6) / L**2, (6 * xi - 4) / L, (6 - 12 * xi) / L**2, (6 * xi - 2) / L],
            axis=-1,
        )
    raise ValueError(f"derivative = {derivative!r} is not allowed: must be 0, 1 or 2")


def _element_matrices(length: float, ei: float, rho_a: float) -> tuple[np.ndarray, np.ndarray]:
    """Consistent mass and stiffness of one Hermite beam element (kg, N/m units)."""
    L = length
    m = (
        rho_a
        * L
        / 420.0
        * np.array(
            [
                [156, 22 * L, 54, -13 * L],
                [22 * L, 4 * L * L, 13 * L, -3 * L * L],
                [54, 13 * L, 156, -22 * L],
                [-13 * L, -3 * L * L, -22 * L, 4 * L * L],
            ]
        )
    )
    k = (
        ei
        / L**3
        * np.array(
            [
                [12, 6 * L, -12, 6 * L],
                [6 * L, 4 * L * L, -6 * L, 2 * L * L],
                [-12, -6 * L, 12, -6 * L],
                [6 * L, 2 * L * L, -6 * L, 4 * L * L],
            ]
        )
    )
    return m, k


@dataclass(frozen=True)
class _Layout:
    segments: tuple[SegmentConfig, ...]
    supports: tuple[SupportConfig, ...]
    spans: tuple[tuple[float, float], ...]


def _layout(cfg: BridgeConfig) -> _Layout:
    """Segments, supports and main-span ranges from the shorthand or the general form."""
    if cfg.segments:
        xs = sorted(s.x for s in cfg.supports)
        # a deck on one support line (a cantilever) is one span: the whole deck
        spans = tuple(itertools.pairwise(xs)) or ((0.0, sum(s.length for s in cfg.segments)),)
        return _Layout(cfg.segments, tuple(sorted(cfg.supports, key=lambda s: s.x)), spans)
    kv, kr = cfg.support_vertical_stiffness, cfg.support_rotational_stiffness
    segs: list[SegmentConfig] = []
    sups: list[float] = []
    spans: list[tuple[float, float]] = []
    x = 0.0
    link = cfg.link_slab
    for i, span in enumerate(cfg.spans):
        segs.append(
            SegmentConfig(
                span, cfg.youngs_modulus[i], cfg.density[i], cfg.area[i], cfg.second_moment[i]
            )
        )
        spans.append((x, x + span))
        if link is None or link.supports == "span-ends" or i == 0:
            sups.append(x)
        x += span
        if link is None or link.supports == "span-ends" or i == len(cfg.spans) - 1:
            sups.append(x)
        if link is not None and i < len(cfg.spans) - 1:
            e = link.youngs_modulus if link.youngs_modulus is not None else cfg.youngs_modulus[i]
            rho = link.density if link.density is not None else cfg.density[i]
            segs.append(SegmentConfig(link.length, e, rho, link.area, link.second_moment))
            if link.supports == "centre":
                sups.append(x + 0.5 * link.length)
            x += link.length
    unique = sorted(set(round(s, 12) for s in sups))
    supports = tuple(SupportConfig(s, kv, kr) for s in unique)
    return _Layout(tuple(segs), supports, tuple(spans))


class Bridge:
    """A meshed bridge deck with its constant mass, stiffness and damping matrices.

    Built with :func:`build_bridge`. Positions ``x`` are in m from the deck start; loads in N
    (positive downward); returned deflections in m positive downward, rotations in rad,
    bending moments in N m (sagging positive), frequencies in Hz.

    Parameters
    ----------
    config : BridgeConfig
        The validated bridge configuration.

    Attributes
    ----------
    length : float
        Deck length (m).
    nodes : numpy.ndarray
        Node positions (m), shape (n_elements + 1,).
    element_length : numpy.ndarray
        Element lengths (m), shape (n_elements,).
    element_ei, element_mass : numpy.ndarray
        Flexural rigidity EI (N m^2) and mass per length (kg/m) of each element, damage
        included, shape (n_elements,).
    element_zone : numpy.ndarray
        Index in ``config.damage`` of the damaged zone each element lies in (-1: none),
        shape (n_elements,).
    n_dofs : int
        Number of DOFs of the full model (w and theta at each node: 2 x nodes).
    free_dofs, fixed_dofs : numpy.ndarray
        Indices of the unrestrained and the restrained (rigid) DOFs.
    mass_matrix, stiffness_matrix : numpy.ndarray
        Consistent mass (kg, kg m, kg m^2) and stiffness (N/m, N, N m) on the free DOFs.

    Raises
    ------
    ConfigError
        If the mesh is ill-conditioned (structural breaks or damaged-zone edges closer than
        1 % of ``element_length``) or the supports leave the deck a mechanism.
    """

    def __init__(self, config: BridgeConfig):
        self.config = config
        layout = _layout(config)
        self.segments = layout.segments
        self.supports = layout.supports
        self.span_ranges = layout.spans
        self.length = float(sum(s.length for s in self.segments))
        self._mesh()
        self._assemble()

    # ---------------------------------------------------------------- mesh and assembly
    def _mesh(self) -> None:
        h = self.config.element_length
        bounds = np.concatenate([[0.0], np.cumsum([s.length for s in self.segments])])
        # structural breaks (segment ends, supports, damaged-zone edges) must be nodes; an
        # element much shorter than the others would make the eigen-analysis lose all precision
        # (a support within rounding of a segment end is on it: no sliver element between them)
        structural = set(np.round(bounds, 12).tolist())
        for sup in self.supports:
            if np.min(np.abs(bounds - sup.x)) > _NODE_TOL:
                structural.add(round(sup.x, 12))
        edges = self._damage_edges(structural)
        structural = sorted(structural)
        for a, b in itertools.pairwise(structural):
            if b - a < MIN_ELEMENT_FRACTION * h:
                if a in edges or b in edges:
                    raise self._zone_sliver(a, b, edges)
                raise ConfigError(
                    f"bridge.element_length = {h!r} is not allowed: segment ends/supports at "
                    f"{a:g} m and {b:g} m are {b - a:.3g} m apart, less than "
                    f"{MIN_ELEMENT_FRACTION:g} x element_length (an ill-conditioned mesh); move "
                    "them together or further apart, or use shorter elements"
                )
        breaks = set(structural)
        for a, b in self.span_ranges:  # nodes at the quarter points, unless a break is close
            for f in (0.25, 0.5, 0.75):
                q = round(a + f * (b - a), 12)
                if all(abs(q - x) >= 0.25 * h for x in structural):
                    breaks.add(q)
        breaks = np.array(sorted(breaks))
        nodes = [breaks[0]]
        for a, b in itertools.pairwise(breaks):
            n = max(1, int(np.ceil((b - a) / h - 1e-9)))
            nodes.extend(a + (b - a) * np.arange(1, n + 1) / n)
        self.nodes = np.array(nodes)
        self.nodes[-1] = self.length
        n_el = len(self.nodes) - 1
        self.element_length = np.diff(self.nodes)
        mid = 0.5 * (self.nodes[:-1] + self.nodes[1:])
        seg_idx = np.clip(np.searchsorted(bounds, mid, side="right") - 1, 0, len(self.segments) - 1)
        self.element_segment = seg_idx
        self.element_ei = np.array(
            [self.segments[i].youngs_modulus * self.segments[i].second_moment for i in seg_idx]
        )
        self.element_mass = np.array(
            [self.segments[i].density * self.segments[i].area for i in seg_idx]
        )
        # damaged zones (docs/model.md §11): their edges are nodes, so each element is wholly
        # inside a zone or outside all; only the elements inside are scaled
        self.element_zone = np.full(n_el, -1)
        for i, zone in enumerate(self.config.damage):
            if zone.changes_nothing:
                continue
            inside = (mid > zone.start) & (mid < zone.end)
            self.element_zone[inside] = i
            self.element_ei[inside] *= 1.0 - zone.stiffness_reduction
            self.element_mass[inside] *= 1.0 + zone.mass_change
        self.element_dofs = np.stack(
            [
                2 * np.arange(n_el),
                2 * np.arange(n_el) + 1,
                2 * np.arange(n_el) + 2,
                2 * np.arange(n_el) + 3,
            ],
            axis=1,
        )
        self.n_dofs = 2 * len(self.nodes)

    def _damage_edges(self, structural: set[float]) -> dict[float, int]:
        """Add the edges of the damaged zones to the structural breaks ``structural`` (m).

        An edge within rounding (1e-9 m) of a break already there (a segment end, a support,
        a touching zone's edge) is that break. Zones that change nothing are left out, so that
        their bridge meshes exactly as the undamaged one.

        Returns
        -------
        dict
            Each added edge (m, rounded as the breaks are) and the index of its zone.
        """
        added: dict[float, int] = {}
        for i, zone in enumerate(self.config.damage):
            if zone.changes_nothing:
                continue
            for x in (zone.start, zone.end):
                x = min(max(x, 0.0), self.length)
                if min(abs(x - b) for b in structural) > _NODE_TOL:
                    structural.add(round(x, 12))
                    added[round(x, 12)] = i
        return added

    def _zone_sliver(self, a: float, b: float, edges: dict[float, int]) -> ConfigError:
        """Return the error for breaks a < b (m) too close together, one a zone edge."""
        edge, other = (a, b) if a in edges else (b, a)
        zone = self.config.damage[edges[edge]]
        what = (
            f"bridge.damage[{edges[other]}]'s edge" if other in edges else "a segment end/support"
        )
        return ConfigError(
            f"bridge.damage[{edges[edge]}] = {config_to_dict(zone)!r} is not allowed: its edge at "
            f"{edge:g} m is {b - a:.3g} m from {what} at {other:g} m, less than "
            f"{MIN_ELEMENT_FRACTION:g} x element_length = {self.config.element_length!r} m (an "
            "ill-conditioned mesh); put the edge on that point or further from it, or use "
            "shorter elements"
        )

    def _assemble(self) -> None:
        n = self.n_dofs
        M = np.zeros((n, n))
        K = np.zeros((n, n))
        for e in range(len(self.element_length)):
            me, ke = _element_matrices(
                self.element_length[e], self.element_ei[e], self.element_mass[e]
            )
            d = self.element_dofs[e]
            M[np.ix_(d, d)] += me
            K[np.ix_(d, d)] += ke
        fixed = []
        for s in self.supports:
            j = int(np.argmin(np.abs(self.nodes - s.x)))
            if np.isinf(s.vertical_stiffness):
                fixed.append(2 * j)
            else:
                K[2 * j, 2 * j] += s.vertical_stiffness
            if np.isinf(s.rotational_stiffness):
                fixed.append(2 * j + 1)
            else:
                K[2 * j + 1, 2 * j + 1] += s.rotational_stiffness
        self.fixed_dofs = np.array(sorted(set(fixed)), dtype=int)
        self.free_dofs = np.setdiff1d(np.arange(n), self.fixed_dofs)
        free = self.free_dofs
        #: Mass and stiffness on the free DOFs (kg, N/m, N, N m).
        self.mass_matrix = M[np.ix_(free, free)]
        self.stiffness_matrix = K[np.ix_(free, free)]
        try:
            self._chol = scipy.linalg.cho_factor(self.stiffness_matrix)
        except np.linalg.LinAlgError:
            raise ConfigError(
                f"bridge.supports = {[s.x for s in self.supports]!r} is not allowed: the deck is "
                "a mechanism (singular stiffness); it needs at least two vertical supports or a "
                "clamp"
            ) from None

    # ---------------------------------------------------------------- modes and damping
    @cached_property
    def _eig(self) -> tuple[np.ndarray, np.ndarray]:
        # under one BLAS thread whatever the caller's setting: LAPACK rounds the eigenproblem
        # differently under another thread count, and every modal result inherits it
        with blas_limit(DEFAULT_BLAS_THREADS):
            w2, vec = scipy.linalg.eigh(self.stiffness_matrix, self.mass_matrix)
        if not (np.all(np.isfinite(w2)) and w2[0] > 0.0 and w2[-1] < MAX_EIGEN_SPREAD * w2[0]):
            raise ConfigError(
                f"bridge = {self.config.name!r} is not allowed: its eigenvalues omega^2 span "
                f"[{w2[0]:.3g}, {w2[-1]:.3g}] 1/s^2, a mechanism or a mesh too ill-conditioned "
                "for double precision (an element much shorter than the others, or extreme "
                "section contrasts); check the supports, segment ends and element_length"
            )
        # fix the sign of each mode so that its largest nodal displacement is positive
        full = np.zeros((self.n_dofs, vec.shape[1]))
        full[self.free_dofs] = vec
        wdofs = full[0::2]
        idx = np.argmax(np.abs(wdofs), axis=0)
        sign = np.sign(wdofs[idx, np.arange(vec.shape[1])])
        sign[sign == 0] = 1.0
        return np.sqrt(w2), full * sign

    @property
    def n_modes(self) -> int:
        """Number of modes of the full FE model (= free DOFs)."""
        return len(self.free_dofs)

    def natural_frequencies(self, n: int | None = None) -> np.ndarray:
        """Return the first ``n`` natural frequencies of the undamped deck.

        Parameters
        ----------
        n : int or None
            Number of frequencies, in [1, number of modes]; None: all.

        Returns
        -------
        numpy.ndarray
            Natural frequencies f_i (Hz), ascending, shape (n,).

        Raises
        ------
        ValueError
            If ``n`` is not an integer in [1, number of modes].
        """
        omega = self._eig[0]
        if n is None:
            n = len(omega)
        if isinstance(n, bool) or not isinstance(n, int | np.integer) or not 1 <= n <= len(omega):
            raise ValueError(f"n = {n!r} is not allowed: must be an integer in [1, {len(omega)}]")
        return omega[:n] / (2 * np.pi)

    def modes(self, n: int | None = None) -> tuple[np.ndarray, np.ndarray]:
        """Return the circular frequencies and mass-normalised mode shapes.

        Parameters
        ----------
        n : int or None
            Number of modes (None: all).

        Returns
        -------
        omega : numpy.ndarray
            Circular frequencies (rad/s), shape (n,).
        shapes : numpy.ndarray
            Mode shapes on all DOFs (upward w, rotation theta), mass-normalised
            (phi^T M phi = 1), shape (n_dofs, n); the largest nodal displacement of each is
            positive.
        """
        omega, shapes = self._eig
        n = len(omega) if n is None else n
        return omega[:n].copy(), shapes[:, :n].copy()

    @cached_property
    def rayleigh_coefficients(self) -> tuple[float, float]:
        """(a, b) of C = a M + b K: a in 1/s, b in s."""
        d = self.config.damping
        if d.ratio is None:
            return float(d.mass_coeff or 0.0), float(d.stiffness_coeff or 0.0)
        if d.ratio == 0.0:
            return 0.0, 0.0
        omega = self._eig[0]
        i, j = d.modes
        if max(i, j) > len(omega):
            raise ConfigError(
                f"bridge.damping.modes = {list(d.modes)!r} is not allowed: the model has "
                f"{len(omega)} modes"
            )
        wi, wj = omega[i - 1], omega[j - 1]
        a = 2 * d.ratio * wi * wj / (wi + wj)
        b = 2 * d.ratio / (wi + wj)
        return float(a), float(b)

    def damping_ratios(self, n: int | None = None) -> np.ndarray:
        """Modal damping ratios of the Rayleigh damping for the first n modes."""
        omega = self._eig[0] if n is None else self._eig[0][:n]
        a, b = self.rayleigh_coefficients
        with np.errstate(divide="ignore"):
            return np.where(omega > 0, a / (2 * omega) + 0.5 * b * omega, 0.0)

    @property
    def damping_matrix(self) -> np.ndarray:
        """C = a M + b K on the free DOFs (N s/m)."""
        a, b = self.rayleigh_coefficients
        return a * self.mass_matrix + b * self.stiffness_matrix

    # ---------------------------------------------------------------- interpolation
    def locate(self, x: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Element index and local coordinate xi in [0, 1] of deck positions x (m)."""
        x = np.asarray(x, dtype=float)
        e = np.clip(
            np.searchsorted(self.nodes, x, side="right") - 1, 0, len(self.element_length) - 1
        )
        xi = (x - self.nodes[e]) / self.element_length[e]
        return e, xi

    def field_rows(
        self, x: np.ndarray, quantity: str = "deflection", side: str = "average"
    ) -> np.ndarray:
        """Rows R (len(x), n_dofs) with quantity(x) = R @ u for a full-DOF vector u.

        ``quantity``: ``"displacement"`` (upward w), ``"deflection"`` (downward, = -w),
        ``"slope"`` (dw/dx), or ``"bending_moment"`` (EI w'', sagging positive). At a node the
        moment is taken from the element on ``side`` (``"left"``, ``"right"``) or averaged.
        """
        x = np.atleast_1d(np.asarray(x, dtype=float))
        rows = np.zeros((len(x), self.n_dofs))
        if quantity in ("displacement", "deflection", "slope"):
            e, xi = self.locate(x)
            der = 1 if quantity == "slope" else 0
            N = hermite_shape(xi, self.element_length[e], der)
            for j in range(4):
                np.add.at(rows, (np.arange(len(x)), self.element_dofs[e, j]), N[:, j])
            return -rows if quantity == "deflection" else rows
        if quantity == "bending_moment":
            n_el = len(self.element_length)
            for p, xp in enumerate(x):
                k = int(np.searchsorted(self.nodes, xp))
                # the node at or just below xp (searchsorted gives the next one when xp lies a
                # rounding error above a node)
                near = [
                    j
                    for j in (k, k - 1)
                    if 0 <= j < len(self.nodes) and abs(self.nodes[j] - xp) < _NODE_TOL
                ]
                at_node = bool(near)
                if at_node:
                    k = near[0]
                if at_node:
                    pick = {"left": (k - 1,), "right": (k,), "average": (k - 1, k)}[side]
                    elems = [el for el in pick if 0 <= el < n_el] or [
                        el for el in (k - 1, k) if 0 <= el < n_el
                    ]
                    xis = [1.0 if el == k - 1 else 0.0 for el in elems]
                else:
                    el, xi = self.locate(xp)
                    elems, xis = [int(el)], [float(xi)]
                for el, xi in zip(elems, xis, strict=True):
                    N2 = hermite_shape(xi, self.element_length[el], 2)
                    rows[p, self.element_dofs[el]] += self.element_ei[el] * N2 / len(elems)
            return rows
        raise ValueError(
            f"quantity = {quantity!r} is not allowed: must be 'displacement', 'deflection', "
            "'slope' or 'bending_moment'"
        )

    def element_table(self, vectors: np.ndarray) -> np.ndarray:
        """Per-element nodal values (n_elements, 4, c) of full-DOF column vectors (n_dofs, c)."""
        return np.asarray(vectors)[self.element_dofs]

    def on_deck(self, x: np.ndarray) -> np.ndarray:
        """Return True where the positions x (m) are on the deck, in [0, length]."""
        x = np.asarray(x)
        return (x >= 0.0) & (x <= self.length)

    def _check_positions(self, name: str, x: np.ndarray) -> np.ndarray:
        x = np.atleast_1d(np.asarray(x, dtype=float))
        if not np.all(np.isfinite(x)) or np.any(x < -1e-12) or np.any(x > self.length + 1e-12):
            raise ValueError(
                f"{name} = {x.tolist()!r} is not allowed: positions must be finite and on the "
                f"deck, in [0, {self.length:g}] m"
            )
        return x

    # ---------------------------------------------------------------- statics
    def solve_static(self, load_positions, loads) -> np.ndarray:
        """Return the full-DOF static displacement under point loads.

        Parameters
        ----------
        load_positions : array_like
            Load positions on the deck (m), shape (p,).
        loads : array_like
            Point loads (N, downward positive), shape (p,).

        Returns
        -------
        numpy.ndarray
            Static displacements on all DOFs (m upward, rad), shape (n_dofs,).

        Raises
        ------
        ValueError
            If a position is off the deck or the loads are not one finite value per position.
        """
        xs = self._check_positions("load_positions", load_positions)
        p = np.atleast_1d(np.asarray(loads, dtype=float))
        if p.shape != xs.shape or not np.all(np.isfinite(p)):
            raise ValueError(
                f"loads = {np.asarray(loads).tolist()!r} is not allowed: need one finite load "
                f"(N) per position ({len(xs)})"
            )
        f = -(p[:, None] * self.field_rows(xs, "displacement")).sum(axis=0)
        u = np.zeros(self.n_dofs)
        u[self.free_dofs] = scipy.linalg.cho_solve(self._chol, f[self.free_dofs])
        return u

    def static_deflection(self, load_positions, loads, x) -> float | np.ndarray:
        """Return the static deflection at x under point loads.

        Parameters
        ----------
        load_positions : array_like
            Load positions on the deck (m), shape (p,).
        loads : array_like
            Point loads (N, downward positive), shape (p,).
        x : float or array_like
            Positions on the deck where the deflection is read (m).

        Returns
        -------
        float or numpy.ndarray
            Static deflection (m, positive downward): a float for a scalar ``x``, else one
            value per position.

        Raises
        ------
        ValueError
            If a position is off the deck or the loads are not one finite value per position.
        """
        u = self.solve_static(load_positions, loads)
        xs = self._check_positions("x", x)
        out = self.field_rows(xs, "deflection") @ u
        return float(out[0]) if np.ndim(x) == 0 else out

    def static_bending_moment(self, load_positions, loads, x) -> float | np.ndarray:
        """Return the static bending moment at x under point loads.

        Parameters
        ----------
        load_positions : array_like
            Load positions on the deck (m), shape (p,).
        loads : array_like
            Point loads (N, downward positive), shape (p,).
        x : float or array_like
            Positions on the deck where the moment is read (m); at a node, the average of the
            two elements' values.

        Returns
        -------
        float or numpy.ndarray
            Static bending moment (N m, sagging positive): a float for a scalar ``x``, else
            one value per position.

        Raises
        ------
        ValueError
            If a position is off the deck or the loads are not one finite value per position.
        """
        u = self.solve_static(load_positions, loads)
        xs = self._check_positions("x", x)
        out = self.field_rows(xs, "bending_moment") @ u
        return float(out[0]) if np.ndim(x) == 0 else out

    def influence_vectors(self, x, quantity: str = "deflection", side: str = "average"):
        """Return the full-DOF influence vectors V of a quantity at positions x.

        The quantity at x[j] under a unit downward load at position p is
        ``field_rows(p, 'displacement') @ V[:, j]`` (Maxwell-Betti reciprocity).

        Parameters
        ----------
        x : array_like
            Positions on the deck where the quantity is read (m).
        quantity : str
            As in :meth:`field_rows`.
        side : str
            As in :meth:`field_rows` (for a bending moment at a node).

        Returns
        -------
        numpy.ndarray
            V, shape (n_dofs, len(x)), per unit load (1 N): m/N for a deflection, N m/N for a
            bending moment.
        """
        xs = self._check_positions("x", x)
        rows = self.field_rows(xs, quantity, side)  # quantity = rows @ u
        # quantity under unit downward load at p: rows @ K^-1 (-N(p)) = N(p) . K^-1 (-rows^T)
        v = np.zeros((self.n_dofs, len(xs)))
        v[self.free_dofs] = scipy.linalg.cho_solve(self._chol, -rows[:, self.free_dofs].T)
        return v

    def influence_line(self, x, positions, quantity: str = "deflection") -> np.ndarray:
        """Return the static influence line of a quantity at x.

        Exact for Hermite elements (consistent loads give exact nodal values); a bending
        moment at a node is read from the element that does not carry the load.

        Parameters
        ----------
        x : float or array_like
            Positions on the deck where the quantity is read (m).
        positions : array_like
            Positions of the unit downward load (1 N) on the deck (m), shape (p,).
        quantity : str
            ``"deflection"`` (downward), ``"displacement"`` (upward), ``"slope"`` or
            ``"bending_moment"`` (sagging positive).

        Returns
        -------
        numpy.ndarray
            The quantity for the load at each position: deflection in m/N, bending moment in
            N m/N; shape (p,) for a scalar ``x``, else (p, len(x)).

        Raises
        ------
        ValueError
            If a load position is off the deck or ``quantity`` is unknown.
        """
        xs = np.atleast_1d(np.asarray(x, dtype=float))
        pos = self._check_positions("positions", positions)
        N = self.field_rows(pos, "displacement")
        if quantity != "bending_moment":
            out = N @ self.influence_vectors(xs, quantity)
        else:
            left = N @ self.influence_vectors(xs, quantity, "left")
            right = N @ self.influence_vectors(xs, quantity, "right")
            avg = N @ self.influence_vectors(xs, quantity, "average")
            d = pos[:, None] - xs[None, :]
            out = np.where(d < -_NODE_TOL, right, np.where(d > _NODE_TOL, left, avg))
        return out[:, 0] if np.ndim(x) == 0 else out

    def __repr__(self) -> str:
        """Return the name, length, element and support counts."""
        return (
            f"Bridge({self.config.name!r}, length={self.length:g} m, "
            f"{len(self.element_length)} elements, {len(self.supports)} supports)"
        )


def build_bridge(config=None) -> Bridge:
    """Build a :class:`Bridge` from a preset name, a config dict or a :class:`BridgeConfig`.

    Parameters
    ----------
    config : str, dict, BridgeConfig, Bridge or None
        A bridge preset name, a bridge table (merged over a preset if it has a ``preset``
        key; the keys and their SI units: ``docs/envs.md``), a
        :class:`~vbi_env.config.BridgeConfig`, or a :class:`Bridge` (returned as it is);
        None: the ``default`` preset.

    Returns
    -------
    Bridge
        The meshed deck with its mass, stiffness and damping matrices.

    Raises
    ------
    ConfigError
        If a key is unknown or a value is not allowed (the message names the key, the value
        and what is allowed), or the supports leave the deck a mechanism.
    """
    if isinstance(config, Bridge):
        return config
    return Bridge(BridgeConfig.coerce(config))
