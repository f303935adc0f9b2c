"""The road-class (and payload) estimator of the experts: a linear discriminant on log-RMS
features of onboard responses (see :class:`RoughnessEstimator`)."""

from __future__ import annotations

import dataclasses
from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np

__all__ = ["RoughnessEstimator", "level_index"]


@dataclasses.dataclass(frozen=True)
class RoughnessEstimator:
    """Road class (and payload) from the log-RMS of onboard responses: a linear discriminant.

    Model: the feature vector f (k log-RMS values of the channel groups over the estimation
    window, SI units) is ``means[c, p] + speed_slope * ln(v / 1 m/s)`` plus Gaussian noise of
    a covariance shared by all cells (inverse: ``precision``), c the road class index
    (A = 0 ... D = 3), p the payload level index. The estimate is the cell of the smallest
    Mahalanobis distance, among the cells of the observed payload where it is observed; its
    thresholds are the discriminant's boundaries.

    Parameters
    ----------
    channels : tuple of tuple of str
        The channel groups (name patterns, :data:`ROUGHNESS_CHANNELS`).
    means : numpy.ndarray
        (n_classes, n_payloads, k) cell means of f.
    speed_slope : numpy.ndarray
        (k,) d f / d ln v.
    precision : numpy.ndarray
        (k, k) inverse of the residual covariance.
    payload_levels : tuple of float
        The payload fractions of the payload index.
    classes : tuple of str
        The road classes of the class index.
    """

    channels: tuple[tuple[str, ...], ...]
    means: np.ndarray
    speed_slope: np.ndarray
    precision: np.ndarray
    payload_levels: tuple[float, ...]
    classes: tuple[str, ...] = ("A", "B", "C", "D")

    @classmethod
    def fit(
        cls,
        features: np.ndarray,
        speed: np.ndarray,
        road: np.ndarray,
        payload: np.ndarray,
        channels: Sequence[Sequence[str]],
        payload_levels: Sequence[float],
        classes: Sequence[str] = ("A", "B", "C", "D"),
    ) -> RoughnessEstimator:
        """Least-squares fit of the model on labelled episodes.

        Parameters
        ----------
        features : numpy.ndarray
            (n, k) log-RMS features.
        speed : numpy.ndarray
            (n,) mean speed over the window (m/s).
        road : numpy.ndarray
            (n,) road class letters.
        payload : numpy.ndarray
            (n,) payload fractions (levels of ``payload_levels``).
        channels, payload_levels, classes
            As the class's fields.
        """
        f = np.asarray(features, dtype=float)
        n, k = f.shape
        ci = np.array([list(classes).index(r) for r in np.asarray(road)])
        pi = level_index(np.asarray(payload, dtype=float), payload_levels)
        nc, npay = len(classes), len(payload_levels)
        cell = ci * npay + pi
        X = np.column_stack([np.eye(nc * npay)[cell], np.log(np.asarray(speed, dtype=float))])
        missing = np.setdiff1d(np.arange(nc * npay), cell)
        if missing.size:
            raise ValueError(
                f"features of {n} episodes are not allowed: cells {missing.tolist()} (class "
                f"index * {npay} + payload index) have no episode"
            )
        coef, *_ = np.linalg.lstsq(X, f, rcond=None)
        resid = f - X @ coef
        cov = resid.T @ resid / max(n - X.shape[1], 1)
        return cls(
            channels=tuple(tuple(g) for g in channels),
            means=coef[:-1].reshape(nc, npay, k),
            speed_slope=coef[-1],
            precision=np.linalg.inv(cov + 1e-12 * np.eye(k)),
            payload_levels=tuple(float(p) for p in payload_levels),
            classes=tuple(classes),
        )

    def distances(
        self, features: np.ndarray, speed: np.ndarray, payload: np.ndarray | None = None
    ) -> np.ndarray:
        """(n, n_classes, n_payloads) squared Mahalanobis distances; inf off the observed
        payload level (``payload``: (n,) fractions, None where unobserved)."""
        f = np.asarray(features, dtype=float)
        g = f - np.log(np.asarray(speed, dtype=float))[:, None] * self.speed_slope
        d = g[:, None, None, :] - self.means[None]
        d2 = np.einsum("ncpk,kl,ncpl->ncp", d, self.precision, d)
        if payload is not None:
            pi = level_index(np.asarray(payload, dtype=float), self.payload_levels)
            off = np.arange(len(self.payload_levels))[None, :] != pi[:, None]
            d2 = np.where(off[:, None, :], np.inf, d2)
        return d2

    def estimate(
        self, features: np.ndarray, speed: np.ndarray, payload: np.ndarray | None = None
    ) -> dict[str, np.ndarray]:
        """The estimates of n episodes.

        Returns
        -------
        dict
            ``road_index`` (n,) int (A = 0), ``payload_index`` (n,) int, ``roughness`` (n,)
            posterior mean class index (the discriminant's softmax), ``payload`` (n,)
            posterior mean payload fraction.
        """
        d2 = self.distances(features, speed, payload)
        n, nc, npay = d2.shape
        flat = d2.reshape(n, -1)
        best = np.argmin(flat, axis=1)
        w = np.exp(-0.5 * (flat - flat[np.arange(n), best][:, None]))
        w = (w / w.sum(axis=1, keepdims=True)).reshape(n, nc, npay)
        return {
            "road_index": best // npay,
            "payload_index": best % npay,
            "roughness": w.sum(axis=2) @ np.arange(nc, dtype=float),
            "payload": w.sum(axis=1) @ np.asarray(self.payload_levels),
        }

    def to_dict(self) -> dict[str, Any]:
        """Plain values (JSON)."""
        return {
            "channels": [list(g) for g in self.channels],
            "means": np.asarray(self.means).tolist(),
            "speed_slope": np.asarray(self.speed_slope).tolist(),
            "precision": np.asarray(self.precision).tolist(),
            "payload_levels": list(self.payload_levels),
            "classes": list(self.classes),
        }

    @classmethod
    def from_dict(cls, data: Mapping[str, Any]) -> RoughnessEstimator:
        """The inverse of :meth:`to_dict`."""
        return cls(
            channels=tuple(tuple(g) for g in data["channels"]),
            means=np.asarray(data["means"], dtype=float),
            speed_slope=np.asarray(data["speed_slope"], dtype=float),
            precision=np.asarray(data["precision"], dtype=float),
            payload_levels=tuple(float(p) for p in data["payload_levels"]),
            classes=tuple(data["classes"]),
        )


def level_index(payload: np.ndarray, levels: Sequence[float]) -> np.ndarray:
    return np.argmin(np.abs(payload[:, None] - np.asarray(levels)[None, :]), axis=1)
