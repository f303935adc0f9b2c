#!/usr/bin/env bash
# One-command set-up and run for vbi_env.
#   bash scripts/run.sh study   # install (if needed) and run the impact-factor study, quick preset
#   bash scripts/run.sh test    # install (if needed) and run the test suite with its coverage
#                               # report of vbi_env and agents (pyproject [tool.coverage.*]),
#                               # then the pinned tests under two other OpenBLAS kernel sets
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
# are already there): the default trucks' for every job, and for the suite also the one-lane
# variants of the other axle counts its library-vehicle tests run (2 and 5 axles), so that no
# test pays a compile
if python -c "import numba" >/dev/null 2>&1; then
  python -m vbi_env.warmup --jobs 2
  if [ "$job" = test ]; then
    python -m vbi_env.warmup --jobs 2 --lanes 1 --vehicle two-axle-truck \
      --vehicle five-axle-semitrailer
  fi
fi
case "$job" in
  study) exec vbi-study --preset paper-table3 --quick --out results/quick "$@" ;;
  # the suite on every CPU (pytest-xdist, each test file on one worker), measured by
  # pytest-cov on every worker and combined: vbi_env and agents, the compiled kernel's source
  # included (tests/core/test_kernel_source.py runs it as plain Python); below 90 % fails.
  # Then the same figure outside the compiled kernel. Extra arguments (a test file, -m "not
  # slow") run those tests on every CPU without the report.
  test)
    if [ "$#" -gt 0 ]; then
      exec python -m pytest -q -n auto --dist loadfile "$@"
    fi
    python -m pytest -q -n auto --dist loadfile --cov --cov-report=term
    python -m coverage report --omit="vbi_env/core/kernels.py" --format=total \
      | sed 's/^/coverage of vbi_env and agents outside the compiled kernel (%): /'
    # the golden, pin and regeneration tests once more under two other OpenBLAS kernel sets
    # (AVX2 with FMA; AVX without FMA), as another CPU would run them: they must hold to the
    # reproducibility policy's tolerances, not bit for bit (docs/architecture.md, section 6)
    for coretype in Haswell Sandybridge; do
      echo "pinned tests under OPENBLAS_CORETYPE=$coretype"
      OPENBLAS_CORETYPE=$coretype python -m pytest -q -p no:cacheprovider --disable-warnings -m pinned
    done
    ;;
  *) echo "usage: bash scripts/run.sh [study|test] [extra args]" >&2; exit 2 ;;
esac
