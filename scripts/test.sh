#!/usr/bin/env bash
# One command: install the Debian packages, build in Release, run the whole test suite.
# `scripts/test.sh --sanitize` does the same in an ASan+UBSan build (build-asan/).
set -euo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
bash "$ROOT/scripts/setup.sh"
if [ "${1:-}" = "--sanitize" ]; then
  BUILD="$ROOT/build-asan"
  # -O1 -g1 (line tables only): the usual sanitizer set-up, cheaper to compile than
  # -O2 -g. Measured 2026-12-16 on 2 cores, no ccache: build 14.5 min, tests 77 s
  # (Release: build 8 min, tests 11 s). The heaviest unit is lib/src/control/riccati.cpp.
  bash "$ROOT/scripts/build.sh" "$BUILD" -DCMAKE_BUILD_TYPE=RelWithDebInfo -DMAGMAS_SANITIZE=ON \
    -DMAGMAS_BUILD_BENCHMARKS=OFF "-DCMAKE_CXX_FLAGS_RELWITHDEBINFO=-O1 -g1 -DNDEBUG"
  export ASAN_OPTIONS=detect_leaks=1:abort_on_error=1 UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1
else
  BUILD="$ROOT/build"
  bash "$ROOT/scripts/build.sh" "$BUILD"
fi
ctest --test-dir "$BUILD" --output-on-failure -j "$(nproc)"
