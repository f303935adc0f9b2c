"""The reproducibility policy's comparisons (vbi_env.core.reproducibility) accept what another
machine may change and nothing more."""

from __future__ import annotations

import numpy as np
import pytest

from vbi_env.core.reproducibility import (
    OBSERVATION_ULPS,
    REPRODUCIBILITY_RTOL,
    assert_reproducible,
    compare_printed_text,
    mismatches,
    printed_matches,
    printed_resolution,
)


def ulps_away(x: np.ndarray, n: int) -> np.ndarray:
    """``x`` (float32) moved by ``n`` float32 units in the last place, away from zero."""
    bits = np.asarray(x, np.float32).view(np.int32)
    return (bits + np.int32(n)).view(np.float32)


def test_float32_observations_within_the_ulps_pass_and_beyond_fail():
    rng = np.random.default_rng(0)
    stored = (rng.standard_normal((40, 6)) * [1.0, 1e-3, 10.0, 1.0, 2.0, 0.5]).astype(np.float32)
    moved = ulps_away(stored, OBSERVATION_ULPS)
    assert not mismatches(moved, stored, float32=True).any()
    # one entry 3 allowances off (the scale term included) is caught, and only it
    worse = moved.astype(np.float64)
    worse[5, 2] = stored[5, 2] + 3 * OBSERVATION_ULPS * (
        np.spacing(abs(stored[5, 2])) + np.finfo(np.float32).eps * np.abs(stored[:, 2]).max()
    )
    bad = mismatches(worse, stored, float32=True)
    assert bad.sum() == 1 and bad[5, 2]
    with pytest.raises(AssertionError, match=r"1 of 240 entries.*first at \(5, 2\)"):
        assert_reproducible(worse, stored, float32=True, err_msg="obs")


def test_entries_near_zero_inherit_the_column_scale():
    """A column through zero: an entry of 1e-9 may move by eps32 of the column's 1.0 (many of
    its own ulps), not by its own relative precision; another column's scale does not leak."""
    stored = np.array([[1.0, 1e-6], [1e-9, 1e-9]], np.float32)
    moved = stored.astype(np.float64) + np.array([[0.0, 0.0], [1e-7, 0.0]])
    assert not mismatches(moved, stored, float32=True).any()
    moved[1, 1] += 1e-10  # column 1's scale is 1e-6: allowed 4 * 1.2e-7 * 1e-6
    assert mismatches(moved, stored, float32=True)[1, 1]
    # one block for the whole array: column 1 then inherits 1.0's scale
    assert not mismatches(moved, stored, float32=True, axis=None).any()


def test_float64_results_at_the_reproducibility_rtol():
    stored = np.array([1.2, -3.0, 0.0, 5e-3])
    assert not mismatches(stored * (1 + 0.5 * REPRODUCIBILITY_RTOL), stored).any()
    # the zero entry may move by the scale's share (3.0 * rtol), not more
    near = stored.copy()
    near[2] = 2.9 * REPRODUCIBILITY_RTOL
    assert not mismatches(near, stored).any()
    near[2] = 3.1 * REPRODUCIBILITY_RTOL
    assert mismatches(near, stored).tolist() == [False, False, True, False]
    assert mismatches(stored * (1 + 5 * REPRODUCIBILITY_RTOL), stored).any()
    # a 0/1 flag that flips is a mismatch
    assert mismatches(np.array([0.0, 1.0]), np.array([1.0, 1.0]))[0]


def test_non_finite_and_shape():
    stored = np.array([np.nan, np.inf, -np.inf, 1.0])
    assert not mismatches(stored.copy(), stored).any()
    assert mismatches(np.array([1.0, np.inf, np.inf, np.nan]), stored).tolist() == [
        True,
        False,
        True,
        True,
    ]
    with pytest.raises(ValueError, match="shapes differ"):
        mismatches(np.zeros(3), np.zeros(4))


def test_printed_numbers_compare_as_numbers():
    assert printed_resolution("1.20") == pytest.approx(0.005)
    assert printed_resolution("+2.63e-08") == pytest.approx(5e-11)
    assert printed_resolution("40") == 0.5
    assert printed_resolution("−0.3") == pytest.approx(0.05)
    # a value on a rounding boundary prints either way on another machine
    boundary = 1.20525
    assert printed_matches("1.2052", boundary + 1e-12)
    assert printed_matches("1.2053", boundary - 1e-12)
    assert not printed_matches("1.2054", boundary)
    assert printed_matches("+2.62e-08", 2.6247e-8) and printed_matches("+2.63e-08", 2.6253e-8)
    assert not printed_matches("+2.63e-08", 2.6e-8, rtol=0.0, atol=1e-11)
    assert printed_matches("−0.30", -0.3)
    assert printed_matches("nan", float("nan")) and not printed_matches("1.0", float("nan"))


def test_regenerated_text_against_the_committed_one():
    committed = "| a | 1.2052 | 3 |\n| b | 2.63e-08 | x |\nrun on 2026-12-01 in 3.1 s\n"
    same_numbers = "| a | 1.2053 | 3 |\n| b | 2.62e-08 | x |\nrun on 2026-12-25 in 9.9 s\n"
    timing = __import__("re").compile(r"^run on")
    assert compare_printed_text(same_numbers, committed, ignore_lines=timing) == []
    found = compare_printed_text(same_numbers, committed)
    assert [m.line for m in found] == [3]
    moved = "| a | 1.2060 | 3 |\n| b | 2.63e-08 | x |\nrun on 2026-12-01 in 3.1 s\n"
    assert [m.line for m in compare_printed_text(moved, committed)] == [1]
    worded = "| a | 1.2052 | 3 |\n| c | 2.63e-08 | x |\nrun on 2026-12-01 in 3.1 s\n"
    assert [m.line for m in compare_printed_text(worded, committed)] == [2]
    assert compare_printed_text(committed + "extra\n", committed)[0].line == 0
