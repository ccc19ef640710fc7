#!/usr/bin/env bash
# One command: install the Debian packages, build in Release, run the whole test suite.
# `scripts/test.sh --sanitize` does the same in an ASan+UBSan build (build-asan/).
set -euo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
bash "$ROOT/scripts/setup.sh"
if [ "${1:-}" = "--sanitize" ]; then
  BUILD="$ROOT/build-asan"
  # -O1 -g1 (line tables only): the usual sanitizer set-up, cheaper to compile than -O2 -g.
  # Compiled by clang (Debian's clang 14, installed by setup.sh), whose ASan+UBSan is the
  # reference implementation and which compiles the project's Eigen-heavy units faster than
  # GCC 12 with the same sanitizers: lib/src/sim/simulator.cpp 44.6 s vs 66.2 s of CPU,
  # measured 2026-12-17 (README, "Build time"). The Release build, the one users run, stays GCC.
  # MAGMAS_SANITIZE_CXX=g++ restores GCC. Linked by ld.bfd: gold warns "Cannot export local
  # symbol '__asan_check_...'" for clang's static ASan runtime, ~4300 harmless lines in the log.
  CXX_SAN="${MAGMAS_SANITIZE_CXX:-clang++}"
  CC_SAN="${CXX_SAN/clang++/clang}"; CC_SAN="${CC_SAN/g++/gcc}"
  bash "$ROOT/scripts/build.sh" "$BUILD" -DCMAKE_BUILD_TYPE=RelWithDebInfo -DMAGMAS_SANITIZE=ON \
    -DMAGMAS_BUILD_BENCHMARKS=OFF "-DCMAKE_CXX_FLAGS_RELWITHDEBINFO=-O1 -g1 -DNDEBUG" \
    "-DCMAKE_CXX_COMPILER=$CXX_SAN" "-DCMAKE_C_COMPILER=$CC_SAN" -DMAGMAS_LINKER=bfd
  export ASAN_OPTIONS=detect_leaks=1:abort_on_error=1 UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1
else
  BUILD="$ROOT/build"
  bash "$ROOT/scripts/build.sh" "$BUILD"
fi
ctest --test-dir "$BUILD" --output-on-failure -j "$(nproc)"
