# The studies of experiments/studies (the paper's Sec. V, ...) as regression tests, and their options.
magmas_add_test(test_paper_study SOURCES test_paper_study.cpp test_study_options.cpp LIBS magmas_studies magmas::core)
# The studies on a battery of systems, through the library and the `magmas` tool.
magmas_add_test(test_study_battery SOURCES test_study_battery.cpp test_study_sizes.cpp test_output_folder.cpp LIBS magmas_studies magmas::core
                nlohmann_json::nlohmann_json CLI)
magmas_add_benchmark(bench_paper_study SOURCES bench_paper_study.cpp LIBS magmas_studies magmas::core)
# report.html (studies/report.hpp): the writer, then the page in headless Chromium (a Python
# script: chromium --headless --dump-dom / --screenshot, numpy; screenshots in the build tree).
# Not under the sanitizers (as python/): the browser test runs the `magmas` tool, not test code.
magmas_add_test(test_report SOURCES test_report.cpp LIBS magmas_studies magmas::core magmas::io
                nlohmann_json::nlohmann_json)
if(MAGMAS_BUILD_TESTS AND NOT MAGMAS_SANITIZE)
  add_test(NAME studies.report_browser
           COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/report_browser_test.py --magmas $<TARGET_FILE:magmas>
                   --source ${PROJECT_SOURCE_DIR} --out ${CMAKE_CURRENT_BINARY_DIR}/report_browser)
  # 77: chromium missing outside CI (the script fails instead when CI=true).
  set_tests_properties(studies.report_browser PROPERTIES TIMEOUT 180 SKIP_RETURN_CODE 77)
endif()
# The robustness sweeps (studies/sweep.hpp) and their statistics (studies/statistics.hpp).
magmas_add_test(test_sweep SOURCES test_sweep.cpp test_statistics.cpp LIBS magmas_studies nlohmann_json::nlohmann_json)
