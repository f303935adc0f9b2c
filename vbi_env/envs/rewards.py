"""Every reward term of the control tasks, v0 and v1/v2 (docs/model.md §9), all dimensionless.

With D the distance from the start to the exit (front axle at L + vehicle length, m),
T_ref = D / ``reference_speed`` (s), dt_s a decision step's duration (s) and g = 9.81 m/s²
(``GRAVITY``); each term is 0 on the rows that did not move:

- ``progress`` (v0) = w_p x (distance travelled before the exit) / D: sums to w_p over a
  completed crossing (:func:`progress_term`);
- ``time`` = -w_t x (time before the exit in the step) / T_ref: crossing quickly pays
  (:func:`time_term`);
- ``daf`` = -w_d x (growth of IM_ref over the step), IM_ref = max over the counted monitored
  points of max(R_D / R_S_ref - 1, 0) with R_S_ref the static deflection of the complete
  crossing (of the episode's payload, v1): sums to -w_d x the final governing impact factor
  (:func:`impact_reference`, :func:`daf_term`); under the v1 ``"full"`` observation IM_ref is
  a function of the running-amplification block (Markov);
- ``comfort`` = -w_c x (dt_s / T_ref) x mean over axles of the step's largest |vertical body
  acceleration| / g (:func:`comfort_term`);
- ``jerk`` (v1) = -w_j x Σ |a_k - a_(k-1)| / g over the step's actuator sub-intervals k, a_k
  the achieved longitudinal acceleration held over sub-interval k (a_0: the previous step's
  last, in the observation): the total variation of the longitudinal acceleration, so a
  square wave costs in proportion to its swings (:func:`jerk_term`, :class:`StepRecord`);
- ``speed_limit`` (SpeedControl) = -w_s x ∫ max(v - v_lim, 0) dt / (v_lim T_ref), exact over
  each step (v0) or sub-interval (v1), the speed being linear within it
  (:func:`speed_excess_integral`, :func:`speed_limit_term`);
- ``target`` (Braking) = -w_target x max(v_t - v_target, 0) / v_target once, in the step in
  which the front axle passes the target point at speed v_t, exact within the step or
  sub-interval (:func:`speed_at_position`, :func:`target_excess`, :func:`target_term`).

The v0 tasks compute their terms from one :class:`Transition` per decision step; the actuator
tasks (v1, v2) accumulate a :class:`StepRecord` over the sub-intervals of the step.
"""

from __future__ import annotations

import dataclasses

import numpy as np

from vbi_env.core import GRAVITY

__all__ = [
    "StepRecord",
    "Transition",
    "comfort_term",
    "daf_term",
    "impact_reference",
    "impact_reference_weights",
    "jerk_term",
    "progress_term",
    "speed_at_position",
    "speed_excess_integral",
    "speed_limit_term",
    "target_excess",
    "target_term",
    "time_term",
]

#: Monitored points whose static reference is below this fraction of the largest one are left
#: out of IM_ref (their ratio R_D / R_S would be noise).
SMALL_REFERENCE = 1e-3


@dataclasses.dataclass
class Transition:
    """One decision step of B episodes (start 0, end 1), for the reward terms.

    Positions in m, speeds in m/s, steps in integrator steps, accelerations in m/s².
    """

    x0: np.ndarray
    x1: np.ndarray
    v0: np.ndarray
    v1: np.ndarray
    k0: np.ndarray
    k1: np.ndarray
    command: np.ndarray | None  # requested acceleration, (B,)
    accel: np.ndarray | None  # applied acceleration, (B,)
    body_acceleration: np.ndarray  # (B, n) largest |body acceleration| of the step (m/s^2)
    active: np.ndarray  # rows that moved without numerical failure
    frozen: np.ndarray  # rows that did not take part in the step


def progress_term(
    t: Transition, weight: float, exit_position: float, travel_distance: float
) -> np.ndarray:
    """Return ``progress``: weight x distance travelled before the exit (m) / D (m), (B,)."""
    progress = (np.minimum(t.x1, exit_position) - np.minimum(t.x0, exit_position)) / (
        travel_distance
    )
    return weight * progress


