#!/usr/bin/env bash
# One command: install the Debian packages, build in Release, run the main job
# with its shipped default config (experiments/configs/paper.yaml).
set -euo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
bash "$ROOT/scripts/setup.sh"
bash "$ROOT/scripts/build.sh" "$ROOT/build"
cd "$ROOT"
"$ROOT/build/experiments/magmas" modes --config "$ROOT/experiments/configs/paper.yaml"
