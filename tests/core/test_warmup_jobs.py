"""The warm-up's parallel mode (``warm_up(jobs=N)``, ``python -m vbi_env.warmup --jobs N``)."""

from __future__ import annotations

import pytest

from vbi_env.core import kernels
from vbi_env.core.warmup import warm_up
from vbi_env.warmup import main


@pytest.mark.parametrize("jobs", [0, -1, 1.5])
def test_a_job_count_below_one_or_not_an_integer_is_refused(jobs):
    with pytest.raises(ValueError, match=rf"jobs = {jobs!r} is not allowed"):
        warm_up(["foton-dumper"], jobs=jobs)


def test_the_cli_refuses_a_job_count_below_one(capsys):
    with pytest.raises(SystemExit) as stop:
        main(["--jobs", "0"])
    assert stop.value.code == 2
    assert "--jobs 0 is not allowed" in capsys.readouterr().err


@pytest.mark.skipif(not kernels.AVAILABLE, reason="numba is not installed")
def test_two_jobs_ready_every_variant_in_workers_and_load_them_here():
    """Each variant runs in a worker process (so this process has not called it through
    the workers), then once here: afterwards this process holds every variant."""
    done = warm_up(["foton-dumper"], jobs=2)
    assert [(v.lanes, v.n_axles) for v, _ in done] == [(1, 3), (kernels.LANES, 3)]
    assert all(seconds > 0.0 for _, seconds in done)
    assert {(1, 3), (kernels.LANES, 3)} <= kernels._USED
