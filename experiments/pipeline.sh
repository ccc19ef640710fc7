#!/usr/bin/env bash
# From a record to a controller (README.md, "From a record to a controller"):
#   1. identify  the load from the shipped tap records (experiments/data/tap_tip*.csv)
#                -> OUT/identify/load.yaml
#   2. attach    K aerial robots on the config with that load (--load)
#                -> OUT/attach/system.yaml (the config, the identified load, the robots at the optimum)
#   3. plan      the shipped rest-to-rest task on OUT/attach/system.yaml -> OUT/plan/
#   4. bench     lqr-vs-mpc on OUT/attach/system.yaml -> OUT/bench/
# Each step's stdout and stderr go to OUT/logs/STEP.{out,err}; OUT/summary.md says what ran,
# how long it took and what came out. The first failing step stops the pipeline with its exit
# code (2: bad input, 1: the step failed); the summary is written either way.
#
# Usage: experiments/pipeline.sh [options]
#   --out DIR       output directory (default results/pipeline)
#   --magmas BIN    the magmas binary (default build/experiments/magmas of this tree)
#   --config FILE   system file the robots are added to (default experiments/configs/paper.yaml)
#   --robots K      aerial robots to attach (default 2)
#   --length L      load length of the records, m (default 2.5: the shipped records' beam,
#                   experiments/data/README.md)
#   --small         coarse sizes for CI: fewer bootstrap replicas and attach evaluations, 10 plan
#                   intervals, 2 s bench runs of two scenarios and the linear laws, no figures
set -uo pipefail

ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
OUT=results/pipeline
MAGMAS="$ROOT/build/experiments/magmas"
CONFIG="$ROOT/experiments/configs/paper.yaml"
TASK="$ROOT/experiments/tasks/rest_to_rest.yaml"
ROBOTS=2
LENGTH=2.5
SMALL=0

usage() { sed -n '2,/^set -uo/p' "${BASH_SOURCE[0]}" | sed '$d' | sed 's/^# \{0,1\}//'; }
need_value() { [ $# -ge 2 ] && [ -n "$2" ] || { echo "pipeline: error: $1 needs a value" >&2; exit 2; }; }
while [ $# -gt 0 ]; do
  case "$1" in
    --out) need_value "$@"; OUT="$2"; shift 2 ;;
    --magmas) need_value "$@"; MAGMAS="$2"; shift 2 ;;
    --config) need_value "$@"; CONFIG="$2"; shift 2 ;;
    --robots) need_value "$@"; ROBOTS="$2"; shift 2 ;;
    --length) need_value "$@"; LENGTH="$2"; shift 2 ;;
    --small) SMALL=1; shift ;;
    -h|--help) usage; exit 0 ;;
    *) echo "pipeline: error: unknown option '$1' (see --help)" >&2; exit 2 ;;
  esac
done
[ -x "$MAGMAS" ] || { echo "pipeline: error: --magmas: '$MAGMAS' is not an executable (build it: cmake --build build --target magmas)" >&2; exit 2; }
[ -f "$CONFIG" ] || { echo "pipeline: error: --config: '$CONFIG' not found" >&2; exit 2; }

# The records and their tip masses (from the file names: tap_tip<M>kg.csv).
RECORDS=()
for f in "$ROOT"/experiments/data/tap_tip*kg.csv; do
  [ -f "$f" ] || continue
  mass="$(basename "$f" | sed -n 's/^tap_tip\([0-9.]*\)kg\.csv$/\1/p')"
  [ -n "$mass" ] || { echo "pipeline: error: $f: no tip mass in the name (expected tap_tip<M>kg.csv)" >&2; exit 2; }
  RECORDS+=(--data "$f" --tip-mass "$mass")
