"""How closely the same computation must agree: bit for bit on one machine, to tolerances across.

The policy, written once (docs/architecture.md §6 explains it, with the measured spreads):

- **Bit for bit** on one machine, in one environment: repeated calls, a single env against a
  row of a vector env, a resumed study against an uninterrupted one, a chunked run against an
  unchunked one when the same code path runs. Those tests compare with ``==``.
- **Across machines** (another CPU, another BLAS kernel set such as ``OPENBLAS_CORETYPE``,
  another numba target such as ``NUMBA_CPU_NAME``), and across paths that round differently
  (BLAS thread counts, the compiled kernel against the numpy path), results agree to stated
  tolerances, not bit for bit. Every comparison of a fresh result with one stored earlier (a
  golden file, a literal in a test, a number printed in a document) follows them:

  - **float64 results** (DAFs, deflections, forces, rewards, every numeric ``info`` entry):
    ``|a - b| <= REPRODUCIBILITY_RTOL * (|b| + scale)``, where ``scale`` is the largest
    magnitude of the compared block (a history, or each column of one): entries that pass
    through zero inherit the block's absolute accuracy, not an impossible relative one.
  - **running ratios** (the running DAF histories of ``info``, R_D(t) / R_S(t), whose
    denominator starts from zero): ``RUNNING_RATIO_RTOL`` instead of ``REPRODUCIBILITY_RTOL``.
  - **float32 observations** (the Gymnasium boundary): within ``OBSERVATION_ULPS`` float32
    units in the last place of the stored value, or ``OBSERVATION_ULPS`` float32 epsilons of
    the block's scale. A float64 difference of 1e-9 flips the rounding of about one entry in
    ten by one ulp, and entries near zero move by many of their own ulps.
  - **Printed numbers** (documents, tables, CSVs): a printed number matches the recomputed
    value when they differ by at most half a unit of the last printed digit plus
    ``rtol * |value| + atol``; compared as numbers, never as strings.
  - **rollouts of a learned policy** (a float32 network): ``LEARNED_POLICY_RTOL``.

Why the float64 tolerance is not the machine epsilon: the bridge's generalized eigenproblem
is solved by LAPACK, whose backward error is about ``eps * lambda_max`` for every eigenvalue,
so the low modes (the ones that matter) carry a relative error up to ``eps * lambda_max /
lambda`` (1e-8 for the paper's bridge), and another BLAS kernel set or thread count rounds them
differently. Measured on one machine between OpenBLAS's Haswell and SkylakeX kernels over the
v0 golden rollouts: 5e-9 in a DAF, 7e-8 of the block's scale in the per-monitor DAFs, one float32
ulp in 4-16 % of the observation entries.
"""

from __future__ import annotations

import contextlib
import re
from collections.abc import Callable, Iterator
from dataclasses import dataclass

import numpy as np
from threadpoolctl import threadpool_limits

__all__ = [
    "DEFAULT_BLAS_THREADS",
    "LEARNED_POLICY_RTOL",
    "OBSERVATION_ULPS",
    "REPRODUCIBILITY_RTOL",
    "RUNNING_RATIO_RTOL",
    "NumberMismatch",
    "assert_reproducible",
    "blas_limit",
    "compare_printed_text",
    "mismatches",
    "printed_matches",
    "printed_resolution",
]

#: Relative agreement of float64 results of the same crossings computed on another machine, BLAS
#: kernel set or thread count, or another path (compiled kernel or numpy, batch size). Measured
#: (models built under 1 and 2 BLAS threads, 1200 crossings of the paper's and a simply supported
#: bridge, G_d 32e-6/512e-6/8192e-6 m^3, 5 and 20 m/s): at most 6.6e-9 in a DAF, 6.7e-9 in a
#: deflection, 1.3e-8 of the static axle load in the smallest tyre force; OpenBLAS Haswell
#: against SkylakeX kernels: 7e-8 of the block's scale in the v0 golden rollouts' ``info``.
REPRODUCIBILITY_RTOL = 1e-7

#: Float32 units in the last place that a float32 observation may move across machines.
OBSERVATION_ULPS = 4

#: Relative agreement, of their block's scale, of running ratios whose denominator starts from
#: zero: the running DAF histories (``info["daf"]``, ``"im"``, ``"daf_monitors"``), R_D(t) /
#: R_S(t). Early in a crossing R_S(t) is a small fraction of its final value, so the ratio's
#: error is the responses' relative error times R_S,final / R_S(t). Measured: 1.7e-7 of the
#: block's scale between models built under 1 and 2 BLAS threads (v1 golden rollouts), 7e-8
#: between OpenBLAS's Haswell and SkylakeX kernels (v0); the final DAFs agree to 7e-9.
RUNNING_RATIO_RTOL = 1e-6