def time_term(
    k0: np.ndarray,
    k1: np.ndarray,
    weight: float,
    exit_step: np.ndarray,
    dt: float,
    reference_time: float,
) -> np.ndarray:
    """Return ``time``: -weight x time before the exit (s) / T_ref (s), (B,).

    ``k0``, ``k1`` (B,) are the integrator steps at the start and the end of the step,
    ``exit_step`` (B,) the integrator step of each row's exit (a large number while unknown),
    ``dt`` the integrator step (s) and ``reference_time`` T_ref (s).
    """
    before_exit = np.minimum(k1, exit_step) - np.minimum(k0, exit_step)
    return -weight * before_exit * dt / reference_time


def impact_reference_weights(static_reference: np.ndarray) -> np.ndarray:
    """Return 1 / R_S_ref (1/m) of the points that count in IM_ref, 0 for the others, (n_mon,)."""
    ref = static_reference
    points = ref > SMALL_REFERENCE * ref.max()
    return np.where(points, 1.0 / np.where(ref > 0, ref, 1.0), 0.0)


def impact_reference(dynamic_deflection: np.ndarray, weights: np.ndarray) -> np.ndarray:
    """Return IM_ref (B,): max over the points of max(R_D / R_S_ref - 1, 0).

    Parameters
    ----------
    dynamic_deflection : numpy.ndarray
        (B, n_mon) largest |dynamic deflection| so far, R_D (m).
    weights : numpy.ndarray
        (n_mon,) from :func:`impact_reference_weights` (1/m).
    """
    excess = dynamic_deflection * weights - 1.0
    return np.maximum(excess, 0.0).max(axis=1)


def daf_term(growth: np.ndarray, weight: float) -> np.ndarray:
    """Return ``daf``: -weight x the growth of IM_ref over the step, (B,)."""
    return -weight * growth


def comfort_term(
    body_acceleration: np.ndarray,
    weight: float,
    duration: np.ndarray,
    reference_time: float,
    *,
    rounding: str = "v0",
) -> np.ndarray:
    """Return ``comfort``: -weight x (dt_s / T_ref) x mean |body acceleration| / g, (B,).

    Parameters
    ----------
    body_acceleration : numpy.ndarray
        (B, n) the step's largest |vertical body acceleration| above each axle (m/s^2); the
        mean is over the axles.
    weight : float
        w_c (dimensionless).
    duration : numpy.ndarray
        (B,) dt_s, the step's duration (s).
    reference_time : float
        T_ref (s).
    rounding : str
        The order of the products, frozen per version (their trajectories are bit for bit):
        ``"v0"`` -w (r m / g), ``"v1"`` ((-w r) m) / g, r = dt_s / T_ref, m the mean.
    """
    ratio = duration / reference_time
    mean = body_acceleration.mean(axis=1)
    if rounding == "v1":
        return -weight * ratio * mean / GRAVITY
    return -weight * (ratio * mean / GRAVITY)


def jerk_term(acceleration_change: np.ndarray, weight: float) -> np.ndarray:
    """Return ``jerk``: -weight x Σ |a_k - a_(k-1)| / g over the step's sub-intervals, (B,).

    ``acceleration_change`` (B,) is :attr:`StepRecord.acceleration_change` (m/s^2).
    """
    return -weight * acceleration_change / GRAVITY


def speed_limit_term(
    excess: np.ndarray, weight: float, limit: float, reference_time: float
) -> np.ndarray:
    """Return ``speed_limit``: -weight x ∫ max(v - v_lim, 0) dt / (v_lim T_ref), (B,).

    ``excess`` (B,) is the integral over the step (m, :func:`speed_excess_integral`),
    ``limit`` v_lim (m/s) and ``reference_time`` T_ref (s).
    """
    return -weight * excess / (limit * reference_time)


