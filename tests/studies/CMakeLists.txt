# The studies of experiments/studies (the paper's Sec. V) as regression tests.
magmas_add_test(test_paper_study SOURCES test_paper_study.cpp LIBS magmas_studies magmas::core)
magmas_add_benchmark(bench_paper_study SOURCES bench_paper_study.cpp LIBS magmas_studies magmas::core)
