# Simulator area: integrators, the MAGMaS simulator, its benchmark.
magmas_add_test(test_sim_integrators SOURCES test_integrators.cpp LIBS magmas::core)
