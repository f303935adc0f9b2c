"""The canonical JSON text of plain data: equal data, equal text (hashes and fingerprints).

One function for every hash and fingerprint of the package: the study's fingerprints
(:mod:`vbi_env.study.config`, ``driveby_config``, the chunk cache keys) and the benchmark's
config hashes (``agents.suite_v1.config_hash``). Sorted keys, no spaces, numpy scalars as Python
numbers. Non-finite floats (``inf``, ``nan``) have two spellings, both kept because hashes written
with them are on record (study manifests that resume, the committed benchmark rows):
``non_finite="string"`` writes them as the strings ``"inf"``, ``"nan"`` (strict JSON, the
default), ``"literal"`` as JSON's non-standard ``Infinity`` / ``NaN`` literals.
"""

from __future__ import annotations

import json
import math
from collections.abc import Mapping
from typing import Any, Literal

__all__ = ["canonical_json"]


def canonical_json(data: Any, *, non_finite: Literal["string", "literal"] = "string") -> str:
    """Return ``data`` as compact JSON with sorted keys.

    Parameters
    ----------
    data : Any
        Mappings, lists/tuples, strings, numbers (numpy scalars included), None, booleans.
    non_finite : {"string", "literal"}
        How ``inf``/``nan`` are written (module docstring).

    Returns
    -------
    str
        The text; equal data gives equal text.
    """
    if non_finite not in ("string", "literal"):
        raise ValueError(
            f"non_finite = {non_finite!r} is not allowed: must be 'string' or 'literal'"
        )

    def plain(v: Any) -> Any:
        if isinstance(v, Mapping):
            return {str(k): plain(x) for k, x in v.items()}
        if isinstance(v, list | tuple):
            return [plain(x) for x in v]
        if isinstance(v, float) and not math.isfinite(v) and non_finite == "string":
            return repr(v)
        if hasattr(v, "item") and not isinstance(v, str):
            return plain(v.item())
        return v

    return json.dumps(plain(data), sort_keys=True, separators=(",", ":"), allow_nan=True)
