magmas_add_test(test_modal_beam SOURCES test_modal_beam.cpp LIBS magmas::core)
magmas_add_benchmark(bench_modal_beam SOURCES bench_modal_beam.cpp LIBS magmas::core)
