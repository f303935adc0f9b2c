#!/usr/bin/env bash
# One-command set-up and run for vbi_env.
#   bash scripts/run.sh study   # install (if needed) and run the impact-factor study, quick preset
#   bash scripts/run.sh test    # install (if needed) and run the test suite
#   bash scripts/run.sh coverage  # the suite with a coverage report of vbi_env and agents, the
#                                 # compiled kernel's source included (pyproject [tool.coverage.*])
# Uses the active virtual environment, or creates ./.venv. torch is installed first with the
# pinned CPU build (pip install torch==2.13.0) so that stable-baselines3 does not pull a CUDA one.
set -euo pipefail
cd "$(dirname "$0")/.."
job="${1:-study}"
shift || true
if [ -z "${VIRTUAL_ENV:-}" ]; then
  if [ ! -x .venv/bin/python ]; then
    python3 -m venv .venv
  fi
  # shellcheck disable=SC1091
  . .venv/bin/activate
fi
if ! python -c "import vbi_env, torch, stable_baselines3, dask.distributed, pytest, xdist" >/dev/null 2>&1; then
  python -m pip install --quiet --upgrade pip
  python -m pip install --quiet "torch==2.13.0"
  python -m pip install --quiet -e ".[all]"
fi
# compile the kernel variants once, two side by side (numba's cache; a few seconds when they
# are already there)
if python -c "import numba" >/dev/null 2>&1; then
  python -m vbi_env.warmup --jobs 2
fi
case "$job" in
  study) exec vbi-study --preset paper-table3 --quick --out results/quick "$@" ;;
  # the suite on every CPU (pytest-xdist), each test file on one worker
  test) exec python -m pytest -q -n auto --dist loadfile "$@" ;;
  # the same measured by pytest-cov on every worker, combined: vbi_env and agents, the compiled
  # kernel's source included (tests/core/test_kernel_source.py runs it as plain Python); below
  # 90 % fails. Not in .ci/run: the tracer slows the suite's Python loops (serially +25 % for
  # tests/core, +46 % for env rollouts; the whole suite 844 s beside other jobs, 396 s without
  # it), which with the install and the warm-up leaves .ci/run no margin under its 15 min
  coverage) exec python -m pytest -q -n auto --dist loadfile --cov --cov-report=term "$@" ;;
  *) echo "usage: bash scripts/run.sh [study|test|coverage] [extra args]" >&2; exit 2 ;;
esac
