cmake_minimum_required(VERSION 3.25)
project(magmas VERSION 0.1.0 LANGUAGES CXX
        DESCRIPTION "Optimal control of aerial-ground co-manipulation of flexible loads (MAGMaS)")

# ---------------------------------------------------------------------------
# Options. Defaults are those of a user's Release build; CI turns on -Werror
# and, in a second build, the sanitizers.
# ---------------------------------------------------------------------------
option(MAGMAS_WERROR "Treat warnings as errors" OFF)
option(MAGMAS_SANITIZE "Build with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)
option(MAGMAS_BUILD_TESTS "Build the GoogleTest suite" ON)
option(MAGMAS_BUILD_BENCHMARKS "Build the Google Benchmark programs" ON)
# The Python module (python/, pybind11). Not in a sanitizer build: an ASan extension can only be
# loaded into an interpreter started with the ASan runtime preloaded, and the C++ code it binds
# is the code the sanitized GoogleTest suite already runs.
option(MAGMAS_BUILD_PYTHON "Build the Python module (pybind11, Debian's /usr/bin/python3)" ON)

if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_POSITION_INDEPENDENT_CODE ON)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)

find_program(CCACHE_PROGRAM ccache)
if(CCACHE_PROGRAM AND NOT CMAKE_CXX_COMPILER_LAUNCHER)  # a user launcher wins
  # The tests' precompiled header (tests/CMakeLists.txt) is cacheable only with this sloppiness
  # (none of our headers uses __TIME__ or __DATE__; the PCH's macros are the tests' own).
  set(CMAKE_CXX_COMPILER_LAUNCHER ${CMAKE_COMMAND} -E env CCACHE_SLOPPINESS=pch_defines,time_macros
      ${CCACHE_PROGRAM})
endif()

# Build time: link with GNU gold (binutils, installed with g++) when it works; it links the
# tests and tools in about half the CPU time of ld.bfd. MAGMAS_LINKER=bfd (or lld) overrides.
set(MAGMAS_LINKER "gold" CACHE STRING "Linker passed as -fuse-ld=<value> (empty: the compiler's default)")
if(MAGMAS_LINKER)
  include(CheckLinkerFlag)
  check_linker_flag(CXX "-fuse-ld=${MAGMAS_LINKER}" MAGMAS_LINKER_${MAGMAS_LINKER}_WORKS)
  if(MAGMAS_LINKER_${MAGMAS_LINKER}_WORKS)
    add_link_options("-fuse-ld=${MAGMAS_LINKER}")
  endif()
endif()

# Warnings for the project's own targets only (not for imported ones).
add_library(magmas_warnings INTERFACE)
target_compile_options(magmas_warnings INTERFACE -Wall -Wextra -Wpedantic -Wshadow
                       -Wnon-virtual-dtor -Wcast-align -Woverloaded-virtual)
if(MAGMAS_WERROR)
  target_compile_options(magmas_warnings INTERFACE -Werror)
endif()
if(MAGMAS_SANITIZE)
  add_compile_options(-fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=undefined)
  add_link_options(-fsanitize=address,undefined)
endif()
# libFuzzer targets of every reader (tests/fuzz/, README.md "Fuzzing"): clang only, never in CI.
# A fuzz build is the sanitizer build (ASan+UBSan everywhere, the CI's clang set-up) whose reading
# layer (magmas_io, the sweep spec's unit and the targets) is also instrumented for libFuzzer's coverage
# (tests/fuzz/CMakeLists.txt): the readers are what the fuzzer explores, and an existing sanitizer
# build turns into a fuzz build by recompiling only those units.
option(MAGMAS_FUZZ "Build the libFuzzer targets tests/fuzz/fuzz_* (needs CMAKE_CXX_COMPILER=clang++)" OFF)
if(MAGMAS_FUZZ)
  if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
    message(FATAL_ERROR "MAGMAS_FUZZ needs clang (libFuzzer): -DCMAKE_CXX_COMPILER=clang++ (apt-get install clang)")
  endif()
  if(NOT MAGMAS_SANITIZE)
    add_compile_options(-fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=undefined)
    add_link_options(-fsanitize=address,undefined)
  endif()
endif()

include(GNUInstallDirs)
include(CMakePackageConfigHelpers)

find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(Boost 1.74 REQUIRED)          # header-only Boost.Math: root finding, quadrature
find_package(yaml-cpp 0.7 REQUIRED CONFIG)
find_package(CLI11 2.1 REQUIRED CONFIG)
find_package(nlohmann_json 3.11 REQUIRED CONFIG)
find_package(PkgConfig REQUIRED)
find_package(MPI REQUIRED COMPONENTS CXX)   # OpenMPI: `magmas sweep` across ranks (experiments/ only)

# The layers: lib (core, design) <- ocp, identification <- experiments (io, studies, cli).
add_subdirectory(lib)
add_subdirectory(ocp)
add_subdirectory(identification)
add_subdirectory(experiments)

if(MAGMAS_BUILD_TESTS OR MAGMAS_BUILD_BENCHMARKS)
  enable_testing()
  add_subdirectory(tests)
endif()
if(MAGMAS_BUILD_PYTHON AND NOT MAGMAS_SANITIZE)
  add_subdirectory(python)
endif()

# ---------------------------------------------------------------------------
# Installed CMake package: find_package(magmas) -> magmas::core
# ---------------------------------------------------------------------------
install(EXPORT magmasTargets NAMESPACE magmas:: DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/magmas)
configure_package_config_file(cmake/magmasConfig.cmake.in
  ${CMAKE_CURRENT_BINARY_DIR}/magmasConfig.cmake
  INSTALL_DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/magmas)
write_basic_package_version_file(${CMAKE_CURRENT_BINARY_DIR}/magmasConfigVersion.cmake
  COMPATIBILITY SameMajorVersion)
install(FILES ${CMAKE_CURRENT_BINARY_DIR}/magmasConfig.cmake
              ${CMAKE_CURRENT_BINARY_DIR}/magmasConfigVersion.cmake
        DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/magmas)
