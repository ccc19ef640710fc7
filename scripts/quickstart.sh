#!/usr/bin/env bash
# One command: install the Debian packages, build in Release, run the main job
# with its shipped default config (experiments/configs/paper.yaml).
set -euo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
bash "$ROOT/scripts/setup.sh"
bash "$ROOT/scripts/build.sh" "$ROOT/build"
cd "$ROOT"
# The paper's simulation study (Sec. V): logs, metrics.json, summary.md, Fig. 5/6 in results/paper/.
"$ROOT/build/experiments/magmas" paper --config "$ROOT/experiments/configs/paper.yaml" --out "$ROOT/results/paper"
