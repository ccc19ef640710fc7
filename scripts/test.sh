#!/usr/bin/env bash
# One command: install the Debian packages, build in Release, run the whole test suite.
# `scripts/test.sh --sanitize` does the same in an ASan+UBSan build (build-asan/).
set -euo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
bash "$ROOT/scripts/setup.sh"
if [ "${1:-}" = "--sanitize" ]; then
  BUILD="$ROOT/build-asan"
  bash "$ROOT/scripts/build.sh" "$BUILD" -DCMAKE_BUILD_TYPE=RelWithDebInfo -DMAGMAS_SANITIZE=ON \
    -DMAGMAS_BUILD_BENCHMARKS=OFF
  export ASAN_OPTIONS=detect_leaks=1:abort_on_error=1 UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1
else
  BUILD="$ROOT/build"
  bash "$ROOT/scripts/build.sh" "$BUILD"
fi
ctest --test-dir "$BUILD" --output-on-failure -j "$(nproc)"
