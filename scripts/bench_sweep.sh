#!/usr/bin/env bash
# The MPI speed-up benchmark of README.md ("Robustness sweeps"): experiments/sweeps/bench40.yaml
# (40 cases x lqr, dlqr, mpc, 20 s each: 120 tasks) with 1 and with 2 ranks, each into a fresh
# folder, wall time by the shell. Run it on an otherwise idle machine, after a Release build.
# Usage: scripts/bench_sweep.sh [BUILD_DIR] [RANKS...]   (default build/, ranks 1 2)
set -euo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
BUILD="${1:-$ROOT/build}"
shift || true
RANKS=("$@")
[ ${#RANKS[@]} -gt 0 ] || RANKS=(1 2)
MAGMAS="$BUILD/experiments/magmas"
[ -x "$MAGMAS" ] || { echo "bench_sweep: no $MAGMAS: build first (scripts/build.sh)" >&2; exit 2; }
export OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1
TMP="$(mktemp -d)"
trap 'rm -rf "$TMP"' EXIT
declare -A WALL
for np in "${RANKS[@]}"; do
  start=$(date +%s.%N)
  mpirun -np "$np" --oversubscribe "$MAGMAS" sweep --spec "$ROOT/experiments/sweeps/bench40.yaml" \
    --out "$TMP/np$np" --no-figures --no-report >/dev/null 2>&1
  end=$(date +%s.%N)
  WALL[$np]=$(/usr/bin/python3 -c "print($end - $start)")
  printf 'ranks %d: %.2f s wall\n' "$np" "${WALL[$np]}"
  # One task's cost, per controller (median wall time of its runs, timings.jsonl).
  if [ "$np" = "${RANKS[0]}" ]; then
    /usr/bin/python3 - "$TMP/np$np/timings.jsonl" <<'PY'
import json, statistics, sys
by = {}
for line in open(sys.argv[1]):
    r = json.loads(line)
    by.setdefault(r["controller"], []).append(r["wall_time"])
for c, v in sorted(by.items()):
    print(f"  one task, {c}: median {statistics.median(v) * 1e3:.0f} ms ({len(v)} tasks)")
PY
  fi
  if ! cmp -s <(sort "$TMP/np${RANKS[0]}/records.jsonl") <(sort "$TMP/np$np/records.jsonl"); then
    echo "bench_sweep: the records of $np ranks differ from those of ${RANKS[0]}" >&2
    exit 1
  fi
done
base=${WALL[${RANKS[0]}]}
for np in "${RANKS[@]}"; do
  printf 'speed-up of %d ranks over %d: %.2fx\n' "$np" "${RANKS[0]}" "$(/usr/bin/python3 -c "print($base / ${WALL[$np]})")"
done
