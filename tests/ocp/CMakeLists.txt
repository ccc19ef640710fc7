# Tests and benchmarks of ocp/: the QP solvers and the linear MPC without Ipopt (test_qp, links
# magmas::qp only), collocation (test_collocation_*), MPC against Ipopt and the studies (test_mpc_*).
magmas_add_test(test_ocp_qp SOURCES test_mpc_linear.cpp LIBS magmas::qp)
magmas_add_test(test_ocp_collocation
  SOURCES test_collocation_adjoint.cpp test_collocation_compare.cpp test_collocation_diagnosis.cpp
          test_collocation_known.cpp test_collocation_magmas.cpp test_point_function_battery.cpp
  LIBS magmas::ocp magmas::io magmas_studies)  # plan_compare: studies/
# The planner for any n, m, k: size-generic pieces without a solve (test_plan_generic),
# plans on a battery of factory systems (test_plan_battery, coarse grids) and the
# comparison study's sizes (test_plan_compare; plan_compare: studies/).
magmas_add_test(test_ocp_plan SOURCES test_plan_generic.cpp test_plan_battery.cpp test_plan_compare.cpp
  LIBS magmas::ocp magmas::io magmas_studies)
magmas_add_benchmark(bench_collocation SOURCES bench_collocation.cpp LIBS magmas::ocp magmas::io)
magmas_add_test(test_ocp_mpc
  SOURCES test_mpc_closed_loop.cpp test_mpc_dense_qp.cpp test_mpc_ipopt.cpp test_mpc_nonlinear.cpp
          test_mpc_options.cpp
  LIBS magmas::ocp magmas::io magmas_studies)  # closed loop: studies/
magmas_add_benchmark(bench_mpc SOURCES bench_mpc.cpp LIBS magmas::ocp)
# The real-time iteration MPC: against the Ipopt NMPC, in closed loop, its QP (test_rti_mpc).
magmas_add_test(test_ocp_rti SOURCES test_rti_mpc.cpp LIBS magmas::ocp magmas::io magmas_studies)
magmas_add_benchmark(bench_rti SOURCES bench_rti.cpp LIBS magmas::ocp magmas::io magmas_studies)
# The stage-wise OCP QP and its Riccati interior-point method against Ipopt, Goldfarb-Idnani
# and the LQR closed form; timed against Ipopt on an MPC-shaped QP.
magmas_add_test(test_ocp_qp_stagewise SOURCES test_ocp_qp.cpp allocation_counter.cpp LIBS magmas::ocp)
magmas_add_benchmark(bench_ocp_qp SOURCES bench_ocp_qp.cpp LIBS magmas::ocp)
