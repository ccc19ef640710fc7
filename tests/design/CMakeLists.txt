if(TARGET magmas_design)
  magmas_add_test(test_attachment_design SOURCES test_attachment_measure.cpp test_attachment_design.cpp
                  LIBS magmas::design magmas::core)
  magmas_add_benchmark(bench_design SOURCES bench_design.cpp LIBS magmas::design magmas::core)
endif()
# `magmas attach` end to end (JSON contract against the library, figures, errors).
if(TARGET magmas_design AND TARGET magmas)
  magmas_add_test(test_attach_cli SOURCES test_attach_cli.cpp LIBS magmas::design magmas::core
                  nlohmann_json::nlohmann_json)
  if(TARGET test_attach_cli)
    add_dependencies(test_attach_cli magmas)
    target_compile_definitions(test_attach_cli PRIVATE MAGMAS_CLI="$<TARGET_FILE:magmas>")
  endif()
endif()
