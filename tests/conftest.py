"""Shared test configuration."""

import os
import warnings

import numpy as np
import pytest

os.environ.setdefault("MPLBACKEND", "Agg")


@pytest.fixture
def rng() -> np.random.Generator:
    return np.random.default_rng(12345)


def pytest_configure(config):
    warnings.filterwarnings("error", category=np.exceptions.ComplexWarning)
