if(TARGET magmas_design)
  magmas_add_test(test_attachment_design SOURCES test_attachment_measure.cpp test_attachment_design.cpp
                  LIBS magmas::design magmas::core)
  magmas_add_benchmark(bench_design SOURCES bench_design.cpp LIBS magmas::design magmas::core)
endif()
