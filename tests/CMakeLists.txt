# GoogleTest suite (through ctest) and Google Benchmark programs, mirroring the sources:
# tests/lib -> lib/, tests/ocp -> ocp/, tests/io -> experiments/io, ...
find_package(GTest REQUIRED CONFIG)
find_package(benchmark REQUIRED CONFIG)
include(GoogleTest)

# Build time (README, "Build time"), measured per translation unit:
#  - test code is optimised at -O1 in every optimised configuration (the sanitizer build's
#    level): the libraries it tests keep their -O3, the tests' own code is not timed, and -O1
#    compiles their Eigen-heavy bodies in about half the time of -O3;
#  - every test shares one precompiled header of gtest, gmock, Eigen/Dense and
#    support/eigen_decompositions.hpp, built once by magmas_test_pch (parsing them was ~3 s of
#    each test unit). -Winvalid-pch (an error with -Werror) reports a test whose flags stop it
#    from using the header, rather than silently losing the saving;
#  - the Eigen decompositions that several tests use are instantiated once, in
#    magmas_test_eigen (support/eigen_decompositions.hpp says which and why).
set(MAGMAS_TEST_OPTIMIZATION $<$<NOT:$<CONFIG:Debug>>:-O1>)
if(CMAKE_CXX_COMPILER_ID STREQUAL "GNU" AND NOT MAGMAS_SANITIZE)
  # GCC 12 at -O1 (not at -O3, not with the sanitizers) reports a false -Warray-bounds and
  # -Wstringop-overflow inside std::string(MAGMAS_SOURCE_DIR) + "...", whose bounds depend on
  # the checkout path's length (seen in identification/test_tap_test.cpp from /work/wt-ci).
  # Real out-of-bounds accesses in tests are caught at run time by the ASan+UBSan suite,
  # which keeps both warnings.
  list(APPEND MAGMAS_TEST_OPTIMIZATION $<$<NOT:$<CONFIG:Debug>>:-Wno-array-bounds>
       $<$<NOT:$<CONFIG:Debug>>:-Wno-stringop-overflow>)
endif()
if(MAGMAS_BUILD_TESTS)
  add_library(magmas_test_eigen STATIC support/eigen_decompositions.cpp)  # no PCH: it defines
  target_include_directories(magmas_test_eigen PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
  target_link_libraries(magmas_test_eigen PUBLIC Eigen3::Eigen PRIVATE magmas_warnings)
  target_compile_options(magmas_test_eigen PRIVATE ${MAGMAS_TEST_OPTIMIZATION})

  add_executable(magmas_test_pch test_pch_host.cpp)
  target_link_libraries(magmas_test_pch PRIVATE magmas_test_eigen GTest::gtest_main GTest::gmock magmas_warnings)
  target_compile_options(magmas_test_pch PRIVATE ${MAGMAS_TEST_OPTIMIZATION})
  target_precompile_headers(magmas_test_pch PRIVATE <gtest/gtest.h> <gmock/gmock.h> <Eigen/Dense>
                            ${CMAKE_CURRENT_SOURCE_DIR}/support/eigen_decompositions.hpp)
endif()

# magmas_add_test(NAME SOURCES a.cpp b.cpp LIBS magmas::core ... [CLI])
# CLI: the test runs the `magmas` executable (built first; its path is the macro MAGMAS_CLI).
function(magmas_add_test name)
  cmake_parse_arguments(ARG "CLI" "" "SOURCES;LIBS" ${ARGN})
  if(NOT MAGMAS_BUILD_TESTS)
    return()
  endif()
  add_executable(${name} ${ARG_SOURCES})
  target_link_libraries(${name} PRIVATE ${ARG_LIBS} magmas_test_eigen GTest::gtest_main GTest::gmock magmas_warnings)
  target_compile_options(${name} PRIVATE ${MAGMAS_TEST_OPTIMIZATION} -Winvalid-pch)
  target_precompile_headers(${name} REUSE_FROM magmas_test_pch)
  target_compile_definitions(${name} PRIVATE MAGMAS_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
  target_include_directories(${name} PRIVATE ${PROJECT_SOURCE_DIR}/tests)  # tests/support/*.hpp
  if(ARG_CLI)
    add_dependencies(${name} magmas)
    target_compile_definitions(${name} PRIVATE MAGMAS_CLI="$<TARGET_FILE:magmas>")
  endif()
  if(MAGMAS_SANITIZE)
    # The sanitizer suite runs each test executable as one ctest test: a sanitized process
    # takes ~0.3 s to start and exit (shadow memory, the leak check), which one process per
    # GoogleTest case paid ~600 times (README, "Build time"). A failure still names its case
    # in the output (--output-on-failure).
    add_test(NAME ${name} COMMAND ${name})
    set_tests_properties(${name} PROPERTIES TIMEOUT 1800)
  else()
    gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 600)
  endif()
endfunction()

# magmas_add_benchmark(NAME SOURCES a.cpp LIBS ...): not a test; run it in Release.
function(magmas_add_benchmark name)
  cmake_parse_arguments(ARG "" "" "SOURCES;LIBS" ${ARGN})
  if(NOT MAGMAS_BUILD_BENCHMARKS)
    return()
  endif()
  add_executable(${name} ${ARG_SOURCES})
  target_link_libraries(${name} PRIVATE ${ARG_LIBS} benchmark::benchmark_main magmas_warnings)
  target_compile_definitions(${name} PRIVATE MAGMAS_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
  target_include_directories(${name} PRIVATE ${PROJECT_SOURCE_DIR}/tests)  # tests/support/*.hpp
endfunction()

# Each area keeps its own CMakeLists.txt, so that areas can be added independently.
file(GLOB MAGMAS_TEST_AREAS LIST_DIRECTORIES true ${CMAKE_CURRENT_SOURCE_DIR}/*)
foreach(area ${MAGMAS_TEST_AREAS})
  if(IS_DIRECTORY ${area} AND EXISTS ${area}/CMakeLists.txt)
    add_subdirectory(${area})
  endif()
endforeach()
