"""What the benchmark scripts print about the machine they ran on (imported by bench_*.py)."""

from __future__ import annotations

import os
import platform

import numpy as np
import scipy


def machine() -> str:
    """CPU model, core count and the Python/numpy/scipy versions, one line."""
    cpu = platform.processor() or "unknown CPU"
    try:
        with open("/proc/cpuinfo") as fh:
            for line in fh:
                if line.startswith("model name"):
                    cpu = line.split(":", 1)[1].strip()
                    break
    except OSError:
        pass
    return (
        f"{cpu}, {os.cpu_count()} cores, Python {platform.python_version()}, "
        f"numpy {np.__version__}, scipy {scipy.__version__}"
    )


def load() -> str:
    """The load average (the machine may be shared), one line."""
    try:
        return "load average " + " ".join(f"{x:.2f}" for x in os.getloadavg())
    except OSError:
        return "load average unknown"
