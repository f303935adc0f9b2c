"""Classical closed forms for a chain of Euler-Bernoulli beam segments pinned at every end.

Written from the textbook equations, sharing no code with vbi_env (for tests): the static
solution by Clapeyron's three-moment equation, the deflection and moment of each segment as a
simply supported beam under its point loads plus its two end moments, and the natural
frequencies as the roots of the exact dynamic-stiffness determinant of the support rotations
(every segment end is a pin, so the rotations are the only unknowns).

The paper's bridge is such a chain: span 22.35 m, link slab 1.4 m, span 22.35 m, pinned at
x = 0, 22.35, 23.75 and 46.10 m. SI units: lengths m, EI N m^2, loads N, moments N m.
"""

from __future__ import annotations

import numpy as np
from scipy.optimize import brentq


class PinnedChain:
    """Segments of lengths ``lengths`` (m), bending stiffness ``EI`` (N m^2) and mass per
    length ``mass`` (kg/m), pinned at every segment end, continuous over the inner pins."""

    def __init__(self, lengths, EI, mass=None):
        self.L = np.asarray(lengths, dtype=float)
        self.EI = np.asarray(EI, dtype=float) * np.ones_like(self.L)
        self.m = None if mass is None else np.asarray(mass, dtype=float) * np.ones_like(self.L)
        self.ends = np.concatenate([[0.0], np.cumsum(self.L)])

    def _locate(self, x):
        x = np.asarray(x, dtype=float)
        seg = np.clip(np.searchsorted(self.ends, x, side="right") - 1, 0, len(self.L) - 1)
        return seg, x - self.ends[seg]

    def support_moments(self, positions, loads):
        """Moments (N m, sagging positive) over the supports, shape (n + 1,), for point loads
        (N, downward) at ``positions`` (m): Clapeyron's three-moment equation."""
        n = len(self.L)
        M = np.zeros(n + 1)
        if n == 1:
            return M
        f = self.L / self.EI  # flexibility weights L / EI
        A = np.zeros((n - 1, n - 1))
        rhs = np.zeros(n - 1)
        seg, a = self._locate(positions)
        loads = np.asarray(loads, dtype=float)
        for j in range(1, n):  # inner support j between segment j-1 (left) and j (right)
            r = j - 1
            A[r, r] = 2 * (f[j - 1] + f[j])
            if r > 0:
                A[r, r - 1] = f[j - 1]
            if r < n - 2:
                A[r, r + 1] = f[j]
            for s, aa, P in zip(seg, a, loads, strict=True):
                L = self.L[s]
                if s == j - 1:  # load on the left segment, a from its left end
                    rhs[r] -= P * aa * (L**2 - aa**2) / (L * self.EI[s])
                elif s == j:  # load on the right segment, b = L - a from its far end
                    b = L - aa
                    rhs[r] -= P * b * (L**2 - b**2) / (L * self.EI[s])
        M[1:-1] = np.linalg.solve(A, rhs)
        return M

    def deflection(self, positions, loads, x):
        """Static deflection (m, downward) at ``x`` (m) under point loads."""
        M = self.support_moments(positions, loads)
        seg_x, xi = self._locate(x)
        seg_p, a = self._locate(positions)
        xs, us = np.atleast_1d(seg_x), np.atleast_1d(xi)
        out = np.zeros(us.shape)
        for k, (s, u) in enumerate(zip(xs, us, strict=True)):
            L, EI = self.L[s], self.EI[s]
            w = M[s] * u * (L - u) * (2 * L - u) / (6 * EI * L)  # EI w'' = -M, w(0) = w(L) = 0
            w += M[s + 1] * (L - u) * u * (L + u) / (6 * EI * L)
            for sp, aa, P in zip(seg_p, a, loads, strict=True):
                if sp != s:
                    continue
                b = L - aa
                if u <= aa:
                    w += P * b * u * (L**2 - b**2 - u**2) / (6 * EI * L)
                else:
                    v = L - u
                    w += P * aa * v * (L**2 - aa**2 - v**2) / (6 * EI * L)
            out[k] = w
        return out if np.ndim(xi) else float(out[0])

    def moment(self, positions, loads, x):
        """Static bending moment (N m, sagging positive) at ``x`` (m) under point loads."""
        M = self.support_moments(positions, loads)
        seg_x, xi = self._locate(x)
        seg_p, a = self._locate(positions)
        xs, us = np.atleast_1d(seg_x), np.atleast_1d(xi)
        out = np.zeros(us.shape)
        for k, (s, u) in enumerate(zip(xs, us, strict=True)):
            L = self.L[s]
            m = M[s] * (1 - u / L) + M[s + 1] * u / L
            for sp, aa, P in zip(seg_p, a, loads, strict=True):
                if sp == s:
                    m += P * (L - aa) * u / L if u <= aa else P * aa * (L - u) / L
            out[k] = m
        return out if np.ndim(xi) else float(out[0])

    def _scaled_determinant(self, f):
        """det of the rotation dynamic stiffness at frequencies ``f`` (Hz, any shape), times
        the product of the segments' 1 - cosh(lam) cos(lam) (which clears its poles, the
        segments' clamped-clamped frequencies) and scaled by the largest EI."""
        f = np.asarray(f, dtype=float)
        omega = 2 * np.pi * f[..., None]
        n = len(self.L)
        lam = self.L * (omega**2 * self.m / self.EI) ** 0.25  # (..., n)
        d = 1 - np.cosh(lam) * np.cos(lam)
        near = self.EI / self.L * lam * (np.sin(lam) * np.cosh(lam) - np.cos(lam) * np.sinh(lam))
        far = self.EI / self.L * lam * (np.sinh(lam) - np.sin(lam))
        K = np.zeros((*f.shape, n + 1, n + 1))
        for s in range(n):  # each segment's exact 2 x 2 block (times its d)
            others = np.prod(np.delete(d, s, axis=-1), axis=-1)
            K[..., s, s] += near[..., s] * others
            K[..., s + 1, s + 1] += near[..., s] * others
            K[..., s, s + 1] += far[..., s] * others
            K[..., s + 1, s] += far[..., s] * others
        # det(K_exact) prod(d) = det(K_exact prod(d)) / prod(d)^n
        return np.linalg.det(K / self.EI.max()) / np.prod(d, axis=-1) ** n

    def frequencies(self, n_freq, f_max, df=0.005):
        """The first ``n_freq`` natural frequencies (Hz) below ``f_max``: the sign changes of
        :meth:`_scaled_determinant` on a ``df`` grid, each polished by Brent's method."""
        grid = np.arange(df, f_max, df)
        vals = self._scaled_determinant(grid)
        roots = []
        for k in np.flatnonzero(np.sign(vals[:-1]) != np.sign(vals[1:])):
            roots.append(
                brentq(self._scaled_determinant, grid[k], grid[k + 1], xtol=1e-12, rtol=1e-14)
            )
            if len(roots) == n_freq:
                break
        return np.array(roots)


