# Optimal control on top of magmas::core, two targets:
#  - magmas::qp (magmas_qp): the QP solvers and the linear MPC, Eigen and magmas::core only:
#    dense_qp (Goldfarb-Idnani), box_qp (primal active set), linear_mpc (condensed MPC with the
#    DARE terminal cost), sampled_vibration_law (the MPC / LQR as a control::VibrationLaw),
#    ocp_qp (the stage-wise OCP QP) and ocp_qp_riccati (its Riccati-based interior-point method).
#  - magmas::ocp (magmas_ocp): direct collocation of the flexible MAGMaS dynamics solved by
#    Ipopt (collocation*, the plan*, nonlinear_mpc) and the Ipopt reference solver of the QPs
#    (qp_ipopt); links magmas::qp. Depends on Ipopt (MUMPS only), which is why it is a layer of
#    its own and not part of lib/.
# Headers: ocp/include/magmas/qp/ (sources ocp/src/qp/) and ocp/include/magmas/ocp/ (ocp/src/);
# one namespace, magmas::ocp (the QP layer is the part of the optimal control that needs no Ipopt).
#
# Neither is exported in the installed CMake package (no install(TARGETS ... EXPORT)): exporting
# magmas::ocp would force cmake/magmasConfig.cmake.in to find_dependency(PkgConfig) +
# pkg_check_modules(ipopt) for every downstream user of magmas::core. Build-tree users (the CLI,
# tests) link them directly.
add_library(magmas_qp
  src/qp/dense_qp.cpp
  src/qp/box_qp.cpp
  src/qp/linear_mpc.cpp
  src/qp/sampled_vibration_law.cpp
  src/qp/ocp_qp.cpp
  src/qp/ocp_qp_condensing.cpp
  src/qp/ocp_qp_riccati.cpp)
add_library(magmas::qp ALIAS magmas_qp)
set_target_properties(magmas_qp PROPERTIES EXPORT_NAME qp OUTPUT_NAME magmas_qp)
target_include_directories(magmas_qp PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>)
target_link_libraries(magmas_qp PUBLIC magmas::core PRIVATE $<BUILD_INTERFACE:magmas_warnings>)

find_package(PkgConfig REQUIRED)
pkg_check_modules(IPOPT REQUIRED IMPORTED_TARGET ipopt)

add_library(magmas_ocp
  src/qp_ipopt.cpp
  src/second_order_adjoint.cpp
  src/numdiff_point_function.cpp
  src/collocation_problem.cpp
  src/collocation_nlp_structure.cpp
  src/constraint_violation.cpp
  src/collocation.cpp
  src/collocation_interpolation.cpp
  src/open_loop_replay.cpp
  src/static_equilibrium.cpp
  src/plan_kinematics.cpp
  src/magmas_point_function.cpp
  src/plan_warnings.cpp
  src/plan_transcription.cpp
  src/plan_replay.cpp
  src/magmas_plan.cpp
  src/mpc_tracking_problem.cpp
  src/nonlinear_mpc.cpp
  src/rti_mpc.cpp)
add_library(magmas::ocp ALIAS magmas_ocp)
set_target_properties(magmas_ocp PROPERTIES EXPORT_NAME ocp OUTPUT_NAME magmas_ocp)
target_include_directories(magmas_ocp PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>)
target_link_libraries(magmas_ocp PUBLIC magmas::qp magmas::core PkgConfig::IPOPT
                      PRIVATE $<BUILD_INTERFACE:magmas_warnings>)
