# Tests and benchmarks of magmas::ocp (collocation: test_collocation_*, MPC: test_mpc_*).
if(NOT TARGET magmas_ocp)
  return()
endif()
file(GLOB MAGMAS_OCP_COLLOCATION_TESTS CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/test_collocation_*.cpp)
if(MAGMAS_OCP_COLLOCATION_TESTS)
  magmas_add_test(test_ocp_collocation SOURCES ${MAGMAS_OCP_COLLOCATION_TESTS} LIBS magmas::ocp magmas::io magmas_studies)  # plan_compare: studies/
endif()
if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/bench_collocation.cpp)
  magmas_add_benchmark(bench_collocation SOURCES bench_collocation.cpp LIBS magmas::ocp magmas::io)
endif()
file(GLOB MAGMAS_OCP_MPC_TESTS CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/test_mpc_*.cpp)
if(MAGMAS_OCP_MPC_TESTS)
  magmas_add_test(test_ocp_mpc SOURCES ${MAGMAS_OCP_MPC_TESTS} LIBS magmas::ocp magmas::io magmas_studies)  # closed loop: studies/
endif()
if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/bench_mpc.cpp)
  magmas_add_benchmark(bench_mpc SOURCES bench_mpc.cpp LIBS magmas::ocp)
endif()
