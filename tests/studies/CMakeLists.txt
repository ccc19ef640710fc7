# The studies of experiments/studies (the paper's Sec. V, ...) as regression tests, and their options.
magmas_add_test(test_paper_study SOURCES test_paper_study.cpp test_study_options.cpp LIBS magmas_studies magmas::core)
# The studies on a battery of systems, through the library and the `magmas` tool.
magmas_add_test(test_study_battery SOURCES test_study_battery.cpp test_study_sizes.cpp LIBS magmas_studies magmas::core
                nlohmann_json::nlohmann_json CLI)
magmas_add_benchmark(bench_paper_study SOURCES bench_paper_study.cpp LIBS magmas_studies magmas::core)
# The robustness sweeps (studies/sweep.hpp) and their statistics (studies/statistics.hpp).
magmas_add_test(test_sweep SOURCES test_sweep.cpp test_statistics.cpp LIBS magmas_studies nlohmann_json::nlohmann_json)
