# The `magmas` command-line tool. Each verb lives in cli/verb_<name>.cpp and is
# registered in cli/main.cpp.
# The file readers (system, task, record files): magmas::io.
add_subdirectory(io)

# The studies (the paper's Sec. V, ...), a library so that tests can run them.
file(GLOB MAGMAS_STUDY_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/studies/*.cpp)
list(FILTER MAGMAS_STUDY_SOURCES EXCLUDE REGEX "sweep_mpi\\.cpp$")
add_library(magmas_studies STATIC ${MAGMAS_STUDY_SOURCES})
target_include_directories(magmas_studies PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(magmas_studies PUBLIC magmas::core magmas::io nlohmann_json::nlohmann_json
                      magmas_ocp magmas_identification magmas_design PRIVATE magmas_warnings)
# report.html (studies/report.hpp) is self-contained: its script and style, real files in
# studies/report_assets/, are embedded into the binary as a generated header (no npm, no CDN,
# no file to find at run time; README.md, "Report").
set(MAGMAS_REPORT_ASSETS ${CMAKE_CURRENT_SOURCE_DIR}/studies/report_assets)
set(MAGMAS_REPORT_HEADER ${CMAKE_CURRENT_BINARY_DIR}/generated/magmas_report_assets.hpp)
add_custom_command(OUTPUT ${MAGMAS_REPORT_HEADER}
  COMMAND ${CMAKE_COMMAND} -DOUT=${MAGMAS_REPORT_HEADER} -DJS=${MAGMAS_REPORT_ASSETS}/report.js
          -DCSS=${MAGMAS_REPORT_ASSETS}/report.css -P ${MAGMAS_REPORT_ASSETS}/embed.cmake
  DEPENDS ${MAGMAS_REPORT_ASSETS}/report.js ${MAGMAS_REPORT_ASSETS}/report.css ${MAGMAS_REPORT_ASSETS}/embed.cmake
  COMMENT "Embedding the report's script and style")
target_sources(magmas_studies PRIVATE ${MAGMAS_REPORT_HEADER})
target_include_directories(magmas_studies PRIVATE ${CMAKE_CURRENT_BINARY_DIR}/generated)
set_source_files_properties(${CMAKE_CURRENT_SOURCE_DIR}/studies/report.cpp PROPERTIES
  COMPILE_DEFINITIONS MAGMAS_VERSION="${PROJECT_VERSION}")
# The sweep across MPI ranks, apart so that only the CLI (not the Python module) links MPI.
add_library(magmas_sweep_mpi STATIC studies/sweep_mpi.cpp)
target_link_libraries(magmas_sweep_mpi PUBLIC magmas_studies MPI::MPI_CXX PRIVATE magmas_warnings)

file(GLOB MAGMAS_CLI_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/cli/*.cpp)
add_executable(magmas ${MAGMAS_CLI_SOURCES})
target_include_directories(magmas PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
# MPI first: Debian's sequential MUMPS (pulled in by Ipopt) exports stub MPI_Init, MPI_Comm_rank,
# ... (every rank would be rank 0 of 1); the dynamic linker binds a symbol to the first library
# of the executable's DT_NEEDED list that defines it, so libmpi must come before libdmumps_seq.
# MUMPS itself calls only the Fortran mpi_*_ names, which libmpi does not define, so it keeps its
# stubs. sweep_mpi.cpp checks the binding at run time (dladdr) and names this if it breaks.
target_link_libraries(magmas PRIVATE MPI::MPI_CXX magmas_studies magmas_sweep_mpi magmas::core magmas::io CLI11::CLI11 nlohmann_json::nlohmann_json
                      magmas_warnings)
target_compile_definitions(magmas PRIVATE MAGMAS_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
install(TARGETS magmas RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
install(DIRECTORY configs tasks data sweeps DESTINATION ${CMAKE_INSTALL_DATADIR}/magmas OPTIONAL)
