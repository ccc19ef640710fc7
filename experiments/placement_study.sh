#!/usr/bin/env bash
# Where the aerial robots hold the load, and what it changes for a planned manoeuvre (README.md,
# "Robot placement and planning"). The shipped rest-to-rest task (experiments/tasks/rest_to_rest.yaml)
# planned and tracked closed loop (`magmas plan --compare`) on three set-ups of the paper's load:
#   (a) one robot at the tip          experiments/configs/paper.yaml (the paper's set-up)
#   (b) one robot at the attach optimum   `magmas attach --robots 1` -> OUT/attach1/system.yaml
#   (c) two robots at the attach optimum  experiments/configs/two_robots.yaml
# then `magmas bench lqr-vs-mpc` (LQR, discrete LQR, linear MPC, nonlinear MPC) on (c).
# OUT/summary.md collects the tables; each step's output directory is beside it.
#
# Usage: experiments/placement_study.sh [--out DIR] [--magmas BIN] [--small]
#   --out DIR     output directory (default results/placement)
#   --magmas BIN  the magmas binary (default build/experiments/magmas of this tree)
#   --small       coarse sizes for CI (20 plan intervals, 1 s bench runs of one scenario, no figures)
set -uo pipefail

ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
OUT=results/placement
MAGMAS="$ROOT/build/experiments/magmas"
SMALL=0
while [ $# -gt 0 ]; do
  case "$1" in
    --out) [ $# -ge 2 ] || { echo "placement_study: error: --out needs a value" >&2; exit 2; }; OUT="$2"; shift 2 ;;
    --magmas) [ $# -ge 2 ] || { echo "placement_study: error: --magmas needs a value" >&2; exit 2; }; MAGMAS="$2"; shift 2 ;;
    --small) SMALL=1; shift ;;
    -h|--help) sed -n '2,/^set -uo/p' "${BASH_SOURCE[0]}" | sed '$d' | sed 's/^# \{0,1\}//'; exit 0 ;;
    *) echo "placement_study: error: unknown option '$1' (see --help)" >&2; exit 2 ;;
  esac
done
[ -x "$MAGMAS" ] || { echo "placement_study: error: --magmas: '$MAGMAS' is not an executable" >&2; exit 2; }
TASK="$ROOT/experiments/tasks/rest_to_rest.yaml"
if [ "$SMALL" = 1 ]; then
  PLAN_SIZE=(--intervals 20 --no-figure)
  BENCH_SIZE=(--duration 1 --scenarios pulse --no-figures)
else
  PLAN_SIZE=()
  BENCH_SIZE=()
fi
mkdir -p "$OUT" || exit 2

step() {  # step NAME -- magmas arguments...
  local name="$1"
  shift 2
  echo "placement_study: $name: magmas $*" >&2
  "$MAGMAS" "$@" > "$OUT/$name.out" 2> "$OUT/$name.err" || {
    local code=$?
    echo "placement_study: $name FAILED (exit code $code): $OUT/$name.err" >&2
    tail -n 5 "$OUT/$name.err" | sed 's/^/    /' >&2
    exit "$code"
  }
}

step attach1 -- attach --robots 1 --no-figures --out "$OUT/attach1"
step plan_a -- plan --config "$ROOT/experiments/configs/paper.yaml" --task "$TASK" --compare "${PLAN_SIZE[@]}" --out "$OUT/a_tip"
step plan_b -- plan --config "$OUT/attach1/system.yaml" --task "$TASK" --compare "${PLAN_SIZE[@]}" --out "$OUT/b_one_optimum"
step plan_c -- plan --config "$ROOT/experiments/configs/two_robots.yaml" --task "$TASK" --compare "${PLAN_SIZE[@]}" --out "$OUT/c_two_optimum"
step bench_c -- bench lqr-vs-mpc --config "$ROOT/experiments/configs/two_robots.yaml" "${BENCH_SIZE[@]}" --out "$OUT/c_bench"

{
  echo "# Robot placement and planning"
  echo
  echo "\`experiments/placement_study.sh$([ "$SMALL" = 1 ] && echo " --small")\`, $(date -u '+%Y-%m-%d %H:%M UTC')."
  echo "(b): $(grep -m1 'position:' "$OUT/attach1/system.yaml" | sed 's/^ *- *//')"
  for d in a_tip b_one_optimum c_two_optimum; do
    echo
    echo "## $d"
    echo
    grep '^|' "$OUT/$d/compare/summary.md"
  done
  echo
  echo "## LQR / MPC / NMPC on (c)"
  echo
  grep '^|' "$OUT/c_bench/summary.md"
} > "$OUT/summary.md.tmp" && mv "$OUT/summary.md.tmp" "$OUT/summary.md"
echo "placement_study: done; summary: $OUT/summary.md" >&2