done
[ ${#RECORDS[@]} -gt 0 ] || { echo "pipeline: error: no records $ROOT/experiments/data/tap_tip*kg.csv" >&2; exit 2; }

if [ "$SMALL" = 1 ]; then
  IDENTIFY_SIZE=(--bootstrap 5 --no-figures)
  ATTACH_SIZE=(--evaluations 120 --no-figures)
  PLAN_SIZE=(--intervals 10 --no-figure)
  BENCH_SIZE=(--duration 2 --scenarios pulse,pulse-bounded --controllers lqr,mpc --no-figures)
else
  IDENTIFY_SIZE=()
  ATTACH_SIZE=()
  PLAN_SIZE=()
  BENCH_SIZE=()
fi

mkdir -p "$OUT/logs" || exit 2
SUMMARY="$OUT/summary.md"
STEPS=()  # summary rows

# The value of a top-level key of a JSON file written by magmas (2-space indented), on one line.
json_value() {
  awk -v key="\"$2\":" '
    found == 0 && $1 == key && substr($0, 1, 3) == "  \"" { found = 1; sub(/^ *"[^"]*": */, ""); v = $0
      if (v !~ /^\[/ || v ~ /\]/) { print v; exit } next }
    found == 1 { gsub(/^ +/, ""); v = v $0; if ($0 ~ /^\]/) { print v; exit } }
  ' "$1" 2>/dev/null | sed -e 's/,$//' -e 's/^"\(.*\)"$/\1/'
}

write_summary() {
  {
    echo "# From a record to a controller"
    echo
    echo "\`experiments/pipeline.sh$([ "$SMALL" = 1 ] && echo " --small")\`: $(date -u '+%Y-%m-%d %H:%M UTC'), $ROBOTS aerial robot(s), config \`$CONFIG\`."
    echo
    echo "| step | exit code | time (s) | output |"
    echo "|---|---|---|---|"
    for row in "${STEPS[@]}"; do echo "$row"; done
    echo
    if [ -f "$OUT/identify/identify.json" ]; then
      echo "- identified load (\`identify/load.yaml\`): EI = $(json_value "$OUT/identify/identify.json" EI) +- $(json_value "$OUT/identify/identify.json" EI_sigma) N m^2, rhoA = $(json_value "$OUT/identify/identify.json" rhoA) +- $(json_value "$OUT/identify/identify.json" rhoA_sigma) kg/m, status $(json_value "$OUT/identify/identify.json" status)"
    fi
    if [ -f "$OUT/attach/attach.json" ]; then
      echo "- attached robots (\`attach/system.yaml\`): positions $(json_value "$OUT/attach/attach.json" positions) m, masses $(json_value "$OUT/attach/attach.json" masses) kg, measure $(json_value "$OUT/attach/attach.json" measure) 1/kg"
    fi
    if [ -f "$OUT/plan/solution.json" ]; then
      echo "- plan (\`plan/solution.json\`): outcome $(json_value "$OUT/plan/solution.json" outcome), objective $(json_value "$OUT/plan/solution.json" objective), replay final error $(json_value "$OUT/plan/solution.json" replay_final_error)"
    fi
    if [ -f "$OUT/bench/summary.md" ]; then
      echo "- benchmark: \`bench/summary.md\`, \`bench/results.json\`"
    fi
    echo "- logs of every step: \`logs/STEP.out\`, \`logs/STEP.err\`"
  } > "$SUMMARY.tmp" && mv "$SUMMARY.tmp" "$SUMMARY"
}

STEP=0
TOTAL=4
# run_step NAME OUTPUT -- magmas arguments...
run_step() {
  local name="$1" output="$2"
  shift 3
  STEP=$((STEP + 1))
  echo "pipeline: [$STEP/$TOTAL] $name: magmas $*" >&2
  local t0 t1 code
  t0=$(date +%s.%N)
  "$MAGMAS" "$@" > "$OUT/logs/$name.out" 2> "$OUT/logs/$name.err"
  code=$?
  t1=$(date +%s.%N)
  local secs
  secs=$(awk -v a="$t0" -v b="$t1" 'BEGIN { printf "%.1f", b - a }')
  if [ "$code" -eq 0 ]; then
    STEPS+=("| $name | $code | $secs | \`$output\` |")
  else
    STEPS+=("| $name | $code | $secs | failed: \`logs/$name.err\` |")
  fi
  if [ "$code" -ne 0 ]; then
    echo "pipeline: [$STEP/$TOTAL] $name FAILED (exit code $code, $secs s); its last messages ($OUT/logs/$name.err):" >&2
    tail -n 5 "$OUT/logs/$name.err" | sed 's/^/    /' >&2
    write_summary
    echo "pipeline: stopped at $name; summary: $SUMMARY" >&2
    exit "$code"
  fi
  echo "pipeline: [$STEP/$TOTAL] $name done in $secs s -> $output" >&2
}

run_step identify "$OUT/identify/load.yaml" -- identify --length "$LENGTH" "${RECORDS[@]}" "${IDENTIFY_SIZE[@]}" \
  --out "$OUT/identify"
if [ ! -f "$OUT/identify/load.yaml" ]; then
  STEPS+=("| identify | - | - | no load.yaml: EI and rhoA not identified (see logs/identify.out) |")
  write_summary
  echo "pipeline: stopped: identify wrote no load.yaml (EI and rhoA not identified); summary: $SUMMARY" >&2
  exit 1
fi
run_step attach "$OUT/attach/system.yaml" -- attach --config "$CONFIG" --load "$OUT/identify/load.yaml" \
  --robots "$ROBOTS" "${ATTACH_SIZE[@]}" --out "$OUT/attach"
run_step plan "$OUT/plan/solution.json" -- plan --config "$OUT/attach/system.yaml" --task "$TASK" "${PLAN_SIZE[@]}" \
  --out "$OUT/plan"
run_step bench "$OUT/bench/summary.md" -- bench lqr-vs-mpc --config "$OUT/attach/system.yaml" "${BENCH_SIZE[@]}" \
  --out "$OUT/bench"
write_summary
echo "pipeline: done; summary: $SUMMARY" >&2
