"""The drive-by baseline: the bridge's first frequency from a crossing vehicle's response.

:func:`estimate_frequency` is the estimator: the peak of the Welch power spectral density
(Hann window, one segment of the whole signal unless ``nperseg`` says otherwise, zero-padded
``pad`` times) inside a frequency band, the PSDs of several crossings averaged first. Its
frequency resolution is fs / nperseg (the bin spacing before padding; for one segment, the
inverse of the signal's duration). :func:`baseline_rows` applies it to one chunk of a data set
(one cell: the same scenario, vehicle, road level and speed), in a band of +-``band`` around
the scenario's FE first frequency f1, on three channels while the front axle is on the deck:

- ``"body"``: the acceleration of vehicle DOF 0 (the front body mass; a rigid body's bounce),
- ``"axle"``: the front axle's hop acceleration,
- ``"contact"``: the deck's acceleration under the front axle (the second central difference
  of ``contact_deflection``, times fs^2): the contact-point response, which no vehicle
  frequency filters.

numpy and scipy only (a leaf of the study package).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
from scipy.signal import welch

from vbi_env.errors import check_choice, check_int, check_real, fail

__all__ = [
    "BASELINE_COLUMNS",
    "CHANNELS",
    "DEFAULT_BAND",
    "FrequencyEstimate",
    "add_shifts",
    "baseline_rows",
    "baseline_summary",
    "channel_signal",
    "estimate_frequency",
]

#: The channels of the baseline.
CHANNELS: tuple[str, ...] = ("body", "axle", "contact")
#: Half-width of the search band around the FE first frequency, relative to it.
DEFAULT_BAND = 0.25
#: Zero-padding factor of the PSD (the peak's grid is resolution / pad).
DEFAULT_PAD = 16

#: Columns of baseline.csv (one row per chunk x channel; Hz unless stated).
BASELINE_COLUMNS: tuple[str, ...] = (
    "chunk",
    "scenario",
    "severity",
    "damage_fraction",
    "vehicle",
    "road_class",
    "gd",  # m^3
    "speed",  # m/s
    "channel",
    "crossings",
    "f1_fe",  # the scenario's FE first frequency
    "f2_fe",
    "f_est",  # peak of the chunk's mean PSD (nan: no peak in the band)
    "resolution",  # fs / samples on the deck
    "error",  # f_est - f1_fe
    "rel_error",  # error / f1_fe (-)
    "within",  # |error| <= resolution
    "single_found",  # fraction of the crossings whose own PSD has a peak in the band
    "single_mean_abs_error",  # mean |error| of the crossings' own estimates (those found)
    "single_within",  # fraction of the crossings within the resolution
    "fe_shift",  # f1_fe - f1_fe of the undamaged scenario (same vehicle, road, speed)
    "est_shift",  # f_est - f_est of the undamaged scenario
)


@dataclass(frozen=True)
class FrequencyEstimate:
    """A peak of a (mean) Welch PSD.

    Attributes
    ----------
    frequency : float
        The peak's frequency (Hz; nan: no peak in the band).
    resolution : float
        fs / nperseg (Hz).
    freqs : numpy.ndarray
        The PSD's frequencies (Hz), zero-padded grid.
    psd : numpy.ndarray
        The PSD (signal unit^2 / Hz), averaged over the leading axes of the signal.
    singles : numpy.ndarray
        The peak of each leading row's own PSD (Hz; nan: none in the band), the signal's
        leading shape (``()`` for one signal).
    """

    frequency: float
    resolution: float
    freqs: np.ndarray
    psd: np.ndarray
    singles: np.ndarray


def estimate_frequency(
    signal: Any,
    fs: float,
    band: Sequence[float],
    *,
    nperseg: int | None = None,
    pad: int = DEFAULT_PAD,
) -> FrequencyEstimate:
    """Estimate a frequency as the peak of the Welch PSD of ``signal`` inside ``band``.

    Parameters
    ----------
    signal : array_like
        Samples, shape (..., n): the last axis is time; the PSDs of the leading axes (several
        crossings) are averaged before the peak is taken.
    fs : float
        Sampling rate (Hz).
    band : (float, float)
        The search band (Hz), 0 <= low < high <= fs / 2.
    nperseg : int or None
        Samples per Welch segment (Hann window, 50 % overlap), 8 <= nperseg <= n; None: n
        (one segment, the finest resolution).
    pad : int
        Zero-padding factor (>= 1): the PSD is evaluated on a grid ``pad`` times finer than
        the resolution.

    Returns
    -------
    FrequencyEstimate
        The highest local maximum of the (mean) PSD inside the band (nan when the PSD has
        none there: it only rises or falls through the band, the flank of a peak outside it),
        the resolution fs / nperseg, the mean PSD and each row's own peak.

    Raises
    ------
    ConfigError
        Bad input, naming the argument, its value and what is allowed.
    """
    fs = check_real("fs", fs, low=0.0, low_open=True, unit="Hz")
    x = np.asarray(signal, dtype=float)
    if x.ndim < 1 or x.shape[-1] < 8:
        fail(
            "signal",
            f"an array of shape {x.shape}",
            "must have at least 8 samples on its last axis",
        )
    if not np.all(np.isfinite(x)):
        fail("signal", "an array with non-finite values", "must be finite")
    n = x.shape[-1]
    if isinstance(band, str) or not isinstance(band, Sequence | np.ndarray) or len(band) != 2:
        fail("band", band, "must be (low, high) in Hz")
    lo = check_real("band[0]", band[0], low=0.0, unit="Hz")
    hi = check_real("band[1]", band[1], low=0.0, high=fs / 2, unit="Hz")
    if not lo < hi:
        fail("band", list(band), "must have low < high")
    seg = n if nperseg is None else check_int("nperseg", nperseg, low=8, high=n)
    pad = check_int("pad", pad, low=1, high=1024)
    freqs, psd = welch(
        x,
        fs=fs,
        window="hann",
        nperseg=seg,
        noverlap=seg // 2,
        nfft=pad * seg,
        detrend="constant",
        axis=-1,
    )
    rows = psd.reshape(-1, psd.shape[-1])
    mean = rows.mean(axis=0)
    peak = float(_band_peaks(freqs, mean[None, :], lo, hi)[0])
    singles = _band_peaks(freqs, rows, lo, hi).reshape(x.shape[:-1])
    return FrequencyEstimate(peak, fs / seg, freqs, mean, singles)


def _band_peaks(freqs: np.ndarray, psd: np.ndarray, lo: float, hi: float) -> np.ndarray:
    """Return the highest local maximum of each row of ``psd`` (R, F) in [lo, hi] (nan: none).

    A local maximum is against its neighbours on the whole grid: a band edge on the flank of a
    stronger peak outside the band is no peak.
    """
    local = np.zeros(psd.shape, dtype=bool)
    local[:, 1:-1] = (psd[:, 1:-1] > psd[:, :-2]) & (psd[:, 1:-1] >= psd[:, 2:])
    local &= (freqs >= lo) & (freqs <= hi)
    best = np.argmax(np.where(local, psd, -np.inf), axis=1)
    return np.where(local.any(axis=1), freqs[best], np.nan)


def on_deck(position: np.ndarray, offset: float, length: float) -> np.ndarray:
    """Mark the samples where the axle ``offset`` (m) behind the front one is on the deck."""
    x = np.asarray(position) - offset
    return (x >= 0.0) & (x <= length)


def channel_signal(chunk: dict[str, Any], channel: str) -> tuple[np.ndarray, float]:
    """Return a chunk's signal of one channel while its front axle is on the deck.

    Parameters
    ----------
    chunk : dict
        A chunk's arrays (:func:`vbi_env.study.driveby_store.load_chunk`, or as computed).
    channel : str
        ``"body"``, ``"axle"`` or ``"contact"`` (:data:`CHANNELS`).

    Returns
    -------
    signal : numpy.ndarray
        (B, n_on): m/s^2 (rad/s^2 for a rigid body's pitch, never chosen here).
    fs : float
        Its sampling rate (Hz).
    """
    check_choice("channel", channel, CHANNELS)
    fs = float(chunk["sampling_rate"])
    mask = on_deck(chunk["position"], 0.0, float(chunk["bridge_length"]))
    if channel == "body":
        return chunk["vehicle_acceleration"][:, mask, 0], fs
    if channel == "axle":
        dof = int(chunk["contact_dofs"][0])
        return chunk["vehicle_acceleration"][:, mask, dof], fs
    w = chunk["contact_deflection"][:, :, 0]
    acc = np.zeros_like(w)
    acc[:, 1:-1] = (w[:, 2:] - 2.0 * w[:, 1:-1] + w[:, :-2]) * fs**2
    inner = mask.copy()  # the second difference spans the axle's arrival and exit: drop them
    idx = np.flatnonzero(mask)
    inner[idx[:1]] = inner[idx[-1:]] = False
    return acc[:, inner], fs


def baseline_rows(
    chunk: dict[str, Any],
    index: int,
    channels: Sequence[str] = CHANNELS,
    band: float = DEFAULT_BAND,
) -> list[dict[str, Any]]:
    """Estimate f1 from one chunk: one row per channel (:data:`BASELINE_COLUMNS`).

    Parameters
    ----------
    chunk : dict
        The chunk's arrays.
    index : int
        The chunk's index (its ``chunk`` column).
    channels : sequence of str
        Channels to estimate from (:data:`CHANNELS`).
    band : float
        Half-width of the search band around the scenario's FE f1, relative (0 < band < 1).

    Returns
    -------
    list of dict
        ``f_est`` from the mean PSD of the chunk's crossings, the single crossings' errors;
        ``fe_shift`` and ``est_shift`` are nan until :func:`add_shifts`.
    """
    band = check_real("band", band, low=0.0, high=1.0, low_open=True, high_open=True)
    f1, f2 = (float(v) for v in chunk["bridge_frequencies"][0, :2])
    lo, hi = f1 * (1.0 - band), f1 * (1.0 + band)
    rows = []
    for channel in channels:
        sig, fs = channel_signal(chunk, channel)
        cell = estimate_frequency(sig, fs, (lo, min(hi, fs / 2)))
        singles = cell.singles
        err = cell.frequency - f1
        single_err = np.abs(singles - f1)
        found = np.isfinite(single_err)
        rows.append(
            {
                "chunk": index,
                "scenario": int(chunk["scenario"][0]),
                "severity": float(chunk["severity"][0]),
                "damage_fraction": float(chunk["damage_fraction"][0]),
                "vehicle": str(chunk["vehicle"][0]),
                "road_class": str(chunk["road_class"][0]),
                "gd": float(chunk["gd"][0]),
                "speed": float(chunk["speed"][0]),
                "channel": channel,
                "crossings": int(sig.shape[0]),
                "f1_fe": f1,
                "f2_fe": f2,
                "f_est": cell.frequency,
                "resolution": cell.resolution,
                "error": err,
                "rel_error": err / f1,
                "within": bool(abs(err) <= cell.resolution),
                "single_found": float(found.mean()),
                "single_mean_abs_error": (
                    float(single_err[found].mean()) if found.any() else math.nan
                ),
                "single_within": float(np.mean(found & (single_err <= cell.resolution))),
                "fe_shift": math.nan,
                "est_shift": math.nan,
            }
        )
    return rows


def _cell_key(row: dict[str, Any]) -> tuple:
    return (row["vehicle"], row["gd"], row["speed"], row["channel"])


def add_shifts(rows: list[dict[str, Any]]) -> list[dict[str, Any]]:
    """Fill ``fe_shift`` and ``est_shift``: each row against the undamaged scenario's row.

    The undamaged row is the one of severity 0 with the same vehicle, road level, speed and
    channel (its first chunk); without one the shifts stay nan. Rows are changed in place.
    """
    reference = {}
    for r in rows:
        if r["severity"] == 0.0 and math.isnan(r["damage_fraction"]):
            reference.setdefault(_cell_key(r), r)
    for r in rows:
        ref = reference.get(_cell_key(r))
        if ref is not None:
            r["fe_shift"] = r["f1_fe"] - ref["f1_fe"]
            r["est_shift"] = r["f_est"] - ref["f_est"]
    return rows


def baseline_summary(rows: Sequence[dict[str, Any]]) -> list[dict[str, Any]]:
    """Summarise the error per vehicle x road class x speed x channel, over the scenarios.

    Returns
    -------
    list of dict
        ``vehicle``, ``road_class``, ``speed`` (m/s), ``channel``, ``cells``, ``found``
        (fraction of the cells with a peak in the band), ``resolution`` (Hz),
        ``mean_abs_error`` and ``max_abs_error`` (Hz) of the cells' estimates found,
        ``within`` (fraction of the cells within the resolution), ``single_within`` (of the
        single crossings).
    """
    groups: dict[tuple, list[dict[str, Any]]] = {}
    for r in rows:
        groups.setdefault((r["vehicle"], r["road_class"], r["speed"], r["channel"]), []).append(r)
    out = []
    for (vehicle, road, speed, channel), rs in groups.items():
        err = np.abs([r["error"] for r in rs])
        found = np.isfinite(err)
        out.append(
            {
                "vehicle": vehicle,
                "road_class": road,
                "speed": speed,
                "channel": channel,
                "cells": len(rs),
                "found": float(found.mean()),
                "resolution": float(np.mean([r["resolution"] for r in rs])),
                "mean_abs_error": float(err[found].mean()) if found.any() else math.nan,
                "max_abs_error": float(err[found].max()) if found.any() else math.nan,
                "within": float(np.mean([r["within"] for r in rs])),
                "single_within": float(np.mean([r["single_within"] for r in rs])),
            }
        )
    return out
