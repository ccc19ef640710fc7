# GoogleTest suite (through ctest) and Google Benchmark programs, mirroring the sources:
# tests/lib -> lib/, tests/config -> lib/config, tests/ocp -> ocp/, ...
find_package(GTest REQUIRED CONFIG)
find_package(benchmark REQUIRED CONFIG)
include(GoogleTest)

# magmas_add_test(NAME SOURCES a.cpp b.cpp LIBS magmas::core ...)
function(magmas_add_test name)
  cmake_parse_arguments(ARG "" "" "SOURCES;LIBS" ${ARGN})
  if(NOT MAGMAS_BUILD_TESTS)
    return()
  endif()
  add_executable(${name} ${ARG_SOURCES})
  target_link_libraries(${name} PRIVATE ${ARG_LIBS} GTest::gtest_main GTest::gmock magmas_warnings)
  target_compile_definitions(${name} PRIVATE MAGMAS_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
  target_include_directories(${name} PRIVATE ${PROJECT_SOURCE_DIR}/tests)  # tests/support/*.hpp
  gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 600)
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
endfunction()

# Each area keeps its own CMakeLists.txt, so that areas can be added independently.
file(GLOB MAGMAS_TEST_AREAS LIST_DIRECTORIES true ${CMAKE_CURRENT_SOURCE_DIR}/*)
foreach(area ${MAGMAS_TEST_AREAS})
  if(IS_DIRECTORY ${area} AND EXISTS ${area}/CMakeLists.txt)
    add_subdirectory(${area})
  endif()
endforeach()
