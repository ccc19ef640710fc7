magmas_add_test(test_identification SOURCES test_vibration_record.cpp test_spectrum.cpp test_beam_fit.cpp test_tap_test.cpp LIBS magmas::identification)
magmas_add_benchmark(bench_identification SOURCES bench_identification.cpp LIBS magmas::identification)