#: Relative agreement across machines of results of a learned policy's rollouts (returns, DAFs,
#: travel times of ``vbi-bench``'s learned rows): the float32 network rounds an action one ulp
#: differently, the closed loop carries it (measured: 1.4e-5 with torch 2.13.0+cpu, SB3 2.9.2).
LEARNED_POLICY_RTOL = 1e-4

_FLOAT32_EPS = float(np.finfo(np.float32).eps)

#: BLAS threads inside ``simulate``, ``reference_crossing`` and every model build (the bridge's
#: eigenproblem) unless told otherwise: LAPACK's generalized eigensolver rounds differently
#: under another thread count, so a model built under one thread is the same whatever the
#: caller's setting, and the same model serves a ``simulate`` call and an env in one process.
DEFAULT_BLAS_THREADS = 1


@contextlib.contextmanager
def blas_limit(threads: int | None) -> Iterator[None]:
    """Run the block with at most ``threads`` BLAS threads (threadpoolctl).

    Parameters
    ----------
    threads : int or None
        BLAS threads inside the block (>= 1); None leaves the libraries' settings.
    """
    if threads is None:
        yield
        return
    with threadpool_limits(limits=int(threads), user_api="blas"):
        yield


def _block_scale(expected: np.ndarray, axis: int | None) -> np.ndarray:
    magnitude = np.abs(expected)
    if magnitude.ndim == 0:
        return magnitude
    return np.max(magnitude, axis=axis, keepdims=True)


def _allowance(expected: np.ndarray, *, float32: bool, rtol: float, axis: int | None) -> np.ndarray:
    scale = _block_scale(expected, axis)
    if float32:
        stored = np.abs(expected.astype(np.float32))
        ulp = np.spacing(stored).astype(np.float64)
        return OBSERVATION_ULPS * (ulp + _FLOAT32_EPS * scale)
    return rtol * (np.abs(expected) + scale)


def mismatches(
    actual: np.ndarray,
    expected: np.ndarray,
    *,
    float32: bool = False,
    rtol: float = REPRODUCIBILITY_RTOL,
    axis: int | None = 0,
) -> np.ndarray:
    """Where ``actual`` departs from the stored ``expected`` by more than the policy allows.

    Parameters
    ----------
    actual, expected
        The fresh and the stored values, of one shape (any unit: the test is relative).
        NaN matches NaN and an infinity the same infinity; anything else non-finite is a
        mismatch.
    float32
        Compare as float32 observations (``OBSERVATION_ULPS``) instead of float64 results.
    rtol
        The float64 relative tolerance (ignored for float32).
    axis
        The axis along which a block's scale is taken (0: each column of a history is a
        block; None: the whole array is one block).

    Returns
    -------
    numpy.ndarray
        Boolean, ``True`` where the two disagree.
    """
    a = np.asarray(actual, dtype=np.float64)
    b = np.asarray(expected, dtype=np.float64)
    if a.shape != b.shape:
        raise ValueError(f"shapes differ: actual {a.shape}, expected {b.shape}")
    finite = np.isfinite(b)
    same_special = (np.isnan(a) & np.isnan(b)) | (~finite & (a == b))
    b_finite = np.where(finite, b, 0.0)
    allowed = _allowance(b_finite, float32=float32, rtol=rtol, axis=axis)
    with np.errstate(invalid="ignore"):
        far = ~(np.abs(a - b_finite) <= allowed)
    return np.where(finite, far, ~same_special)


def assert_reproducible(
    actual: np.ndarray,
    expected: np.ndarray,
    *,
    float32: bool = False,
    rtol: float = REPRODUCIBILITY_RTOL,
    axis: int | None = 0,
    err_msg: str = "",
) -> None:
    """Raise ``AssertionError`` where ``actual`` departs from ``expected`` beyond the policy.

    Parameters are those of :func:`mismatches`; ``err_msg`` heads the message, which names
    the worst entry, its two values and the allowance there.
    """
    a = np.asarray(actual, dtype=np.float64)
    b = np.asarray(expected, dtype=np.float64)
    bad = mismatches(a, b, float32=float32, rtol=rtol, axis=axis)
    if not bad.any():
        return
    kind = f"{OBSERVATION_ULPS} float32 ulps" if float32 else f"rtol {rtol:g}"
    index = tuple(int(i) for i in np.argwhere(bad)[0])
    raise AssertionError(
        f"{err_msg}: {int(bad.sum())} of {bad.size} entries beyond the reproducibility policy "
        f"({kind}, block scale along axis {axis}); first at {index}: "
        f"actual {a[index]!r}, expected {b[index]!r}"
    )


