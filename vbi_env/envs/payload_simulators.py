"""B episodes whose trucks carry different payloads: one batched simulator per payload level.

The batched core runs one coupled model (one vehicle) per :class:`~vbi_env.core.Simulator`. The
v1 tasks draw a payload fraction per episode from a fixed grid (``payload_levels``), so they
hold one simulator of batch B per payload level (:class:`PayloadSimulators`); episode i lives in
the simulator of its level and is advanced there (``Simulator.advance(rows=...)``), the other
levels' simulators leave row i alone. Every read of the episodes' state gathers row i from its
level's simulator, so the task sees one batch of B episodes, and a row of a batch-N env runs
exactly the calls of a batch-1 env.

The models are built once per level (:func:`vbi_env.core.build_model` caches them); each
level's simulator keeps the road tables of all B rows (a few MB at most for the envs' batches).
"""

from __future__ import annotations

from collections.abc import Iterator, Sequence

import numpy as np

from vbi_env.core import CoupledModel, RoadModel, RoadProfile, Simulator

__all__ = ["PayloadSimulators"]


class PayloadSimulators:
    """One :class:`~vbi_env.core.Simulator` of batch B per payload level; row i lives in one.

    Parameters
    ----------
    models : sequence of CoupledModel
        One model per payload level, in the order of the levels.
    road_model : RoadModel
        The road band (the tables' spacing).
    batch : int
        Number of episodes B.
    x_min, x_max : float
        Axle path positions the road tables cover (m).
    """

    def __init__(
        self,
        models: Sequence[CoupledModel],
        road_model: RoadModel,
        batch: int,
        *,
        x_min: float,
        x_max: float,
    ):
        self.models = tuple(models)
        self.batch = int(batch)
        self.sims = tuple(
            Simulator(
                m, road_model, self.batch, x_min=x_min, x_max=x_max, controlled=True, moments=False
            )
            for m in self.models
        )
        #: (B,) index of each row's payload level (its simulator in :attr:`sims`)
        self.level = np.zeros(self.batch, dtype=np.intp)
        #: the level every row lives in, or None while the rows are spread over several: the
        #: usual case of a single env, read without grouping
        self._only: int | None = 0
        self._started = False

    # ------------------------------------------------------------------ rows of the levels
    def groups(self, rows: np.ndarray | None = None) -> Iterator[tuple[int, Simulator, np.ndarray]]:
        """Yield (level, simulator, rows living in it) for the levels holding some of ``rows``."""
        rows = np.arange(self.batch) if rows is None else np.asarray(rows, dtype=np.intp)
        if self._only is not None:
            if rows.size:
                yield self._only, self.sims[self._only], rows
            return
        levels = self.level[rows]
        for k in np.unique(levels):
            yield int(k), self.sims[int(k)], rows[levels == k]

    def gather(self, read) -> np.ndarray:
        """Return ``read(simulator)`` (an array with leading axis B) with row i from its level."""
        if self._only is not None:
            return np.array(read(self.sims[self._only]), copy=True)
        first = int(self.level[0])
        out = np.array(read(self.sims[first]), copy=True)
        for k, sim, rows in self.groups():
            if k != first:
                out[rows] = read(sim)[rows]
        return out

    # ------------------------------------------------------------------ reset
    def reset(
        self,
        rows: np.ndarray,
        levels: np.ndarray,
        profiles: Sequence[RoadProfile],
        x0: float,
        speeds: np.ndarray,
    ) -> None:
        """Start episodes ``rows`` on payload levels ``levels``: road profiles, speeds (m/s).

        The first reset must start every row (``rows`` = 0..B-1, in order): each level's
        simulator is then reset with every row's profile, so that any row may later move to any
        level.
        """
        rows = np.asarray(rows, dtype=np.intp)
        speeds = np.asarray(speeds, dtype=float)
        if not self._started:
            if not np.array_equal(rows, np.arange(self.batch)):
                raise RuntimeError("the first reset must start every episode")
            for sim in self.sims:
                sim.reset(list(profiles), x0, speeds)
            self._started = True
            self.level[:] = levels
            self._note_levels()
            return
        self.level[rows] = levels
        self._note_levels()
        position = {int(r): j for j, r in enumerate(rows)}
        for _, sim, sub in self.groups(rows):
            take = [position[int(r)] for r in sub]
            sim.reset([profiles[j] for j in take], x0, speeds[take], index=sub)

    def _note_levels(self) -> None:
        first = int(self.level[0])
        self._only = first if bool((self.level == first).all()) else None

    # ------------------------------------------------------------------ what the guard reads
    @property
    def step(self) -> np.ndarray:
        """(B,) integrator steps of each episode."""
        return self.gather(lambda s: s.step)

    @property
    def x(self) -> np.ndarray:
        """(B,) front-axle path position (m)."""
        return self.gather(lambda s: s.x)

    @property
    def speed(self) -> np.ndarray:
        """(B,) speed (m/s)."""
        return self.gather(lambda s: s.speed)

    def finite_rows(self, rows=None) -> np.ndarray:
        """(len(rows),) True where the row's state on its level is finite."""
        rows = np.arange(self.batch) if rows is None else np.atleast_1d(rows).astype(np.intp)
        out = np.ones(rows.size, dtype=bool)
        for _, sim, sub in self.groups(rows):
            out[np.isin(rows, sub)] = sim.finite_rows(sub)
        return out

    def park_rows(self, rows) -> None:
        """Put rows at rest on their static loads, each in its level's simulator."""
        for _, sim, sub in self.groups(np.atleast_1d(rows).astype(np.intp)):
            sim.park_rows(sub)
