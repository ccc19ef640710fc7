# Simulator area: integrators, the MAGMaS simulator, its benchmark.
magmas_add_test(test_sim_integrators SOURCES test_integrators.cpp LIBS magmas::core)
magmas_add_test(test_sim_simulator SOURCES test_simulator.cpp test_simulator_accuracy.cpp LIBS magmas::core)
magmas_add_benchmark(bench_simulator SOURCES bench_simulator.cpp LIBS magmas::core)