#: the paper's bridge (docs/model.md §1): span 22.35 m, link slab 1.4 m, span 22.35 m, E = 36 GPa,
#: rho = 2500 kg/m^3; A, I = 0.723 m^2, 0.097 m^4 (spans) and 0.15 m^2, 0.28e-3 m^4 (link slab)
PAPER_CHAIN = PinnedChain(
    [22.35, 1.4, 22.35],
    [36e9 * 0.097, 36e9 * 0.28e-3, 36e9 * 0.097],
    [2500 * 0.723, 2500 * 0.15, 2500 * 0.723],
)


def paper_crossing_peak(monitor, loads, offsets, spacing=0.01):
    """Largest static deflection (m) at ``monitor`` (m) of axle loads (N) at ``offsets`` (m)
    behind the front axle, the front axle scanned over the paper's deck every ``spacing`` (m),
    from the three-moment influence line (Maxwell: the deflection at p under a unit load at
    the monitor)."""
    grid = np.arange(0.0, PAPER_CHAIN.ends[-1] + spacing / 2, spacing)
    line = PAPER_CHAIN.deflection([monitor], [1.0], grid)
    shift = np.rint(np.asarray(offsets) / spacing).astype(int)
    total = np.zeros(grid.size + shift.max())
    for k, load in zip(shift, loads, strict=True):
        total[k : k + grid.size] += load * line
    return float(total.max())
