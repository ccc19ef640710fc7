#!/usr/bin/env bash
# Configures and builds magmas. Usage: scripts/build.sh [BUILD_DIR] [extra cmake args...]
# Release by default; CI=true adds -Werror.
set -euo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
BUILD_DIR="${1:-$ROOT/build}"
shift || true
ARGS=(-DCMAKE_BUILD_TYPE=Release)
if [ "${CI:-}" = "true" ]; then ARGS+=(-DMAGMAS_WERROR=ON); fi
cmake -S "$ROOT" -B "$BUILD_DIR" "${ARGS[@]}" "$@" >/dev/null
cmake --build "$BUILD_DIR" -j "$(nproc)"
