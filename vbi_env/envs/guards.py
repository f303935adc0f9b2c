"""Numerical guards of the envs: a crossing that cannot run or blows up ends, the others go on.

An env never returns a NaN or inf: a row whose initial state is not finite (e.g. an
overflowing road profile) is parked at rest and ends at its first step; a row whose
integration fails (:class:`~vbi_env.core.NonFiniteStateError`) is left at its last finite
state; a row whose observation overflows float32 keeps its last finite observation. Each ends
with ``truncated=True`` and the reason in ``info["numerical_error"]``.
"""

from __future__ import annotations

import numpy as np

from vbi_env.core import NonFiniteStateError

__all__ = ["NumericalGuard"]

#: The reason given to a row whose initial state is not finite.
DOOMED_MESSAGE = (
    "NonFiniteStateError: the initial state is not finite (the road profile or the "
    "initial conditions overflow); the episode cannot run"
)


class NumericalGuard:
    """The numerical failures of the B rows of one batched simulator.

    Parameters
    ----------
    sim : vbi_env.core.Simulator or vbi_env.envs.payload_simulators.PayloadSimulators
        The batched simulator of the task, or the v1 task's simulators (one per payload
        level, read as one batch).
    n_obs : int
        Size of one observation row.
    """

    def __init__(self, sim, n_obs: int):
        self.sim = sim
        B = sim.batch
        #: (B,) bool: rows whose initial state is not finite
        self.doomed = np.zeros(B, dtype=bool)
        self._doom_errors: dict[int, str] = {}
        self._last_obs = np.zeros((B, n_obs), dtype=np.float32)
        self._obs_failed = np.zeros(B, dtype=bool)

    # ------------------------------------------------------------------ reset
    def check_initial_state(self, rows: np.ndarray) -> None:
        """After a reset of ``rows``: park those whose initial state is not finite.

        They are put at rest (so no NaN reaches an observation, or the core's checks of the
        other rows) and end at their first step with ``truncated=True`` and the reason in
        ``info["numerical_error"]`` (also in the reset info).
        """
        sim = self.sim
        self._last_obs[rows] = 0.0
        self._obs_failed[rows] = False
        self.doomed[rows] = False
        for r in rows:
            self._doom_errors.pop(int(r), None)
        bad = rows[~sim.finite_rows(rows)]
        if not bad.size:
            return
        sim.park_rows(bad)
        self.doomed[bad] = True
        for r in bad:
            self._doom_errors[int(r)] = DOOMED_MESSAGE

    def doom_errors(self) -> np.ndarray | None:
        """Return the (B,) reasons of the doomed rows (None elsewhere), or None if none is."""
        if not self.doomed.any():
            return None
        errors = np.full(self.doomed.shape[0], None, dtype=object)
        for r, msg in self._doom_errors.items():
            errors[r] = msg
        return errors

    # ------------------------------------------------------------------ step
    def advance(self, n: int, accel, rows, failed: np.ndarray, errors: dict[int, str]):
        """Advance ``rows`` (None: all) by ``n`` steps; a crossing that blows up stops there.

        A crossing that blows up is marked failed and left at its last finite state (the core
        changes nothing when it raises); the others go on. Returns the core's response and the
        rows that advanced ((None, rows) when none did).
        """
        return self._guarded(
            lambda rows: self.sim.advance(n, accel=accel, rows=rows), rows, failed, errors
        )

    def advance_piecewise(self, steps, accel, rows, failed: np.ndarray, errors: dict[int, str]):
        """Advance like :meth:`advance`, by segments of piecewise-constant acceleration.

        ``steps`` (n_seg,), ``accel`` (B, n_seg): ``Simulator.advance_piecewise``. A crossing
        that blows up in any segment is marked failed and left where the call started.
        """
        return self._guarded(
            lambda rows: self.sim.advance_piecewise(steps, accel, rows=rows), rows, failed, errors
        )

    def _guarded(self, advance, rows, failed: np.ndarray, errors: dict[int, str]):
        """Call ``advance(rows)`` (None: all rows) until it raises on none of the rows left."""
        whole = rows is None  # all rows: no row set for the core to sort and check
        if whole:
            rows = np.arange(self.sim.batch)
        while rows.size:
            try:
                return advance(None if whole else rows), rows
            except NonFiniteStateError as err:
                whole = False
                bad = err.crossings if err.crossings.size else rows
                for i in bad:
                    errors[int(i)] = f"{type(err).__name__}: {err}"
                failed[bad] = True
                rows = rows[~np.isin(rows, bad)]
        return None, rows

    def fail_doomed(self, doomed: np.ndarray, failed: np.ndarray, errors: dict[int, str]):
        """Mark the ``doomed`` rows that took part in the step as failed, with their reason."""
        if not doomed.any():  # the usual step: nothing to look up
            return
        for r in np.flatnonzero(doomed):
            failed[r] = True
            errors[int(r)] = self._doom_errors[int(r)]

    def finite_observation(self, obs: np.ndarray) -> np.ndarray:
        """Replace each non-finite row of ``obs`` (B, n_obs) by the row's last finite one.

        Such rows are flagged for :meth:`fail_overflow`.
        """
        ok = np.isfinite(obs).all(axis=1)
        if ok.all():  # the usual step: no row to mend
            self._last_obs[...] = obs
            return obs
        obs[~ok] = self._last_obs[~ok]
        self._obs_failed |= ~ok
        self._last_obs[ok] = obs[ok]
        return obs

    def fail_overflow(self, frozen, failed: np.ndarray, errors: dict[int, str], dt: float):
        """Mark the rows whose observation overflowed float32 in this step as failed."""
        if not self._obs_failed.any():  # the usual step: no observation overflowed
            return
        overflow = self._obs_failed & ~frozen & ~failed
        self._obs_failed[:] = False
        for r in np.flatnonzero(overflow):  # the row keeps its last finite observation
            failed[r] = True
            errors[int(r)] = (
                "NonFiniteStateError: the observation is not finite in float32 at "
                f"t = {self.sim.step[r] * dt:.6g} s (the state overflows)"
            )
