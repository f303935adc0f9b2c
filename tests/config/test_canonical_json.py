"""One canonical JSON for every hash and fingerprint, with the two recorded non-finite spellings."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

from vbi_env.config.canonical import canonical_json


def test_equal_data_gives_equal_text_whatever_the_key_order_or_number_type() -> None:
    a = {"b": [1, 2.5], "a": {"y": np.float64(0.25), "x": np.int64(3)}}
    b = {"a": {"x": 3, "y": 0.25}, "b": (1, 2.5)}
    assert canonical_json(a) == canonical_json(b) == '{"a":{"x":3,"y":0.25},"b":[1,2.5]}'


def test_non_finite_floats_have_the_two_recorded_spellings() -> None:
    data = {"hi": math.inf, "nan": float("nan")}
    text = canonical_json(data)
    assert text == '{"hi":"inf","nan":"nan"}'
    json.loads(text, parse_constant=lambda c: pytest.fail(f"non-standard literal {c}"))
    # the study's fingerprints (resumable manifests on record) keep JSON's literals
    assert canonical_json(data, non_finite="literal") == '{"hi":Infinity,"nan":NaN}'
    assert canonical_json(data, non_finite="literal") == json.dumps(
        data, sort_keys=True, separators=(",", ":")
    )


def test_an_unknown_spelling_is_refused() -> None:
    with pytest.raises(ValueError, match="non_finite = 'null'"):
        canonical_json({}, non_finite="null")  # type: ignore[arg-type]