# ------------------------------------------------------------------------- printed numbers

#: A printed number: optional sign, digits (1 234 or 1,234 are two numbers: a space or comma
#: ends one), a fraction, an exponent; not inside a word (a commit or config hash, ``v1``,
#: ``10m``), which is compared as text.
_NUMBER = re.compile(
    r"(?<![A-Za-z0-9_.])[-+−]?(?:\d+\.?\d*|\.\d+)(?:[eE][-+−]?\d+)?(?![A-Za-z0-9_])"
)


def _parse(printed: str) -> float:
    return float(printed.strip().replace("−", "-"))


def printed_resolution(printed: str) -> float:
    """Half a unit of the last digit a printed number shows.

    ``"1.20"`` -> 0.005, ``"2.6e-08"`` -> 5e-10, ``"40"`` -> 0.5.
    """
    text = printed.strip().replace("−", "-").lstrip("+-")
    mantissa, _, exponent = text.lower().partition("e")
    decimals = len(mantissa.split(".")[1]) if "." in mantissa else 0
    return 0.5 * 10.0 ** (int(exponent or 0) - decimals)


def printed_matches(
    printed: str, value: float, *, rtol: float = REPRODUCIBILITY_RTOL, atol: float = 0.0
) -> bool:
    """Whether the number ``printed`` is ``value`` as printed, across machines.

    Parameters
    ----------
    printed
        The number as a document shows it (``"1.2052"``, ``"+2.63e-08"``, ``"−0.3"``).
    value
        The recomputed value.
    rtol, atol
        What the recomputation may move across machines: ``rtol * |value| + atol`` on top of
        half a unit of the last printed digit (a value on a rounding boundary may print
        either way on another CPU).

    Returns
    -------
    bool
    """
    if not np.isfinite(value):
        return str(float(value)) == printed.strip().lower().lstrip("+")
    slack = printed_resolution(printed) * (1 + 1e-9) + rtol * abs(value) + atol
    return abs(_parse(printed) - value) <= slack


@dataclass(frozen=True)
class NumberMismatch:
    """One difference between a regenerated text and the committed one."""

    line: int
    committed: str
    regenerated: str

    def __str__(self) -> str:
        """Where, and the two lines."""
        return f"line {self.line}: committed {self.committed!r}, regenerated {self.regenerated!r}"


def compare_printed_text(
    regenerated: str,
    committed: str,
    *,
    rtol: float = REPRODUCIBILITY_RTOL,
    atol: float = 0.0,
    ignore_lines: re.Pattern[str] | None = None,
    line_rtol: Callable[[str], float] | None = None,
) -> list[NumberMismatch]:
    """List the differences between two texts beyond the reproducibility policy.

    The texts (a regenerated CSV or Markdown file and the committed one) must have the same
    lines with the same words; their numbers are compared as numbers: two printed numbers
    match when they differ by at most one unit of the last digit either shows (each may have
    rounded its value the other way) plus ``rtol`` times the larger and ``atol``.

    Parameters
    ----------
    regenerated, committed
        The two texts.
    rtol, atol
        As in :func:`printed_matches`, for the values behind the printed numbers.
    ignore_lines
        Lines (of the committed text) matching this are compared as nothing (timings, commit
        hashes); the regenerated text must still have a line there.
    line_rtol
        The ``rtol`` of a line, from the committed line (e.g. ``LEARNED_POLICY_RTOL`` for the
        rows of a learned policy); ``rtol`` where None.

    Returns
    -------
    list of NumberMismatch
        Empty when the texts agree.
    """
    new_lines = regenerated.splitlines()
    old_lines = committed.splitlines()
    out: list[NumberMismatch] = []
    if len(new_lines) != len(old_lines):
        out.append(NumberMismatch(0, f"{len(old_lines)} lines", f"{len(new_lines)} lines"))
    for number, (new, old) in enumerate(zip(new_lines, old_lines, strict=False), start=1):
        if new == old or (ignore_lines is not None and ignore_lines.search(old)):
            continue
        if _NUMBER.sub("#", new) != _NUMBER.sub("#", old):
            out.append(NumberMismatch(number, old, new))
            continue
        tol = rtol if line_rtol is None else line_rtol(old)
        for a, b in zip(_NUMBER.findall(new), _NUMBER.findall(old), strict=True):
            va, vb = _parse(a), _parse(b)
            slack = 2 * max(printed_resolution(a), printed_resolution(b)) * (1 + 1e-9)
            if abs(va - vb) > slack + tol * max(abs(va), abs(vb)) + atol:
                out.append(NumberMismatch(number, old, new))
                break
    return out
