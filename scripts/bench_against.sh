#!/usr/bin/env bash
# The warm path of this checkout against another commit, alternating, in one command:
#   bash scripts/bench_against.sh 75389fa
# Checks REV out in a temporary git worktree, then runs scripts/bench_kernel.py --batch 1 64
# twice per side (REV first) and scripts/bench_env.py and scripts/bench_core.py once per side,
# each side importing its own vbi_env (PYTHONPATH on its tree), then ROUNDS (default 8) paired
# rounds of scripts/bench_quick.py (the core's advance at 1 and 64 crossings, the env single
# and 64-env vector; which side runs first alternates), whose median speed-ups compare the
# sides on a machine that drifts. Needs the active virtual environment of this checkout; the
# worktree is removed at the end.
set -uo pipefail
rev="${1:?usage: bash scripts/bench_against.sh REV [ROUNDS]}"
rounds="${2:-8}"
here="$(cd "$(dirname "$0")/.." && pwd)"
old="$(mktemp -d)/tree"
git -C "$here" worktree add -q --detach "$old" "$rev" || exit 2
trap 'git -C "$here" worktree remove --force "$old"' EXIT
run() {  # side dir, then the script and its arguments
  local dir="$1"; shift
  echo "=== $(git -C "$dir" log --format=%h -1): $*"
  (cd "$dir" && PYTHONPATH="$dir" python "$@" 2>&1 | tail -8)
}
for round in 1 2; do
  run "$old" scripts/bench_kernel.py --batch 1 64
  run "$here" scripts/bench_kernel.py --batch 1 64
done
for script in bench_env bench_core; do
  run "$old" "scripts/$script.py"
  run "$here" "scripts/$script.py"
done
echo "=== bench_quick.py, $rounds paired rounds"
python "$here/scripts/bench_quick.py" --against "$old" --rounds "$rounds"
