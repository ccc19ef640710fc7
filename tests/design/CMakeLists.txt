magmas_add_test(test_attachment_design SOURCES test_attachment_measure.cpp test_attachment_design.cpp
                LIBS magmas::design magmas::core)
magmas_add_benchmark(bench_design SOURCES bench_design.cpp LIBS magmas::design magmas::core)
# `magmas attach` end to end (JSON contract against the library, figures, errors).
magmas_add_test(test_attach_cli SOURCES test_attach_cli.cpp LIBS magmas::design magmas::core
                nlohmann_json::nlohmann_json CLI)
