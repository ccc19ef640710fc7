# The installed CMake package works for a downstream project:
# `cmake --install` into a scratch prefix, then configure, build and run
# project/ (find_package(magmas) + target_link_libraries(app magmas::core)).
if(NOT MAGMAS_BUILD_TESTS)
  return()
endif()
set(_flags "")
if(MAGMAS_SANITIZE)
  set(_flags "-fsanitize=address,undefined")
endif()
add_test(NAME downstream_find_package
  COMMAND ${CMAKE_COMMAND}
    -DMAGMAS_BUILD=${PROJECT_BINARY_DIR}
    -DPROJECT_DIR=${CMAKE_CURRENT_SOURCE_DIR}/project
    -DWORK=${CMAKE_CURRENT_BINARY_DIR}/work
    -DEXTRA_FLAGS=${_flags}
    -DCXX=${CMAKE_CXX_COMPILER}
    -P ${CMAKE_CURRENT_SOURCE_DIR}/run_downstream.cmake)
set_tests_properties(downstream_find_package PROPERTIES TIMEOUT 600 RUN_SERIAL TRUE)
