# Tests and benchmarks of the core helpers (lib/include/magmas/core).
magmas_add_test(test_sincos SOURCES test_sincos.cpp LIBS magmas::core)
magmas_add_benchmark(bench_sincos SOURCES bench_sincos.cpp LIBS magmas::core)
