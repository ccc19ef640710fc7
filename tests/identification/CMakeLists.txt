magmas_add_test(test_identification SOURCES test_spectrum.cpp test_beam_fit.cpp test_tap_test.cpp test_uncertainty.cpp test_record_checks.cpp
                LIBS magmas::identification magmas::io)  # test_tap_test: the shipped CSV records
magmas_add_benchmark(bench_identification SOURCES bench_identification.cpp LIBS magmas::identification magmas::io)
# `magmas identify` end to end (the CLI's JSON contract and errors).
magmas_add_test(test_identify_cli SOURCES test_identify_cli.cpp LIBS nlohmann_json::nlohmann_json magmas::identification
                magmas::io magmas_studies CLI)
