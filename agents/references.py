"""The v2 references: the information ladder and an optimiser over everything a policy can reach.

Every reference drives the truck through the speed-hold controller of :mod:`agents.oracle`
(a_req = (v_set - v) / HOLD_TIME, the env's own action map); they read the exact speed and
position from ``info`` (privileged) and do not depend on the observation mode.

**The information ladder** (each rung knows more about the episode than the one below):

1. ``best-constant``: one held speed per task, the grid's best mean return over the validation
   episodes of all road classes;
2. ``class-constant``: one held speed per road class (the class is known), the grid's best mean
   return over that class's validation episodes;
3. ``hindsight-constant``: the grid's best held speed on the test episode itself (its road and
   payload realisation known);
4. ``oracle``: an optimised open-loop set-point profile per test episode (the episode known):
   the best of two CMA-ES searches (``cma``) and of the hindsight constant.

**The optimiser searches the space a policy can reach.** Both families start at the episode's
initial speed (the truck is there at t = 0) and set points range over the env's whole speed
range [``min_speed``, ``max_speed``]:

- ``knots``: set point linear between :attr:`~agents.suite_v2.BudgetV2.knots` knots evenly
  spaced in front-axle position from the start to the exit, the first knot fixed at the initial
  speed (so a profile may hold, speed up, brake or any mix); started from the hindsight constant;
- ``onset``: hold the initial speed v0 up to an onset position x_on, then follow the set point of
  constant acceleration a from there, v_set(x) = sqrt(v0^2 + 2 a (x - x_on)), until it reaches a
  final speed v_f, then hold v_f. Hold-then-brake, hold-then-speed-up and a plain hold (x_on at
  the exit) are its members; started from a hold-then-brake to the target (``braking``) or a
  change to the hindsight speed after 20 m (``speed-control``).

- ``rule`` (``braking`` only): the closed-loop hold-then-brake rule of
  :class:`agents.experts.BrakingExpert` (brake at the deceleration that meets the target,
  release ahead of it), its four parameters searched per episode within
  :data:`agents.experts.BRAKING_BOUNDS`; started from the expert's defaults. The set-point
  families track their profile with a 1 s time constant; this one acts on the brake directly.

All search normalised parameters in [0, 1] (step size :data:`SIGMA0_UNIT`), one CMA-ES per
episode and family, seeded by the episode's env seed; each generation's candidates of every
episode and both families run as one native vector-env batch, every candidate with its
episode's seed and road class, so all see the same road and payload.

**Best known.** :func:`best_known` takes the per-episode maximum of the optimiser and of every
policy scored in a release, and counts the episodes where a scored policy beat the optimiser:
the normalising upper reference is what is known to be reachable, not what one search found.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np

from agents.experts import (
    BRAKING_BOUNDS,
    BRAKING_DEFAULTS,
    HOLD_TIME,
    BrakingExpert,
    EnvView,
    hold_action,
)
from agents.oracle import SpeedProfiles, constant_grid
from agents.rollout_v1 import run_batch, run_stats
from agents.suite_v2 import BudgetV2, short_task

__all__ = [
    "LADDER",
    "SIGMA0_UNIT",
    "BrakingRules",
    "Families",
    "OnsetProfiles",
    "best_known",
    "ladder",
    "optimise",
    "replay",
]

#: the rungs of the information ladder, lowest first (the names of the reference rows)
LADDER: tuple[str, ...] = ("best-constant", "class-constant", "hindsight-constant", "oracle")
#: CMA-ES initial step size, in units of each normalised parameter's range
SIGMA0_UNIT = 0.2
#: distance (m) after the start at which the speed-control ``onset`` start changes speed
_ONSET_START_DISTANCE = 20.0
#: deceleration (m/s^2) of the braking ``onset`` start
_ONSET_START_DECELERATION = 2.0

_FIELDS = ("return", "daf", "travel_time")
#: CMA-ES seed offset of each family (added to the episode's env seed)
_FAMILY_SEED = {"knots": 0, "onset": 7919, "rule": 15887}


class OnsetProfiles:
    """Speed-hold controllers following hold-then-change set points, one per row.

    Parameters
    ----------
    initial_speed : numpy.ndarray
        (n,) v0 of each row (m/s): the set point up to the onset.
    onset : numpy.ndarray
        (n,) onset position x_on of the front axle (m, deck coordinates).
    rate : numpy.ndarray
        (n,) acceleration a of the set point after the onset (m/s^2, < 0 brakes).
    final_speed : numpy.ndarray
        (n,) v_f (m/s), where the set point stops changing.

    The set point is v0 for x < x_on; after it sqrt(max(v0^2 + 2 a (x - x_on), 0)), limited to
    v_f from the side it approaches (the module docstring). Used as ``run_batch(...,
    control=OnsetProfiles(...))``.
    """

    needs_env = True

    def __init__(self, initial_speed, onset, rate, final_speed):
        self.v0 = np.asarray(initial_speed, dtype=float)
        self.onset = np.asarray(onset, dtype=float)
        self.rate = np.asarray(rate, dtype=float)
        self.final = np.asarray(final_speed, dtype=float)

    def set_point(self, position: np.ndarray) -> np.ndarray:
        """The set points (m/s) at front-axle positions ``position`` (m), shape (n,)."""
        travelled = np.maximum(np.asarray(position, dtype=float) - self.onset, 0.0)
        ramp = np.sqrt(np.maximum(self.v0**2 + 2.0 * self.rate * travelled, 0.0))
        return np.where(
            self.rate >= 0.0, np.minimum(ramp, self.final), np.maximum(ramp, self.final)
        )

    def __call__(self, venv: Any):
        action_map = venv.action_map

        def control(obs: np.ndarray, info: Mapping[str, np.ndarray]) -> np.ndarray:
            v = np.asarray(info["speed"], dtype=float)
            v_set = self.set_point(info["position"])
            return hold_action(v_set, v, action_map).reshape(-1, 1)

        return control


class BrakingRules:
    """The closed-loop hold-then-brake rule (:class:`agents.experts.BrakingExpert`), its four
    parameters per row: the optimiser's ``rule`` family on ``braking``.

    Parameters
    ----------
    params : numpy.ndarray
        (n, 4) parameters per row, in the order of ``names``.
    names : sequence of str
        The parameter names (:data:`agents.experts.BRAKING_BOUNDS`).
    """

    needs_env = True

    def __init__(self, params: np.ndarray, names: Sequence[str]):
        self.params = np.atleast_2d(np.asarray(params, dtype=float))
        self.names = list(names)

    def __call__(self, venv: Any):
        view = EnvView.from_env(venv)
        rules = [BrakingExpert(view, **dict(zip(self.names, p, strict=True))) for p in self.params]
        for r in rules:
            r.reset(1)

        def control(obs: np.ndarray, info: Mapping[str, np.ndarray]) -> np.ndarray:
            return np.concatenate([r(obs[i : i + 1]) for i, r in enumerate(rules)])

        return control


class Families:
    """Rows of several controller factories in one batch (the optimiser's generations)."""

    needs_env = True

    def __init__(self, parts: Sequence[tuple[int, Any]]):
        self.parts = list(parts)

    def __call__(self, venv: Any):
        controls = [(n, part(venv)) for n, part in self.parts]

        def control(obs: np.ndarray, info: Mapping[str, np.ndarray]) -> np.ndarray:
            out, start = [], 0
            for n, c in controls:
                rows = slice(start, start + n)
                out.append(c(obs[rows], {k: np.asarray(v)[rows] for k, v in info.items()}))
                start += n
            return np.concatenate(out)

        return control


def ladder(
    task: str,
    budget: BudgetV2,
    validation: tuple[Sequence[int], Sequence[str]],
    test: tuple[Sequence[int], Sequence[str]],
    *,
    config: Mapping[str, Any] | None = None,
    validation_grid: Mapping[str, np.ndarray] | None = None,
) -> dict[str, Any]:
    """The constant-speed rungs of the ladder on the test episodes.

    Parameters
    ----------
    task : str
        A v2 task id.
    budget : BudgetV2
        Its ``speeds`` grid (m/s).
    validation, test : (seeds, roads)
        The validation and the test episodes.
    validation_grid : mapping, optional
        :func:`agents.oracle.constant_grid` of the validation episodes (computed when None).

    Returns
    -------
    dict
        ``speeds`` (the grid), ``validation_grid``, ``best_speed`` (m/s), ``class_speed``
        (road class -> m/s), ``hindsight_speed`` (per test episode, m/s), and per rung name
        ``best-constant``, ``class-constant``, ``hindsight-constant`` a dict of per-episode
        ``return``, ``daf``, ``travel_time``.
    """
    speeds = np.asarray(budget.speeds[short_task(task)], dtype=float)
    if validation_grid is None:
        validation_grid = constant_grid(task, *validation, speeds, config=config)
    val_roads = np.asarray(validation[1])
    best = int(np.argmax(validation_grid["return"].mean(axis=0)))
    by_class = {
        str(r): int(np.argmax(validation_grid["return"][val_roads == r].mean(axis=0)))
        for r in dict.fromkeys(validation[1])
    }
    seeds, roads = test
    missing = sorted(set(roads) - set(by_class))
    if missing:
        raise ValueError(f"road classes {missing} of the test set have no validation episodes")
    grid = constant_grid(task, seeds, roads, speeds, config=config)
    rows = np.arange(len(seeds))
    hind = np.argmax(grid["return"], axis=1)
    pick = {
        "best-constant": np.full(len(seeds), best),
        "class-constant": np.array([by_class[str(r)] for r in roads], dtype=int),
        "hindsight-constant": hind,
    }
    out: dict[str, Any] = {
        "speeds": speeds,
        "validation_grid": validation_grid,
        "best_speed": float(speeds[best]),
        "class_speed": {r: float(speeds[i]) for r, i in by_class.items()},
        "hindsight_speed": speeds[hind],
    }
    for name, idx in pick.items():
        out[name] = {k: grid[k][rows, idx] for k in _FIELDS}
    return out


def _onset_start(task: str, geometry: Any, v0: np.ndarray, v_hind: np.ndarray, target: float):
    """The ``onset`` family's start per episode: (x_on, a, v_f)."""
    n = len(v0)
    if short_task(task) == "braking":
        d = _ONSET_START_DECELERATION
        final = np.full(n, target)
        onset = geometry.target_position - (v0**2 - final**2) / (2.0 * d) - v0 * HOLD_TIME
        return onset, np.full(n, -d), final
    onset = np.full(n, geometry.start_position + _ONSET_START_DISTANCE)
    return onset, np.where(v_hind >= v0, 1.0, -1.0), v_hind


def optimise(
    task: str,
    seeds: Sequence[int],
    roads: Sequence[str],
    start: Mapping[str, Any],
    budget: BudgetV2,
    *,
    config: Mapping[str, Any] | None = None,
    log: Any = None,
) -> dict[str, Any]:
    """The oracle of each episode: the best of both CMA-ES families, of ``start`` and of holding
    the initial speed.

    Parameters
    ----------
    task : str
        A v2 task id.
    seeds, roads : sequence
        The episodes' env seeds and road classes.
    start : mapping
        ``speed`` (the hindsight best constant speed of each episode, m/s) and its
        ``return``, ``daf``, ``travel_time``: the oracle is never below it.
    budget : BudgetV2
        ``knots``, ``population``, ``generations``, ``onset_population``,
        ``onset_generations``.

    Returns
    -------
    dict
        Per episode: ``return``, ``daf``, ``travel_time``; ``family`` (``"hindsight"``,
        ``"hold"``, ``"knots"``, ``"onset"`` or ``"rule"``: which found the best), ``rule``
        (n, 4) parameters of the best braking rule (NaN on ``speed-control``), ``knots`` (n, K) set
        points (m/s) of the best knot profile, ``onset`` (n, 3): x_on (m), a (m/s^2), v_f
        (m/s) of the best onset profile, ``initial_speed`` (m/s), ``evaluations`` per episode.
    """
    import cma  # imports scipy.stats and matplotlib: only when an oracle runs

    seeds = [int(s) for s in seeds]
    roads = list(roads)
    n = len(seeds)
    probe = run_batch(
        task, seeds, roads, SpeedProfiles(np.asarray(start["speed"])[:, None]), config=config
    )
    # the probe replays the start (the hindsight hold): a check that the episodes are the same
    if not np.allclose(probe["return"], start["return"], rtol=1e-6, atol=1e-9):
        raise RuntimeError(f"{task}: the hindsight constant's returns did not replay")
    geometry, action_map = probe.geometry, probe.action_map
    v0 = np.asarray(probe["initial_speed"], dtype=float)
    lo_v, hi_v = float(action_map.min_speed), float(action_map.max_speed)
    if not np.isfinite(hi_v):  # a braking-only action map cannot speed up: v0 bounds it
        hi_v = float(v0.max())
    x_lo, x_hi = float(geometry.start_position), float(geometry.exit_position)
    a_lo, a_hi = -float(action_map.max_deceleration), float(action_map.max_acceleration)
    target = float(getattr(probe.config, "target_speed", lo_v))

    def speeds_of(u):
        return lo_v + np.clip(u, 0.0, 1.0) * (hi_v - lo_v)

    def onset_of(u):
        u = np.clip(u, 0.0, 1.0)
        return (
            x_lo + u[:, 0] * (x_hi - x_lo),
            a_lo + u[:, 1] * (a_hi - a_lo),
            speeds_of(u[:, 2]),
        )

    def unit(x, lo, hi):
        return np.clip((np.asarray(x, dtype=float) - lo) / (hi - lo), 0.0, 1.0)

    v_hind = np.asarray(start["speed"], dtype=float)
    on_x, on_a, on_v = _onset_start(task, geometry, v0, v_hind, target)
    starts = {
        "knots": np.repeat(unit(v_hind, lo_v, hi_v)[:, None], budget.knots - 1, axis=1),
        "onset": np.stack(
            [unit(on_x, x_lo, x_hi), unit(on_a, a_lo, a_hi), unit(on_v, lo_v, hi_v)], axis=1
        ),
    }
    sizes = {
        "knots": (budget.population, budget.generations),
        "onset": (budget.onset_population, budget.onset_generations),
    }
    rule_names = list(BRAKING_BOUNDS)
    rule_lo = np.array([BRAKING_BOUNDS[k][0] for k in rule_names])
    rule_hi = np.array([BRAKING_BOUNDS[k][1] for k in rule_names])
    if short_task(task) == "braking":  # the closed-loop hold-then-brake, per episode
        start_rule = np.array([BRAKING_DEFAULTS[k] for k in rule_names])
        starts["rule"] = np.repeat(((start_rule - rule_lo) / (rule_hi - rule_lo))[None], n, 0)
        sizes["rule"] = (budget.onset_population, budget.onset_generations)
    strategies = {
        fam: [
            cma.CMAEvolutionStrategy(
                starts[fam][i].tolist(),
                SIGMA0_UNIT,
                {
                    "popsize": sizes[fam][0],
                    "bounds": [0.0, 1.0],
                    "seed": (seeds[i] + _FAMILY_SEED[fam]) % (2**31 - 1) + 1,
                    "verbose": -9,
                },
            )
            for i in range(n)
        ]
        for fam in starts
    }
    best = {k: np.asarray(start[k], dtype=float).copy() for k in _FIELDS}
    family = np.array(["hindsight"] * n, dtype=object)
    best_knots = np.column_stack([v0, np.repeat(v_hind[:, None], budget.knots - 1, axis=1)])
    best_onset = np.stack([np.full(n, x_hi), np.zeros(n), v0], axis=1)
    best_rule = np.full((n, len(rule_names)), np.nan)
    fam_best = {fam: np.full(n, -np.inf) for fam in starts}
    # one more candidate per episode: holding the initial speed (u = 0), the plain member of
    # both families that neither search starts from
    hold = run_batch(task, seeds, roads, SpeedProfiles(v0[:, None]), config=config)
    better = hold["return"] > best["return"]
    family[better] = "hold"
    for key in _FIELDS:
        best[key][better] = hold[key][better]
    for g in range(max(gens for _, gens in sizes.values())):
        parts, asked, meta = [], {}, []
        for fam, (pop, gens) in sizes.items():
            if g >= gens:
                continue
            asked[fam] = [np.asarray(es.ask()) for es in strategies[fam]]
            u = np.concatenate(asked[fam])
            rows_v0 = np.repeat(v0, pop)
            if fam == "knots":
                knots = np.column_stack([rows_v0, speeds_of(u)])
                parts.append((len(u), SpeedProfiles(knots)))
                meta.append((fam, pop, knots))
            elif fam == "rule":
                params = rule_lo + np.clip(u, 0.0, 1.0) * (rule_hi - rule_lo)
                parts.append((len(u), BrakingRules(params, rule_names)))
                meta.append((fam, pop, params))
            else:
                x, a, vf = onset_of(u)
                parts.append((len(u), OnsetProfiles(rows_v0, x, a, vf)))
                meta.append((fam, pop, np.stack([x, a, vf], axis=1)))
        reps = [pop for _, pop, _ in meta]
        out = run_batch(
            task,
            np.concatenate([np.repeat(seeds, p) for p in reps]),
            np.concatenate([np.repeat(roads, p) for p in reps]),
            Families(parts),
            config=config,
        )
        offset = 0
        for fam, pop, params in meta:
            ret = out["return"][offset : offset + n * pop].reshape(n, pop)
            for i, es in enumerate(strategies[fam]):
                es.tell(list(asked[fam][i]), (-ret[i]).tolist())
                j = int(np.argmax(ret[i]))
                row = offset + i * pop + j
                if ret[i, j] > fam_best[fam][i]:
                    fam_best[fam][i] = ret[i, j]
                    if fam == "knots":
                        best_knots[i] = params[i * pop + j]
                    elif fam == "rule":
                        best_rule[i] = params[i * pop + j]
                    else:
                        best_onset[i] = params[i * pop + j]
                if ret[i, j] > best["return"][i]:
                    family[i] = fam
                    for key in _FIELDS:
                        best[key][i] = out[key][row]
            offset += n * pop
        if log is not None:
            log(f"  optimiser {task}: generation {g + 1}")
    return {
        **best,
        "family": family,
        "knots": best_knots,
        "onset": best_onset,
        "rule": best_rule,
        "initial_speed": v0,
        "evaluations": np.full(n, sum(p * g for p, g in sizes.values()) + 1),
    }


def best_known(
    optimiser: np.ndarray, scored: Mapping[str, np.ndarray], *, tolerance: float = 1e-9
) -> tuple[np.ndarray, dict[str, int]]:
    """The best known return of each episode and the episodes where a policy beat the optimiser.

    Parameters
    ----------
    optimiser : numpy.ndarray
        (n,) the optimiser's returns (the ``oracle`` rung).
    scored : mapping
        Policy name -> (runs, n) or (n,) returns of every policy scored on the same episodes.
    tolerance : float
        A policy beats the optimiser on an episode where its return exceeds it by more than
        this (return units).

    Returns
    -------
    (numpy.ndarray, dict)
        The per-episode maximum over the optimiser and every run of every policy, and per
        policy the number of episodes where any of its runs beat the optimiser.
    """
    top = np.asarray(optimiser, dtype=float).copy()
    beaten: dict[str, int] = {}
    for name, returns in scored.items():
        r = np.atleast_2d(np.asarray(returns, dtype=float))
        if r.shape[-1] != top.shape[0]:
            raise ValueError(
                f"policy {name!r}: returns for {r.shape[-1]} episodes, the optimiser has "
                f"{top.shape[0]}"
            )
        runs_best = r.max(axis=0)
        beaten[name] = int(np.sum(runs_best > np.asarray(optimiser) + tolerance))
        top = np.maximum(top, runs_best)
    return top, beaten


def replay(task: str, published: Mapping[str, Any], refs: Mapping[str, Any]) -> dict[str, Any]:
    """The optimiser's solutions of one test set replayed on another's episodes.

    Each episode of ``refs`` takes the solution of the ``published`` episode of its road class
    with the nearest initial speed (what a policy that memorised the published set would do on
    episodes it has not seen: the first observation gives the class and the initial speed
    away), started at its own initial speed; privileged like the references (exact speed and
    position). Returns ``return``, ``daf``, ``travel_time`` (1, n), ``payload``,
    ``initial_speed`` (n,) and ``config_hash``: one run's stats, as a scored policy's.
    """
    opt_p, opt_t = published["optimiser"], refs["optimiser"]
    roads_p = np.asarray(published["roads"])
    v0_p, v0_t = np.asarray(opt_p["initial_speed"]), np.asarray(opt_t["initial_speed"])
    pick = []
    for road, v in zip(refs["roads"], v0_t, strict=True):
        same = np.flatnonzero(roads_p == road)
        if not same.size:
            raise ValueError(f"road class {road!r} has no episode in the published test set")
        pick.append(int(same[np.argmin(np.abs(v0_p[same] - v))]))
    families = [opt_p["family"][j] for j in pick]
    parts = []
    for i, (j, fam) in enumerate(zip(pick, families, strict=True)):
        if fam == "onset":
            x, a, vf = opt_p["onset"][j]
            parts.append((1, OnsetProfiles([v0_t[i]], [x], [a], [vf])))
        elif fam == "rule":  # the published rule's parameters
            parts.append((1, BrakingRules(opt_p["rule"][j][None], list(BRAKING_BOUNDS))))
        elif fam == "knots":  # the published profile from this episode's initial speed
            knots = np.array(opt_p["knots"][j], dtype=float)
            knots[0] = v0_t[i]
            parts.append((1, SpeedProfiles(knots[None, :])))
        else:  # a held speed: the published hindsight constant, or the initial speed
            v = published["hindsight_speed"][j] if fam == "hindsight" else v0_t[i]
            parts.append((1, SpeedProfiles(np.array([[v]], dtype=float))))
    return run_stats([run_batch(task, refs["seeds"], refs["roads"], Families(parts))])
