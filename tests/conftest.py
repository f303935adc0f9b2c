"""Shared test configuration."""

import os
import sys
import warnings
from pathlib import Path

import numpy as np
import pytest

os.environ.setdefault("MPLBACKEND", "Agg")

# tests/agents is a directory without __init__.py: make `import agents` find the checkout's
# top-level `agents` package (baselines, training, vbi-bench), not that namespace directory
_ROOT = str(Path(__file__).resolve().parents[1])
if _ROOT not in sys.path:
    sys.path.insert(0, _ROOT)
if "agents" in sys.modules and getattr(sys.modules["agents"], "__file__", None) is None:
    for _name in [m for m in sys.modules if m == "agents" or m.startswith("agents.")]:
        del sys.modules[_name]


@pytest.fixture
def rng() -> np.random.Generator:
    return np.random.default_rng(12345)


def pytest_configure(config):
    warnings.filterwarnings("error", category=np.exceptions.ComplexWarning)