def target_excess(speed_at_target: np.ndarray, target_speed: float) -> np.ndarray:
    """Return max(v_t - v_target, 0) / v_target (dimensionless) of speeds v_t (m/s)."""
    return np.maximum(speed_at_target - target_speed, 0.0) / target_speed


def target_term(excess: np.ndarray, weight: float) -> np.ndarray:
    """Return ``target``: -weight x the relative excess (:func:`target_excess`), (B,)."""
    return -weight * excess


def speed_excess_integral(
    v0: np.ndarray, v1: np.ndarray, limit: float, duration: np.ndarray
) -> np.ndarray:
    """Integrate max(v - limit, 0) dt over a step.

    Parameters
    ----------
    v0, v1 : numpy.ndarray
        Speeds at the start and the end of the step (m/s); the speed is linear in between.
    limit : float
        The speed limit (m/s).
    duration : numpy.ndarray
        The step's duration (s).

    Returns
    -------
    numpy.ndarray
        The integral (m).
    """
    e0 = v0 - limit
    e1 = v1 - limit
    both = (e0 >= 0) & (e1 >= 0)
    change = np.abs(e1 - e0)
    peak = np.maximum(np.maximum(e0, e1), 0.0)
    part = np.divide(peak * peak, 2.0 * change, out=np.zeros_like(peak), where=change > 0)
    out = np.where(both, 0.5 * (e0 + e1), part)
    return out * duration


def speed_at_position(
    x0: np.ndarray, v0: np.ndarray, v1: np.ndarray, accel: np.ndarray, x: float
) -> np.ndarray:
    """Return the speed (m/s) where the front axle passes ``x`` (m) within a step.

    The step runs at constant acceleration ``accel`` (m/s²) from (``x0``, ``v0``) to speed
    ``v1``: v² = v0² + 2 a (x - x0), kept within [min(v0, v1), max(v0, v1)].
    """
    v2 = v0**2 + 2.0 * accel * (x - x0)
    lo = np.minimum(v0, v1)
    hi = np.maximum(v0, v1)
    return np.clip(np.sqrt(np.maximum(v2, 0.0)), lo, hi)


@dataclasses.dataclass
class StepRecord:
    """What one decision step of B actuator-driven episodes accumulates over its sub-intervals.

    Attributes
    ----------
    body_acceleration : numpy.ndarray
        (B, n) largest |vertical body acceleration| above each axle so far (m/s^2).
    acceleration_change : numpy.ndarray
        (B,) Σ |a_k - a_(k-1)| of the achieved longitudinal acceleration so far (m/s^2).
    last_acceleration : numpy.ndarray
        (B,) acceleration held over the latest sub-interval (m/s^2).
    extra : dict
        The task's own accumulators, (B,) arrays by name.
    """

    body_acceleration: np.ndarray
    acceleration_change: np.ndarray
    last_acceleration: np.ndarray
    extra: dict[str, np.ndarray]

    @classmethod
    def start(cls, batch: int, n_axles: int, acceleration: np.ndarray) -> StepRecord:
        """Return the record of a step starting from the held ``acceleration`` (m/s^2, (B,))."""
        return cls(
            body_acceleration=np.zeros((batch, n_axles)),
            acceleration_change=np.zeros(batch),
            last_acceleration=np.array(acceleration, dtype=float, copy=True),
            extra={},
        )

    def add(self, moved: np.ndarray, acceleration: np.ndarray) -> None:
        """Count a sub-interval of the rows ``moved`` ((B,) bool) held at ``acceleration``."""
        change = np.abs(acceleration - self.last_acceleration)
        self.acceleration_change += np.where(moved, change, 0.0)
        self.last_acceleration = np.where(moved, acceleration, self.last_acceleration)

    def accumulate(self, name: str, moved: np.ndarray, value: np.ndarray) -> None:
        """Add ``value`` (B,) to the task accumulator ``name`` on the rows ``moved``."""
        total = self.extra.setdefault(name, np.zeros(moved.shape[0]))
        total += np.where(moved, value, 0.0)
