# Fuzzing of every reader (README.md, "Fuzzing"; fuzz_targets.hpp).
#  - fuzz_replay (always, a test): the committed corpus through the targets' functions, in the
#    normal and the ASan+UBSan suite (GCC); one small executable for all targets.
#  - with -DMAGMAS_FUZZ=ON and clang (never in CI): one libFuzzer executable per target,
#    fuzz_<target>, linked with -fsanitize=fuzzer; the readers are coverage-instrumented and
#    everything is under ASan+UBSan (top-level CMakeLists.txt).
if(NOT MAGMAS_BUILD_TESTS)
  return()
endif()
add_library(magmas_fuzz_targets STATIC fuzz_targets.cpp)
target_link_libraries(magmas_fuzz_targets PUBLIC magmas_studies magmas::io PRIVATE magmas_warnings)
target_compile_definitions(magmas_fuzz_targets PRIVATE MAGMAS_SOURCE_DIR="${PROJECT_SOURCE_DIR}")

add_executable(fuzz_replay fuzz_replay.cpp)
target_link_libraries(fuzz_replay PRIVATE magmas_fuzz_targets magmas_warnings)
add_test(NAME fuzz.replay COMMAND fuzz_replay ${CMAKE_CURRENT_SOURCE_DIR}/corpus)
set_tests_properties(fuzz.replay PROPERTIES TIMEOUT 300)

if(MAGMAS_FUZZ)
  # Coverage instrumentation of the reading layer (top-level CMakeLists.txt, MAGMAS_FUZZ).
  # (the sweep spec's reader is one unit of magmas_studies: only it, not the whole study layer)
  foreach(reader magmas_io magmas_fuzz_targets)
    target_compile_options(${reader} PRIVATE -fsanitize=fuzzer-no-link)
  endforeach()
  set_property(SOURCE ${PROJECT_SOURCE_DIR}/experiments/studies/sweep.cpp
               DIRECTORY ${PROJECT_SOURCE_DIR}/experiments APPEND PROPERTY COMPILE_OPTIONS -fsanitize=fuzzer-no-link)
  foreach(target system_file load_file task_file vibration_record sweep_spec)
    add_executable(fuzz_${target} fuzz_main.cpp)
    target_compile_definitions(fuzz_${target} PRIVATE MAGMAS_FUZZ_TARGET=${target})
    target_link_libraries(fuzz_${target} PRIVATE magmas_fuzz_targets)
    target_link_options(fuzz_${target} PRIVATE -fsanitize=fuzzer)
  endforeach()
endif()
